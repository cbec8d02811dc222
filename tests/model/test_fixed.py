"""Q16.16 arithmetic (tinydsm.model.fixed): hand-computed cases and each stated error bound.

Exact references are rationals (fractions.Fraction) or, for the transcendental
functions, doubles, whose own error is far below one Q16.16 ulp at these magnitudes.
Each function is also compared with its C-width port (tests/model/c_ints.py) over
its whole C domain and at the domain's edges: Python's unbounded integers alone
would accept results that int32/int64 C cannot give.
"""

from __future__ import annotations

import math
import sys
from fractions import Fraction

import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from tests.model.c_ints import (
    INT64_MAX,
    INT64_MIN,
    CWidthError,
    c_div_round_away,
    c_isqrt64,
    c_q16_add,
    c_q16_div,
    c_q16_exp,
    c_q16_exp2,
    c_q16_log2,
    c_q16_mul,
    c_q16_muldiv,
    c_q16_rotate_deg,
    c_q16_sqrt,
    c_q16_sub,
    c_q16_wrap_deg,
    c_q48_mul,
    naive_gain,
    naive_int32_exp,
)

from tinydsm.model.fixed import (
    CORDIC_ATAN_Q24,
    CORDIC_GAIN_Q30,
    DEG_180,
    DEG_360,
    EXP2_TABLE_Q30,
    LOG2E_Q30,
    Q16_HALF,
    Q16_MAX,
    Q16_MIN,
    Q16_ONE,
    Q48_MAX,
    Q48_MUL_PRODUCT_MAX,
    div_round_away,
    isqrt64,
    q16_abs,
    q16_add,
    q16_div,
    q16_exp,
    q16_exp2,
    q16_from_float,
    q16_from_int,
    q16_log2,
    q16_mul,
    q16_muldiv,
    q16_rotate_deg,
    q16_sqrt,
    q16_sub,
    q16_to_float,
    q16_wrap_deg,
    q48_mul,
)

ULP = Fraction(1, Q16_ONE)
int32s = st.integers(Q16_MIN, Q16_MAX)
positive_int32s = st.integers(1, Q16_MAX)


def q(x: float) -> int:
    """A Q16.16 literal from a float that is exactly representable."""
    v = x * Q16_ONE
    assert v == int(v), f"{x} is not a Q16.16 value"
    return int(v)


def clamp(x: Fraction | int, lo: int = Q16_MIN, hi: int = Q16_MAX) -> Fraction | int:
    return lo if x < lo else hi if x > hi else x


def round_half_up(x: Fraction) -> int:
    return math.floor(x + Fraction(1, 2))


def round_half_away(x: Fraction) -> int:
    mag = math.floor(abs(x) + Fraction(1, 2))
    return mag if x >= 0 else -mag


# --- conversions ------------------------------------------------------------------------------


def test_from_int_and_to_float_round_trip():
    assert q16_from_int(3) == 3 * Q16_ONE
    assert q16_from_int(-7) == -7 * Q16_ONE
    assert q16_to_float(q16_from_int(123)) == 123.0
    assert q16_to_float(Q16_HALF) == 0.5


def test_from_int_saturates_outside_q16_range():
    assert q16_from_int(32767) == 32767 * Q16_ONE
    assert q16_from_int(32768) == Q16_MAX
    assert q16_from_int(-32768) == Q16_MIN
    assert q16_from_int(-32769) == Q16_MIN


@pytest.mark.parametrize("ulps, expected", [
    (0.5, 1), (-0.5, -1), (1.5, 2), (-1.5, -2), (2.5, 3), (-2.5, -3), (0.49, 0), (-0.49, 0),
])
def test_from_float_rounds_half_away_from_zero_not_to_even(ulps, expected):
    # Python's round() would give 0, 2, 2 for 0.5, 1.5, 2.5 ulp: the firmware rounds away from zero.
    assert q16_from_float(ulps / Q16_ONE) == expected


def test_from_float_saturates_and_refuses_nan():
    assert q16_from_float(1e10) == Q16_MAX
    assert q16_from_float(-1e10) == Q16_MIN
    assert q16_from_float(math.inf) == Q16_MAX
    assert q16_from_float(-math.inf) == Q16_MIN
    assert q16_from_float(-32768.0) == Q16_MIN
    with pytest.raises(ValueError):
        q16_from_float(math.nan)


def test_from_float_saturates_finite_floats_too_large_to_scale():
    # x * 2^16 overflows to inf for |x| > ~2.7e303: still a finite float, still saturates.
    assert q16_from_float(1e304) == Q16_MAX
    assert q16_from_float(-sys.float_info.max) == Q16_MIN


@given(st.floats(allow_nan=False, allow_infinity=False))
@example(sys.float_info.max)
def test_from_float_is_the_exact_half_away_rounding_saturated(x):
    assert q16_from_float(x) == clamp(round_half_away(Fraction(x) * Q16_ONE))


# --- add, sub, abs ----------------------------------------------------------------------------


def test_add_sub_abs_saturate_at_int32_limits():
    assert q16_add(Q16_MAX, 1) == Q16_MAX
    assert q16_add(Q16_MIN, -1) == Q16_MIN
    assert q16_sub(Q16_MIN, 1) == Q16_MIN
    assert q16_sub(Q16_MAX, -1) == Q16_MAX
    assert q16_abs(Q16_MIN) == Q16_MAX
    assert q16_abs(-q(2.5)) == q(2.5)
    assert q16_add(q(1.25), q(-3.5)) == q(-2.25)


# --- products ---------------------------------------------------------------------------------


def test_mul_exact_products():
    assert q16_mul(q(1.5), q(2.25)) == q(3.375)
    assert q16_mul(q(-1.5), q(2.25)) == q(-3.375)
    assert q16_mul(q(-0.5), q(-0.5)) == q(0.25)
    assert q16_mul(Q16_ONE, 12345) == 12345


@pytest.mark.parametrize("a, b, expected", [
    (1, Q16_HALF, 1),  # +0.5 ulp -> 1
    (-1, Q16_HALF, 0),  # -0.5 ulp -> 0 (half up, toward +inf)
    (3, Q16_HALF, 2),  # +1.5 ulp -> 2
    (-3, Q16_HALF, -1),  # -1.5 ulp -> -1
    (1, Q16_HALF - 1, 0),  # just below +0.5 ulp
    (-1, Q16_HALF - 1, 0),  # just above -0.5 ulp
])
def test_mul_rounds_halves_up_for_both_signs(a, b, expected):
    assert q16_mul(a, b) == expected


def test_mul_saturates():
    assert q16_mul(Q16_MAX, Q16_MAX) == Q16_MAX
    assert q16_mul(Q16_MIN, Q16_MIN) == Q16_MAX
    assert q16_mul(Q16_MAX, Q16_MIN) == Q16_MIN
    assert q16_mul(q(200.0), q(200.0)) == Q16_MAX
    assert q16_mul(q(-200.0), q(200.0)) == Q16_MIN


@given(int32s, int32s)
@example(1, Q16_HALF).via("half ulp")
@example(-1, Q16_HALF).via("minus half ulp")
@example(Q16_MIN, Q16_MIN).via("largest product")
def test_mul_is_within_half_ulp_of_exact_and_rounds_ties_up(a, b):
    exact = Fraction(a * b, Q16_ONE)  # in ulps
    got = q16_mul(a, b)
    assert abs(got - clamp(exact)) <= Fraction(1, 2)
    assert got == clamp(round_half_up(exact))


# q48_mul's domain is |a*b| <= 2^63 - 2^15 - 1: a*b + 2^15 must fit int64 for both signs.
PRODUCT_EDGE = Q48_MUL_PRODUCT_MAX


@st.composite
def q48_operands(draw):
    """Operands with |a*b| anywhere up to the edge of the domain, both signs."""
    b = draw(st.integers(-(1 << 62), 1 << 62).filter(bool))
    a_max = PRODUCT_EDGE // abs(b)
    a = draw(st.integers(-a_max, a_max) | st.sampled_from([a_max, -a_max]))
    return a, b


@given(q48_operands())
@example((Q16_MIN, Q16_MIN)).via("the int32 x int32 extreme: 2^62")
@example((PRODUCT_EDGE, 1)).via("the positive edge")
@example((-PRODUCT_EDGE, 1)).via("the negative edge")
@example((-1, Q16_HALF)).via("minus half ulp")
def test_q48_mul_is_the_half_up_product_and_the_c_port_gives_it(ab):
    a, b = ab
    got = q48_mul(a, b)
    assert got == round_half_up(Fraction(a * b, Q16_ONE))
    assert got == c_q48_mul(a, b)


@pytest.mark.parametrize("a, b", [
    (PRODUCT_EDGE + 1, 1), (1 << 32, 1 << 31), (1 << 46, 1 << 46), (Q48_MAX, Q48_MAX), (-(1 << 46), 1 << 46),
])
def test_q48_mul_refuses_products_beyond_int64_where_c_would_overflow(a, b):
    with pytest.raises(ValueError, match="int64"):
        q48_mul(a, b)
    with pytest.raises(CWidthError):
        c_q48_mul(a, b)


def test_q48_mul_domain_is_symmetric():
    # C could still round a*b = -(2^63 - 2^15); the contract is |a*b| <= the edge for both signs
    assert q48_mul(-PRODUCT_EDGE, 1) == round_half_up(Fraction(-PRODUCT_EDGE, Q16_ONE))
    with pytest.raises(ValueError):
        q48_mul(-PRODUCT_EDGE - 1, 1)


def test_q48_mul_holds_products_beyond_int32():
    assert q48_mul(q(150.0), q(100.0)) == 15000 * Q16_ONE
    assert q48_mul(q48_mul(q(150.0), q(100.0)), q(4.0)) == 60000 * Q16_ONE  # > Q16_MAX
    assert q48_mul(q(-0.5), q(0.5)) == q(-0.25)


# --- quotients --------------------------------------------------------------------------------


@pytest.mark.parametrize("a, b, expected", [
    (q(1.0), q(4.0), q(0.25)),
    (q(-3.375), q(1.5), q(-2.25)),
    (1, q(2.0), 1),  # +0.5 ulp -> 1
    (-1, q(2.0), -1),  # -0.5 ulp -> -1 (away from zero)
    (1, q(-2.0), -1),
    (-1, q(-2.0), 1),
    (3, q(2.0), 2),  # +1.5 ulp -> 2
    (-3, q(2.0), -2),  # -1.5 ulp -> -2
    (q(1.0), q(3.0), 21845),  # 21845.33 ulp
    (q(2.0), q(3.0), 43691),  # 43690.67 ulp
    (q(-2.0), q(3.0), -43691),
])
def test_div_rounds_half_away_from_zero(a, b, expected):
    assert q16_div(a, b) == expected


def test_div_by_zero_saturates_to_the_sign_of_the_dividend():
    assert q16_div(5, 0) == Q16_MAX
    assert q16_div(-5, 0) == Q16_MIN
    assert q16_div(Q16_MIN, 0) == Q16_MIN
    assert q16_div(0, 0) == 0


def test_div_saturates():
    assert q16_div(Q16_MIN, -Q16_ONE) == Q16_MAX  # +32768 does not fit
    assert q16_div(q(30000.0), q(0.5)) == Q16_MAX
    assert q16_div(q(-30000.0), q(0.5)) == Q16_MIN
    assert q16_div(Q16_MAX, 1) == Q16_MAX


@given(int32s, int32s)
@example(1, q(2.0)).via("half ulp")
@example(-1, q(2.0)).via("minus half ulp")
@example(Q16_MIN, -1).via("most positive quotient")
@example(7, 0).via("division by zero")
def test_div_is_within_half_ulp_of_exact_and_rounds_ties_away(a, b):
    got = q16_div(a, b)
    if b == 0:
        assert got == (0 if a == 0 else Q16_MAX if a > 0 else Q16_MIN)
        return
    exact = Fraction(a * Q16_ONE, b)
    assert abs(got - clamp(exact)) <= Fraction(1, 2)
    assert got == clamp(round_half_away(exact))


@given(int32s, int32s, int32s)
def test_muldiv_rounds_once_half_away_saturated(a, b, c):
    got = q16_muldiv(a, b, c)
    if c == 0:
        n = a * b
        assert got == (0 if n == 0 else Q16_MAX if n > 0 else Q16_MIN)
    else:
        assert got == clamp(round_half_away(Fraction(a * b, c)))


# --- square root ------------------------------------------------------------------------------


def test_isqrt64_is_exact_and_refuses_out_of_range():
    assert isqrt64(0) == 0
    assert isqrt64(15) == 3
    assert isqrt64(16) == 4
    assert isqrt64((1 << 64) - 1) == (1 << 32) - 1
    with pytest.raises(ValueError):
        isqrt64(-1)
    with pytest.raises(ValueError):
        isqrt64(1 << 64)


def test_sqrt_examples():
    assert q16_sqrt(q(4.0)) == q(2.0)
    assert q16_sqrt(q(2.25)) == q(1.5)
    assert q16_sqrt(Q16_ONE) == Q16_ONE
    assert q16_sqrt(0) == 0
    assert q16_sqrt(-Q16_ONE) == 0
    assert q16_sqrt(q(2.0)) == math.isqrt(2 << 32)  # 1.41421... floored


@given(st.integers(0, Q16_MAX))
@example(Q16_MAX)
@example(1)
def test_sqrt_is_the_floor_of_the_exact_root(a):
    # exact root in ulps is sqrt(a * 2^16); floor means 0 <= exact - got < 1 ulp
    got = q16_sqrt(a)
    assert got * got <= a * Q16_ONE < (got + 1) ** 2


# --- log2 -------------------------------------------------------------------------------------


@pytest.mark.parametrize("k", range(0, 31))
def test_log2_of_powers_of_two_is_exact(k):
    assert q16_log2(1 << k) == (k - 16) * Q16_ONE


#: 2^14.5 and 2^13.5 in Q16.16, rounded up: their mantissa 1518500250 (Q1.30) squares to exactly
#: 2^31, 2.0, at log2's first fraction bit, which is set at 2.0 (y >= 2), so log2 is k + 0.5.
EXACT_HALF_POWERS = ((1518500250, 14 * Q16_ONE + Q16_HALF), (759250125, 13 * Q16_ONE + Q16_HALF))


@pytest.mark.parametrize("a, expected", EXACT_HALF_POWERS)
def test_log2_sets_a_bit_whose_squaring_lands_exactly_on_two(a, expected):
    assert math.floor(math.log2(a / Q16_ONE) * Q16_ONE) == expected  # exact: the result is its floor
    assert q16_log2(a) == c_q16_log2(a) == expected


def log2_steps(count: int) -> list[int]:
    """Inputs beside ``count`` of the points where log2's result steps by one ulp, in the top octave
    (the mantissa is the input itself): there a unit of error in a squaring flips a result bit."""
    out = []
    for r in range(14 * Q16_ONE, 15 * Q16_ONE, Q16_ONE // count):
        a = math.ceil(2.0 ** (r / Q16_ONE) * Q16_ONE)
        out += [a - 1, a]
    return out


def test_log2_equals_its_c_port_where_its_result_steps():
    assert all(q16_log2(a) == c_q16_log2(a) for a in log2_steps(1024))


def test_log2_of_non_positive_is_q16_min():
    assert q16_log2(0) == Q16_MIN
    assert q16_log2(-Q16_ONE) == Q16_MIN
    assert q16_log2(Q16_MIN) == Q16_MIN


@given(positive_int32s)
@example(1)
@example(3)
@example(Q16_ONE - 1)
@example(Q16_ONE + 1)
@example(3 * Q16_ONE)
@example(Q16_MAX)
def test_log2_is_within_2_ulp_over_the_whole_positive_range(a):
    exact = math.log2(a / Q16_ONE) * Q16_ONE
    assert abs(q16_log2(a) - exact) <= 2


# --- exp2 and exp -----------------------------------------------------------------------------


def test_exp2_examples():
    assert q16_exp2(0) == Q16_ONE
    assert q16_exp2(q(3.0)) == q(8.0)
    assert q16_exp2(q(-2.0)) == q(0.25)
    assert q16_exp2(q(15.0)) == Q16_MAX
    assert q16_exp2(q(-18.0)) == 0


@given(st.integers(-17 * Q16_ONE, 15 * Q16_ONE))
@example(15 * Q16_ONE - 1)
@example(-17 * Q16_ONE)
def test_exp2_is_within_its_relative_bound(x):
    exact = 2.0 ** (x / Q16_ONE) * Q16_ONE
    assert abs(q16_exp2(x) - min(exact, Q16_MAX)) <= exact * 2.0 ** -26 + 1


def test_exp_examples():
    assert q16_exp(0) == Q16_ONE
    assert abs(q16_exp(Q16_ONE) - math.e * Q16_ONE) <= 2 + math.e * Q16_ONE * 2.0 ** -25
    assert q16_exp(q(-20.0)) == 0
    assert q16_exp(q(11.0)) == Q16_MAX  # e^11 = 59874 > 32768


@given(st.integers(-16 * Q16_ONE, 10 * Q16_ONE))
@example(10 * Q16_ONE)
@example(q(9.75))
@example(-16 * Q16_ONE)
def test_exp_is_within_its_stated_bound(x):
    # docstring: "Error <= 2 ulp + 2^-16 relative for |x| <= 16"
    exact = math.exp(x / Q16_ONE) * Q16_ONE
    assert abs(q16_exp(x) - exact) <= 2 + exact * 2.0 ** -16


@given(st.integers(-16 * Q16_ONE, 0))
def test_exp_of_the_sa_acceptance_range_is_within_one_ulp(x):
    # docstring: for x <= 0 "the error below 1 ulp"
    assert abs(q16_exp(x) - math.exp(x / Q16_ONE) * Q16_ONE) < 1


# --- angle wrap -------------------------------------------------------------------------------


@pytest.mark.parametrize("deg, expected", [
    (0.0, 0.0), (179.5, 179.5), (180.0, -180.0), (-180.0, -180.0), (190.0, -170.0),
    (-190.0, 170.0), (360.0, 0.0), (540.0, -180.0), (-359.5, 0.5), (725.25, 5.25),
])
def test_wrap_deg_examples(deg, expected):
    assert q16_wrap_deg(q(deg)) == q(expected)


@given(int32s)
@example(Q16_MIN)
@example(Q16_MAX)
@example(DEG_180)
@example(-DEG_180 - 1)
def test_wrap_deg_lands_in_half_open_range_and_is_congruent(a):
    w = q16_wrap_deg(a)
    assert -DEG_180 <= w < DEG_180
    assert (w - a) % DEG_360 == 0


# --- rotation ---------------------------------------------------------------------------------


def rotate_exact(x: int, y: int, angle: int) -> tuple[float, float]:
    th = math.radians(angle / Q16_ONE)
    c, s = math.cos(th), math.sin(th)
    return x * c - y * s, x * s + y * c


@pytest.mark.parametrize("deg, expected", [
    (90.0, (0.0, 1.0)), (-90.0, (0.0, -1.0)), (180.0, (-1.0, 0.0)), (-180.0, (-1.0, 0.0)),
    (270.0, (0.0, -1.0)), (0.0, (1.0, 0.0)), (45.0, (math.sqrt(0.5), math.sqrt(0.5))),
])
def test_rotate_unit_vector_examples(deg, expected):
    x, y = q16_rotate_deg(q(100.0), 0, q(deg))
    assert abs(x - expected[0] * 100 * Q16_ONE) <= 3 + 100 * Q16_ONE * 2.0 ** -21
    assert abs(y - expected[1] * 100 * Q16_ONE) <= 3 + 100 * Q16_ONE * 2.0 ** -21


vec_components = st.integers(-(1 << 30) + 1, (1 << 30) - 1)


@given(vec_components, vec_components, int32s)
@example(0, 0, q(37.0))
@example((1 << 30) - 1, (1 << 30) - 1, q(135.0))
@example(-(1 << 30) + 1, 0, q(90.0))
@example(q(50.0), q(-3.0), q(-99.875))
def test_rotate_is_within_its_bound_of_the_float_rotation(x, y, angle):
    # docstring: "Error per component <= 3 ulp + |v| * 2^-21"
    ex, ey = rotate_exact(x, y, angle)
    gx, gy = q16_rotate_deg(x, y, angle)
    bound = 3 + math.hypot(x, y) * 2.0 ** -21
    assert abs(gx - ex) <= bound
    assert abs(gy - ey) <= bound


@given(vec_components, vec_components, int32s)
def test_rotate_preserves_the_norm(x, y, angle):
    norm = math.hypot(x, y)
    gx, gy = q16_rotate_deg(x, y, angle)
    assert abs(math.hypot(gx, gy) - norm) <= 5 + norm * 2.0 ** -20


@given(vec_components, vec_components, int32s)
def test_rotate_depends_on_the_angle_mod_360_only(x, y, angle):
    assert q16_rotate_deg(x, y, angle) == q16_rotate_deg(x, y, q16_wrap_deg(angle))


# --- the tables are literals; their float derivation checks them ------------------------------


def _derivations() -> list[tuple[str, int, float]]:
    rows = [(f"EXP2_TABLE_Q30[{j - 1}]", EXP2_TABLE_Q30[j - 1], 2.0 ** (2.0 ** -j) * (1 << 30)) for j in range(1, 17)]
    rows += [(f"CORDIC_ATAN_Q24[{i}]", CORDIC_ATAN_Q24[i], math.degrees(math.atan(2.0 ** -i)) * (1 << 24))
             for i in range(24)]
    gain = (1 << 30) / math.prod(math.sqrt(1 + 2.0 ** (-2 * i)) for i in range(24))
    return rows + [("CORDIC_GAIN_Q30", CORDIC_GAIN_Q30, gain),
                   ("LOG2E_Q30", LOG2E_Q30, math.log2(math.e) * (1 << 30))]


@pytest.mark.parametrize("name, literal, derived", [pytest.param(*row, id=row[0]) for row in _derivations()])
def test_table_literal_is_its_float_derivation_rounded(name, literal, derived):
    # a double's relative error is 2^-52 (below 1e-6 of these values): far from a rounding tie
    assert abs(derived - math.floor(derived) - 0.5) > 1e-3, f"{name} is too near a tie to check in doubles"
    assert literal == round(derived)
    assert 0 < literal <= Q16_MAX  # every entry is an int32 constant in C


def test_tables_have_their_lengths():
    assert (len(EXP2_TABLE_Q30), len(CORDIC_ATAN_Q24)) == (16, 24)


# --- C widths: the model equals its int32/int64 C port over each whole domain ------------------

int64s = st.integers(INT64_MIN, INT64_MAX)


int32_edges = int32s | st.sampled_from([Q16_MIN, Q16_MAX, -1, 0, 1])


@pytest.mark.parametrize("model, port", [
    (q16_add, c_q16_add), (q16_sub, c_q16_sub), (q16_mul, c_q16_mul), (q16_div, c_q16_div),
], ids=lambda f: f.__name__)
@given(a=int32_edges, b=int32_edges)
def test_binary_operations_equal_their_c_port_on_all_of_int32(model, port, a, b):
    assert model(a, b) == port(a, b)


@given(int32s, int32s, int32s)
@example(Q16_MIN, Q16_MIN, 1).via("largest product, saturates")
@example(Q16_MIN, Q16_MIN, -1)
@example(Q16_MIN, Q16_MAX, 0).via("division by zero")
@example(3, 1, 2).via("a tie")
def test_muldiv_equals_its_c_port_on_all_of_int32(a, b, c):
    assert q16_muldiv(a, b, c) == c_q16_muldiv(a, b, c)


@given(int64s.filter(lambda v: v != INT64_MIN), int64s.filter(lambda v: v not in (0, INT64_MIN)))
@example(INT64_MAX, INT64_MAX)
@example(-INT64_MAX, 2).via("a negative tie rounds away")
@example(INT64_MAX, -2)
@example(7, 2)
@example(-7, 2)
def test_div_round_away_equals_the_truncating_c_formulation(num, den):
    got = div_round_away(num, den)
    assert got == c_div_round_away(num, den)
    assert got == round_half_away(Fraction(num, den))


@given(st.integers(0, Q16_MAX))
@example(Q16_MAX)
def test_sqrt_equals_its_bit_by_bit_c_port(a):
    assert q16_sqrt(a) == c_q16_sqrt(a)
    assert isqrt64(a << 16) == c_isqrt64(a << 16)


def test_isqrt64_port_at_the_uint64_edge():
    for n in ((1 << 64) - 1, (1 << 62), (1 << 62) - 1, (1 << 32) ** 2 - 1, 0):
        assert c_isqrt64(n) == isqrt64(n)


@given(int32s)
@example(1)
@example(Q16_MAX)
@example(Q16_MIN)
def test_log2_equals_its_c_port(a):
    assert q16_log2(a) == c_q16_log2(a)


@given(int32s)
@example(Q16_MIN)
@example(Q16_MAX)
@example(15 * Q16_ONE - 1)
@example(-17 * Q16_ONE)
@example(-17 * Q16_ONE - 1)
def test_exp2_equals_its_c_port(x):
    assert q16_exp2(x) == c_q16_exp2(x)


def test_exp2_refuses_an_argument_beyond_int32():
    with pytest.raises(ValueError):
        q16_exp2(Q16_MIN - 1)
    with pytest.raises(ValueError):
        q16_exp2(Q16_MAX + 1)


def exp_unbounded(x: int) -> int:
    """The exp of the unbounded integers, no clamp: the reference the saturations must not change."""
    y = (x * LOG2E_Q30 + (1 << 29)) >> 30
    i = y >> 16
    return Q16_MAX if i >= 15 else 0 if i < -17 else q16_exp2(y)


def _exp2_argument_wraps(x: int) -> bool:
    return (x * LOG2E_Q30 + (1 << 29)) >> 30 < Q16_MIN


#: The largest x whose x * log2(e) falls below INT32_MIN in Q16.16: an int32 port of the
#: old text wrapped the exp2 argument from here down (x < -22,713 in value).
_x0 = -((1 << 61) // LOG2E_Q30)
EXP_WRAP_EDGE = max(x for x in range(_x0 - 3, _x0 + 3) if _exp2_argument_wraps(x))


def test_exp_of_a_very_negative_x_is_0_where_a_wrapping_port_gave_q16_max():
    x = EXP_WRAP_EDGE
    assert -22714 * Q16_ONE < x < -22713 * Q16_ONE
    assert _exp2_argument_wraps(x) and not _exp2_argument_wraps(x + 1)
    assert naive_int32_exp(x) == Q16_MAX  # SA would accept every worse candidate
    assert q16_exp(x) == c_q16_exp(x) == 0
    assert q16_exp(Q16_MIN) == c_q16_exp(Q16_MIN) == 0


@given(int64s | st.integers(-(1 << 40), 1 << 40) | st.integers(-20 * Q16_ONE, 12 * Q16_ONE))
@example(INT64_MIN)
@example(INT64_MAX)
@example(Q16_MIN - 1)
@example(Q16_MAX + 1)
@example(EXP_WRAP_EDGE)
@example(EXP_WRAP_EDGE + 1)
@example(0)
def test_exp_equals_its_c_port_and_the_unbounded_formula_for_every_int64(x):
    got = q16_exp(x)
    assert got == c_q16_exp(x)
    assert got == exp_unbounded(x)


@given(int32s)
@example(Q16_MIN)
@example(Q16_MAX)
@example(DEG_180)
@example(DEG_180 - 1)
@example(-DEG_180)
@example(-DEG_180 - 1)
@example(-DEG_360)
@example(Q16_MAX - DEG_180 + 1).via("a + 180 would overflow int32")
def test_wrap_deg_equals_the_truncating_remainder_with_a_sign_fix(a):
    assert q16_wrap_deg(a) == c_q16_wrap_deg(a)


def test_rotation_of_1500_1500_by_45_deg_is_exact_in_int64():
    # The single int64 product xs * G overflowed here (|v| above about 2,100 mm): the split one does not.
    x = y = 1500 * Q16_ONE
    with pytest.raises(CWidthError):
        c_q16_rotate_deg(x, y, 45 * Q16_ONE, gain=naive_gain)
    got = q16_rotate_deg(x, y, 45 * Q16_ONE)
    assert got == c_q16_rotate_deg(x, y, 45 * Q16_ONE)
    ex, ey = rotate_exact(x, y, 45 * Q16_ONE)
    bound = 3 + math.hypot(x, y) * 2.0 ** -21
    assert abs(got[0] - ex) <= bound and abs(got[1] - ey) <= bound


corner = st.sampled_from([Q16_MIN, Q16_MAX, -(1 << 30) + 1, (1 << 30) - 1, 0, -1])


@given(int32s | corner, int32s | corner, int32s | st.sampled_from([Q16_MIN, Q16_MAX, DEG_180, -DEG_180, q(90.0)]))
@example(Q16_MIN, Q16_MIN, q(135.0)).via("the longest vector, pre-rotated by 180")
@example(Q16_MAX, Q16_MAX, q(45.0)).via("saturates")
@example((1 << 30) - 1, (1 << 30) - 1, q(-45.0))
def test_rotate_equals_its_c_port_on_all_of_int32(x, y, angle):
    assert q16_rotate_deg(x, y, angle) == c_q16_rotate_deg(x, y, angle)


def test_rotate_saturates_a_component_beyond_int32():
    # |v| = 2^31 sqrt 2 lands on the y axis: it does not fit, and saturates instead of wrapping.
    assert q16_rotate_deg(Q16_MAX, Q16_MAX, q(45.0))[1] == Q16_MAX
    assert q16_rotate_deg(Q16_MIN, Q16_MIN, q(45.0))[1] == Q16_MIN
