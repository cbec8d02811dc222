"""Fitness f = 1 - ||e|| / sqrt(n), e_i = |o_i - t_i| / r_i, clamped to [0, 1] (Sec. III-A-2).

Hand-computed cases use the skills' fitness vectors of Sec. IV-C with the
built-in millirobot's parameters; properties check the stated 2 ulp bound, and
that the model equals its int32/int64 C port (tests/model/c_ints.py) over the
whole int32 range of t and o and every r >= 0.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import assume, example, given
from hypothesis import strategies as st

from tests.model.c_ints import c_error, c_fitness
from tinydsm.config.robot import load_robot
from tinydsm.model.fitness import E_CLAMP, error, error_vector, fitness
from tinydsm.model.fixed import Q16_MAX, Q16_MIN, Q16_ONE
from tinydsm.model.reasoner import Motion
from tinydsm.model.skills import fitness_vectors

ROBOT = load_robot()


def mm(x: float) -> int:
    return round(x * Q16_ONE)


def f_of(skill: str, dx: float = 0.0, dy: float = 0.0, dpsi: float = 0.0) -> int:
    return fitness(*fitness_vectors(ROBOT.skill(skill), Motion(mm(dx), mm(dy), mm(dpsi))))


def ulps(x: float) -> float:
    return x * Q16_ONE


# --- hand-computed cases from the paper's skill definitions --------------------------------


def test_aml_straight_40mm_is_perfect():
    # t = (max(40, 20), 0, 0), r = (40, 10, 10 deg), o = (40, 0, 0)
    assert f_of("AML", dx=40) == Q16_ONE


def test_aml_standing_still_scores_one_minus_inverse_sqrt3():
    # t0 = max(0, 20) = 20 -> e = (1, 0, 0), f = 1 - 1/sqrt(3)
    assert abs(f_of("AML") - ulps(1 - 1 / math.sqrt(3))) <= 2


def test_aml_lateral_drift_uses_a_quarter_of_t0():
    # dx = 40 -> r1 = 10; dy = 5 -> e1 = 0.5; f = 1 - 0.5 / sqrt(3)
    assert abs(f_of("AML", dx=40, dy=5) - ulps(1 - 0.5 / math.sqrt(3))) <= 2


def test_ama_turn_30deg_in_place_is_perfect():
    assert f_of("AMA", dpsi=30) == Q16_ONE


def test_ama_small_turn_is_held_to_20deg():
    # t2 = max(10, 20) = 20, r2 = 20 -> e2 = 0.5
    assert abs(f_of("AMA", dpsi=10) - ulps(1 - 0.5 / math.sqrt(3))) <= 2


def test_ml_45mm_of_50_scores_0_8():
    # e = |45 - 50| / 25 = 0.2
    assert f_of("ML", dx=45) == round(0.8 * Q16_ONE)


def test_ma_135deg_of_90_scores_0_and_beyond_is_clamped():
    assert f_of("MA", dpsi=135) == 0  # e = 1, n = 1
    assert f_of("MA", dpsi=179) == 0  # e = 1.98: 1 - 1.98 < 0 is clamped
    assert f_of("MA", dpsi=-90) == 0


def test_ma_exact_quarter_turn_is_perfect():
    assert f_of("MA", dpsi=90) == Q16_ONE


def test_ms_closure_error_90_120mm_scores_one_minus_inverse_sqrt2():
    # o = (|dx|, |dy|) = (90, 120), r = 150 -> e = (0.6, 0.8), ||e|| = 1
    assert abs(f_of("MS", dx=-90, dy=120) - ulps(1 - 1 / math.sqrt(2))) <= 2


def test_ms_closed_square_is_perfect_and_sign_does_not_matter():
    assert f_of("MS") == Q16_ONE
    assert f_of("MS", dx=-30, dy=40) == f_of("MS", dx=30, dy=-40)


# --- the function itself ----------------------------------------------------------------------


def test_error_vector_is_the_rounded_quotient_and_clamps_at_16():
    assert error_vector([mm(50)], [mm(25)], [mm(45)]) == [round(0.2 * Q16_ONE)]
    assert error_vector([0], [1], [Q16_MAX]) == [E_CLAMP]
    assert E_CLAMP == 16 * Q16_ONE


def test_vectors_of_unequal_length_are_refused():
    with pytest.raises(ValueError):
        fitness([0, 0], [Q16_ONE], [0, 0])


lengths = st.integers(1, 16)
values = st.integers(Q16_MIN, Q16_MAX)
ranges = st.integers(1, Q16_MAX)


@st.composite
def fitness_inputs(draw, values=values):
    n = draw(lengths)
    t = draw(st.lists(values, min_size=n, max_size=n))
    r = draw(st.lists(ranges, min_size=n, max_size=n))
    o = draw(st.lists(values, min_size=n, max_size=n))
    return t, r, o


def exact_fitness(t, r, o) -> float:
    """The real-valued formula, clamped to [0, 1], in ulps."""
    s = sum((abs(oi - ti) / ri) ** 2 for ti, ri, oi in zip(t, r, o))
    return min(max(1.0 - math.sqrt(s / len(t)), 0.0), 1.0) * Q16_ONE


@given(fitness_inputs())
def test_fitness_is_in_the_unit_interval(args):
    assert 0 <= fitness(*args) <= Q16_ONE


# moderate values (|o - t| / r around 1) so that most draws give 0 < f < 1
near = st.integers(-200 * Q16_ONE, 200 * Q16_ONE)


@given(fitness_inputs(near) | fitness_inputs())
@example(([0], [mm(25)], [mm(5)]))
@example(([mm(20), 0, 0], [mm(20), mm(5), mm(10)], [0, 0, 0]))
@example(([0] * 16, [1] * 16, [1] * 16))
def test_fitness_is_within_2_ulp_of_the_exact_clamped_formula(args):
    assert abs(fitness(*args) - exact_fitness(*args)) <= 2


@given(fitness_inputs())
def test_perfect_observation_scores_one(args):
    t, r, _ = args
    assert fitness(t, r, list(t)) == Q16_ONE


@given(fitness_inputs(), st.data())
def test_a_resolvable_error_scores_below_one(args, data):
    # Any e_i of 4 ulp or more (|o_i - t_i| >= r_i / 2^14) costs at least one ulp of f.
    t, r, o = args
    i = data.draw(st.integers(0, len(t) - 1))
    assume(abs(o[i] - t[i]) * Q16_ONE >= 4 * r[i])
    assert fitness(t, r, o) < Q16_ONE


@given(fitness_inputs(near), st.data())
def test_fitness_does_not_rise_as_one_error_grows(args, data):
    t, r, o = args
    i = data.draw(st.integers(0, len(t) - 1))
    extra = data.draw(st.integers(0, 100 * Q16_ONE))
    worse = list(o)
    worse[i] = o[i] + extra if o[i] >= t[i] else o[i] - extra
    assert fitness(t, r, worse) <= fitness(t, r, o)


@given(fitness_inputs(near), st.permutations(range(16)))
def test_fitness_does_not_depend_on_the_order_of_quantities(args, perm):
    t, r, o = args
    idx = [p for p in perm if p < len(t)]
    assert fitness([t[i] for i in idx], [r[i] for i in idx], [o[i] for i in idx]) == fitness(t, r, o)


# --- C widths: |o - t| reaches 2^32 - 1, r any non-negative int32 -----------------------------

ranges_with_zero = st.integers(0, Q16_MAX)
extremes = st.sampled_from([Q16_MIN, Q16_MAX, 0, -1, 1])


@given(values | extremes, ranges_with_zero | st.sampled_from([0, 1, 2, Q16_MAX]), values | extremes)
@example(Q16_MIN, 1, Q16_MAX).via("the largest difference, 2^32 - 1")
@example(Q16_MAX, 1, Q16_MIN)
@example(Q16_MIN, Q16_MAX, Q16_MAX).via("2^32 - 1 over the largest r: 2.0")
@example(0, 1, 16).via("exactly 16 r: the clamp")
@example(0, 1, 15).via("just below the clamp")
@example(0, 3, 1).via("a third")
@example(0, 2, 1).via("a half")
@example(0, 0, 0).via("r = 0, no error")
@example(0, 0, 1).via("r = 0, any error")
def test_error_equals_its_c_port_and_the_exact_clamped_quotient(t, r, o):
    got = error(t, r, o)
    assert got == c_error(t, r, o)
    d = abs(o - t)
    if r == 0:
        assert got == (0 if d == 0 else E_CLAMP)
    else:
        exact = min(d * Q16_ONE / r, E_CLAMP)
        assert abs(got - exact) <= 0.5


def test_error_at_the_int32_extremes():
    assert error(Q16_MIN, 1, Q16_MAX) == E_CLAMP
    assert error(Q16_MIN, Q16_MAX, Q16_MAX) == 2 * Q16_ONE  # (2^32 - 1) / (2^31 - 1) = 2 + 2^-31
    assert error(Q16_MIN, 1 << 28, Q16_MAX) == E_CLAMP  # 16 - 2^-28: divided (d < 16 r), rounds to 16
    assert error(Q16_MIN, 1 << 29, Q16_MAX) == 8 * Q16_ONE  # 8 - 2^-29


def test_a_negative_range_is_refused():
    with pytest.raises(ValueError, match="negative"):
        error(0, -1, 0)


@given(fitness_inputs(values | extremes))
@example(([Q16_MIN] * 16, [1] * 16, [Q16_MAX] * 16)).via("16 clamped errors")
@example(([Q16_MIN] * 16, [Q16_MAX] * 16, [Q16_MAX] * 16))
@example(([0], [0], [0]))
def test_fitness_equals_its_c_port_over_all_of_int32(args):
    assert fitness(*args) == c_fitness(*args)
