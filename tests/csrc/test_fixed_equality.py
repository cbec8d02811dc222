"""The C++ fixed point (csrc/src/fixed.cpp) is tinydsm/model/fixed.py bit for bit, over each
function's whole documented domain (docs/fixed-point.md) and at its edges: the saturations,
the exact halves of every rounding, the exp wrap edge near -22,713, CORDIC at the int32
limits and q48_mul at its bound. Outside a narrower domain the runtime returns the value
its header states, where the model raises. The pinned tables are the model's literals."""

from __future__ import annotations

import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from tinydsm.model import fixed
from tinydsm.model.fixed import (
    DEG_180,
    DEG_360,
    LOG2E_Q30,
    Q16_HALF,
    Q16_MAX,
    Q16_MIN,
    Q16_ONE,
    Q48_MUL_PRODUCT_MAX,
    CORDIC_ATAN_Q24,
    CORDIC_GAIN_Q30,
    EXP2_TABLE_Q30,
)

INT64_MIN, INT64_MAX = -(1 << 63), (1 << 63) - 1
int32s = st.integers(Q16_MIN, Q16_MAX)
int64s = st.integers(INT64_MIN, INT64_MAX)
#: Small magnitudes and values near one, where the roundings are decided.
near = st.integers(-4 * Q16_ONE, 4 * Q16_ONE)
q16 = int32s | near | st.sampled_from([0, 1, -1, Q16_ONE, -Q16_ONE, Q16_HALF, -Q16_HALF, Q16_MAX, Q16_MIN])

#: The largest x whose x * log2(e) falls below INT32_MIN in Q16.16 (tests/model/test_fixed.py).
_x0 = -((1 << 61) // LOG2E_Q30)
EXP_WRAP_EDGE = max(x for x in range(_x0 - 3, _x0 + 3) if (x * LOG2E_Q30 + (1 << 29)) >> 30 < Q16_MIN)


def table(native, which: int) -> list[int]:
    out = native.ffi.new("int64_t[64]")
    n = native.lib.dsm_fixed_table(which, out, 64)
    return list(out)[:n]


def test_the_pinned_tables_and_constants_are_the_models_literals(native):
    assert table(native, 0) == list(EXP2_TABLE_Q30)
    assert table(native, 1) == list(CORDIC_ATAN_Q24)
    assert table(native, 2) == [LOG2E_Q30, CORDIC_GAIN_Q30]
    assert table(native, 3) == [Q16_ONE, Q16_HALF, Q16_MAX, Q16_MIN, DEG_180, DEG_360, Q48_MUL_PRODUCT_MAX]
    assert table(native, 9) == []


@given(int64s | int32s)
@example(Q16_MAX + 1)
@example(Q16_MIN - 1)
@example(INT64_MIN)
def test_sat(native, x):
    assert native.lib.dsm_q16_sat(x) == fixed.q16_sat(x)


@given(int32s)
@example(Q16_MIN)
@example(Q16_MAX)
@example(1 << 15)
@example(-(1 << 15))
@example((1 << 15) - 1)
@example(-(1 << 15) - 1)
def test_from_int_and_abs(native, n):
    assert native.lib.dsm_q16_from_int(n) == fixed.q16_from_int(n)
    assert native.lib.dsm_q16_abs(n) == fixed.q16_abs(n)


@given(q16, q16)
@example(Q16_MAX, 1)
@example(Q16_MIN, -1)
@example(Q16_MIN, Q16_MAX)
def test_add_and_sub(native, a, b):
    assert native.lib.dsm_q16_add(a, b) == fixed.q16_add(a, b)
    assert native.lib.dsm_q16_sub(a, b) == fixed.q16_sub(a, b)


@given(q16, q16)
@example(1, Q16_HALF)  # +0.5 ulp rounds up
@example(-1, Q16_HALF)  # -0.5 ulp rounds up, to 0
@example(3, Q16_HALF)
@example(-3, Q16_HALF)
@example(Q16_MIN, Q16_MIN)  # 2^62, saturates
@example(Q16_MIN, Q16_ONE)
@example(Q16_MAX, Q16_MAX)
def test_mul(native, a, b):
    assert native.lib.dsm_q16_mul(a, b) == fixed.q16_mul(a, b)


@given(q16, q16)
@example(1, 2 * Q16_ONE)  # exact half: away from zero
@example(-1, 2 * Q16_ONE)
@example(1, -2 * Q16_ONE)
@example(Q16_MIN, -1)
@example(Q16_MIN, 1)
@example(Q16_MAX, 1)
@example(7, 0)
@example(-7, 0)
@example(0, 0)
def test_div(native, a, b):
    assert native.lib.dsm_q16_div(a, b) == fixed.q16_div(a, b)


@given(q16, q16, q16)
@example(1, 1, 2)
@example(-1, 1, 2)
@example(1, -3, 2)
@example(Q16_MIN, Q16_MIN, 1)
@example(Q16_MIN, Q16_MIN, -1)
@example(Q16_MIN, Q16_MIN, Q16_MIN)
@example(Q16_MIN, Q16_MAX, 0)
@example(5, -3, 0)
@example(0, 9, 0)
def test_muldiv(native, a, b, c):
    assert native.lib.dsm_q16_muldiv(a, b, c) == fixed.q16_muldiv(a, b, c)


div_domain = st.integers(INT64_MIN + 1, INT64_MAX)


@given(div_domain | st.integers(-1000, 1000), div_domain.filter(bool) | st.integers(1, 9) | st.integers(-9, -1))
@example(5, 2)
@example(-5, 2)
@example(5, -2)
@example(-5, -2)
@example(INT64_MAX, 2)
@example(INT64_MAX, -1)
@example(-INT64_MAX, INT64_MAX)
@example(1, INT64_MAX)
@example(INT64_MAX // 2 + 1, INT64_MAX)  # |r| = |den| - |r| + 1: rounds away
def test_div_round_away_over_its_domain(native, num, den):
    assert native.lib.dsm_div_round_away(num, den) == fixed.div_round_away(num, den)


def test_div_round_away_outside_its_domain(native):
    lib = native.lib
    assert lib.dsm_div_round_away(7, 0) == 0
    # INT64_MIN operands: the model's value, saturated where it leaves int64
    assert lib.dsm_div_round_away(INT64_MIN, 2) == fixed.div_round_away(INT64_MIN, 2)
    assert lib.dsm_div_round_away(INT64_MIN, 3) == fixed.div_round_away(INT64_MIN, 3)
    assert lib.dsm_div_round_away(INT64_MIN, 1) == INT64_MIN
    assert lib.dsm_div_round_away(INT64_MIN, -1) == INT64_MAX
    assert lib.dsm_div_round_away(5, INT64_MIN) == fixed.div_round_away(5, INT64_MIN) == 0
    assert lib.dsm_div_round_away(-(1 << 62), INT64_MIN) == fixed.div_round_away(-(1 << 62), INT64_MIN) == 1


def _q48_pair(draw):
    a = draw(int64s | int32s | st.integers(-1 << 40, 1 << 40))
    if a == 0:
        return a, draw(int64s)
    bound = Q48_MUL_PRODUCT_MAX // abs(a)
    return a, draw(st.integers(-bound, bound) | st.sampled_from([bound, -bound]))


q48_pairs = st.composite(lambda draw: _q48_pair(draw))()


@given(q48_pairs)
@example((Q16_MIN, Q16_MIN))
@example((1, Q48_MUL_PRODUCT_MAX))  # the bound itself, both signs
@example((-1, Q48_MUL_PRODUCT_MAX))
@example((1, -Q48_MUL_PRODUCT_MAX))
@example((-1, Q16_HALF))  # -0.5 ulp
@example((1, Q16_HALF))
@example((0, INT64_MIN))
def test_q48_mul_over_its_domain(native, pair):
    a, b = pair
    assert native.lib.dsm_q48_mul(a, b) == fixed.q48_mul(a, b)


@given(int64s.filter(bool), int64s.filter(bool))
@example(1, Q48_MUL_PRODUCT_MAX + 1)
@example(-1, Q48_MUL_PRODUCT_MAX + 1)
@example(INT64_MIN, -1)
@example(INT64_MIN, INT64_MIN)
def test_q48_mul_outside_its_domain_saturates_by_sign(native, a, b):
    if abs(a * b) <= Q48_MUL_PRODUCT_MAX:
        assert native.lib.dsm_q48_mul(a, b) == fixed.q48_mul(a, b)
        return
    with pytest.raises(ValueError):
        fixed.q48_mul(a, b)
    assert native.lib.dsm_q48_mul(a, b) == (INT64_MAX if (a < 0) == (b < 0) else INT64_MIN)


@given(st.integers(0, (1 << 64) - 1) | st.integers(0, 1 << 20))
@example(0)
@example(1)
@example((1 << 64) - 1)
@example((1 << 62))
@example((1 << 62) - 1)
@example(((1 << 32) - 1) ** 2)
@example(((1 << 32) - 1) ** 2 - 1)
def test_isqrt64(native, n):
    assert native.lib.dsm_isqrt64(n) == fixed.isqrt64(n)


@given(q16)
@example(Q16_MAX)
@example(Q16_MIN)
@example(0)
@example(1)
@example(Q16_ONE - 1)
@example(Q16_ONE + 1)
@example(3 * Q16_ONE)
@example(1 << 30)
@example((1 << 30) - 1)
def test_sqrt_and_log2(native, a):
    assert native.lib.dsm_q16_sqrt(a) == fixed.q16_sqrt(a)
    assert native.lib.dsm_q16_log2(a) == fixed.q16_log2(a)


@given(int32s | st.integers(-18 * Q16_ONE, 16 * Q16_ONE))
@example(15 * Q16_ONE)
@example(15 * Q16_ONE - 1)
@example(-17 * Q16_ONE)
@example(-17 * Q16_ONE - 1)
@example(14 * Q16_ONE)
@example(0)
@example(-1)
@example(Q16_MIN)
@example(Q16_MAX)
def test_exp2_over_int32(native, x):
    assert native.lib.dsm_q16_exp2(x) == fixed.q16_exp2(x)


@given(int64s | st.integers(-(1 << 40), 1 << 40) | st.integers(-20 * Q16_ONE, 12 * Q16_ONE))
@example(EXP_WRAP_EDGE)
@example(EXP_WRAP_EDGE + 1)
@example(INT64_MIN)
@example(INT64_MAX)
@example(Q16_MIN - 1)
@example(Q16_MAX + 1)
@example(0)
@example(-Q16_ONE)
def test_exp_over_int64(native, x):
    assert native.lib.dsm_q16_exp(x) == fixed.q16_exp(x)


def test_exp_at_the_wrap_edge_is_0_on_both_sides(native):
    assert -22714 * Q16_ONE < EXP_WRAP_EDGE < -22713 * Q16_ONE
    assert native.lib.dsm_q16_exp(EXP_WRAP_EDGE) == fixed.q16_exp(EXP_WRAP_EDGE) == 0


@given(int32s)
@example(Q16_MIN)
@example(Q16_MAX)
@example(DEG_180)
@example(DEG_180 - 1)
@example(-DEG_180)
@example(-DEG_180 - 1)
@example(DEG_360)
@example(-DEG_360)
def test_wrap_deg(native, a):
    assert native.lib.dsm_q16_wrap_deg(a) == fixed.q16_wrap_deg(a)


def test_wrap_deg_at_every_half_turn_its_int32_range_holds(native):
    # the remainder's sign fix meets +-180 itself at a = 180 + 360 k for every k, each side:
    # -540 has the remainder -180, which is already in [-180, 180)
    k_max = Q16_MAX // DEG_360 + 1
    for k in range(-k_max, k_max + 1):
        for a in (DEG_180 + k * DEG_360 + d for d in (-1, 0, 1)):
            if Q16_MIN <= a <= Q16_MAX:
                got = native.lib.dsm_q16_wrap_deg(a)
                assert got == fixed.q16_wrap_deg(a) and -DEG_180 <= got < DEG_180, a


def test_every_function_of_one_argument_agrees_on_a_stride_over_int32(native):
    lib = native.lib
    for a in range(Q16_MIN, Q16_MAX, 104_729 * 41):  # about 1,000 points, a prime stride
        assert lib.dsm_q16_wrap_deg(a) == fixed.q16_wrap_deg(a)
        assert lib.dsm_q16_log2(a) == fixed.q16_log2(a)
        assert lib.dsm_q16_sqrt(a) == fixed.q16_sqrt(a)
        assert lib.dsm_q16_exp2(a) == fixed.q16_exp2(a)
        assert lib.dsm_q16_exp(a) == fixed.q16_exp(a)


def rotate(native, x: int, y: int, angle: int) -> tuple[int, int]:
    ox, oy = native.ffi.new("int32_t *"), native.ffi.new("int32_t *")
    native.lib.dsm_q16_rotate_deg(x, y, angle, ox, oy)
    return ox[0], oy[0]


_DEG_90 = 90 * Q16_ONE
angles = int32s | st.sampled_from([0, _DEG_90, _DEG_90 + 1, -_DEG_90, -_DEG_90 - 1, DEG_180 - 1, -DEG_180])


@given(q16, q16, angles)
@example(Q16_MIN, Q16_MIN, 0)
@example(Q16_MIN, Q16_MIN, DEG_180 - 1)  # the 180 pre-rotation negates INT32_MIN in int64
@example(Q16_MAX, Q16_MAX, 45 * Q16_ONE)  # |v| > 2^31: both components saturate
@example(Q16_MIN, Q16_MAX, -135 * Q16_ONE)
@example(Q16_MAX, Q16_MIN, Q16_MIN)
@example((1 << 30) - 1, (1 << 30) - 1, _DEG_90 + 1)
@example(-(1 << 30) + 1, (1 << 30) - 1, -_DEG_90)
def test_rotate_deg_is_total_on_int32(native, x, y, angle):
    assert rotate(native, x, y, angle) == fixed.q16_rotate_deg(x, y, angle)


def test_the_bit_boundaries_agree(native):
    """Every power of two and its neighbours (log2's msb loop, sqrt's shift, the exp2 integer
    part), and every exp2 integer part from -18 to 15 with the fraction's edges."""
    lib = native.lib
    for b in range(31):
        for a in (1 << b) - 1, 1 << b, (1 << b) + 1, -(1 << b):
            a = fixed.q16_sat(a)
            assert lib.dsm_q16_log2(a) == fixed.q16_log2(a)
            assert lib.dsm_q16_sqrt(a) == fixed.q16_sqrt(a)
            assert lib.dsm_q16_exp2(a) == fixed.q16_exp2(a)
    for i in range(-18, 16):
        for frac in (0, 1, 0x7FFF, 0x8000, 0xFFFE, 0xFFFF):
            x = i * Q16_ONE + frac
            assert lib.dsm_q16_exp2(x) == fixed.q16_exp2(x)
            assert lib.dsm_q16_exp(x) == fixed.q16_exp(x)
