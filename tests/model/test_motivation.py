"""Intrinsic motivation m = n * p * d (Sec. III-C, Appendix A) with Table im-param.

Parameters are Q16.16, so e.g. beta = 0.1 is held as 6554 / 2^16. Each hand case
checks (1) the exact value of the formula with the held parameters, to the
rounding the docstring states, and (2) the paper's printed number, to within
the parameters' own quantisation.
"""

from __future__ import annotations

import dataclasses
import math
from fractions import Fraction

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tinydsm.config.robot import load_robot
from tinydsm.model.fixed import Q16_MAX, Q16_ONE, q16_from_float, q16_log2, q16_to_float
from tinydsm.model import motivation as motivation_module
from tinydsm.model.motivation import difficulty, motivation, novelty_next, progress, select
from tinydsm.model.rng import Rng

IM = load_robot().im  # Table im-param: N_init 50, N_limit 100, beta 0.1, gamma 0.003, p 80 / 20
LITERAL = dataclasses.replace(IM, progress_post="literal")
THR = IM.f_threshold  # 0.95


def q(x: float) -> int:
    return q16_from_float(x)


def F(v: int) -> Fraction:
    """A Q16.16 integer as the exact rational it stands for."""
    return Fraction(v, Q16_ONE)


def test_table_im_param_is_the_default():
    assert (q16_to_float(IM.N_init), q16_to_float(IM.N_limit)) == (50.0, 100.0)
    assert IM.beta == q(0.1) and IM.gamma == q(0.003) and THR == q(0.95)
    assert (IM.p_scale, IM.p_offset, IM.p_post) == (q(80.0), q(20.0), q(20.0))
    assert IM.progress_post == "complement"


# --- novelty ----------------------------------------------------------------------------------


def test_novelty_decays_by_beta_when_executed():
    n = novelty_next(IM.N_init, True, IM)
    assert abs(F(n) - F(IM.N_init) * (1 - F(IM.beta))) <= F(1) / 2
    assert abs(q16_to_float(n) - 45.0) <= 50 * 0.5 / Q16_ONE + 1 / Q16_ONE  # beta's own rounding


def test_novelty_grows_by_gamma_toward_the_limit_otherwise():
    n = novelty_next(IM.N_init, False, IM)
    exact = F(IM.N_init) + F(IM.gamma) * (F(IM.N_limit) - F(IM.N_init))
    assert abs(F(n) - exact) <= F(1) / 2
    assert abs(q16_to_float(n) - 50.15) <= 50 * 0.5 / Q16_ONE + 1 / Q16_ONE  # 50 + 0.003 * 50


@given(st.integers(0, 100 * Q16_ONE), st.booleans())
def test_novelty_stays_within_zero_and_the_limit(n, executed):
    nxt = novelty_next(n, executed, IM)
    assert 0 <= nxt <= IM.N_limit
    assert nxt <= n if executed else nxt >= n


def test_novelty_of_a_neglected_skill_approaches_the_limit():
    n = IM.N_init
    for _ in range(5000):
        n = novelty_next(n, False, IM)
    assert IM.N_limit - n <= math.ceil(0.5 / q16_to_float(IM.gamma))  # stalls below half an ulp step


# --- progress ---------------------------------------------------------------------------------


def test_progress_below_threshold_is_the_linear_ramp():
    f = q(0.5)
    p = progress(f, THR, IM)
    exact = F(f) * F(IM.p_scale) / F(THR) + F(IM.p_offset)
    assert abs(F(p) - exact) <= F(1) / 2  # one rounding (q16_muldiv)
    assert abs(q16_to_float(p) - (0.5 * 80 / 0.95 + 20)) < 1e-3  # 62.105..., paper's parameters


def test_progress_just_below_threshold_is_p_scale_plus_p_offset():
    assert abs(q16_to_float(progress(THR - 1, THR, IM)) - 100.0) < 1e-2


def test_progress_at_zero_fitness_is_p_offset():
    assert progress(0, THR, IM) == IM.p_offset


@pytest.mark.parametrize("f", [0.95, 0.96, 1.0])
def test_progress_above_threshold_literal_is_one_minus_f_p_offset(f):
    p = progress(q(f), THR, LITERAL)
    assert abs(F(p) - (1 - F(q(f)) * F(IM.p_offset))) <= F(1) / 2
    assert abs(q16_to_float(p) - (1 - f * 20)) < 1e-3  # about -18: negative, as printed
    assert p < 0


@pytest.mark.parametrize("f", [0.95, 0.96, 1.0])
def test_progress_above_threshold_complement_is_one_minus_f_times_p_post(f):
    p = progress(q(f), THR, IM)
    assert abs(F(p) - (1 - F(q(f))) * F(IM.p_post)) <= F(1) / 2
    assert abs(q16_to_float(p) - (1 - f) * 20) < 1e-3
    assert p >= 0


def test_progress_complement_grows_with_p_post():
    # high_postslope (p_post = 35) keeps mastered skills more attractive than baseline (20)
    steep = dataclasses.replace(IM, p_post=q(35.0))
    assert progress(q(0.96), THR, steep) > progress(q(0.96), THR, IM)
    assert abs(q16_to_float(progress(q(0.96), THR, steep)) - 1.4) < 1e-3


SLOPE = dataclasses.replace(IM, progress_post="slope")


@pytest.mark.parametrize("f", [0.95, 0.97, 0.99, 1.0])
def test_progress_above_threshold_slope_falls_from_one_with_slope_p_post(f):
    p = progress(q(f), THR, SLOPE)
    assert abs(q16_to_float(p) - (1 - (q16_to_float(q(f)) - q16_to_float(THR)) * 20)) < 1e-3


def test_progress_slope_equals_complement_for_the_baseline():
    # 1 - (f - 0.95) * 20 = 20 * (1 - f); they differ by 20 x the threshold's Q16.16 rounding (4 LSB)
    for f in (0.95, 0.96, 0.975, 0.99, 1.0):
        assert abs(progress(q(f), THR, SLOPE) - progress(q(f), THR, IM)) <= 4


def test_progress_slope_turns_negative_past_threshold_plus_one_over_p_post():
    # lower_fthr (0.90): a skill at 0.97 is past 0.90 + 1/20 and repels the scheduler
    thr = q(0.90)
    assert progress(q(0.94), thr, SLOPE) > 0 > progress(q(0.97), thr, SLOPE)
    steep = dataclasses.replace(SLOPE, p_post=q(35.0))
    assert progress(q(0.99), THR, steep) < 0 < progress(q(0.99), THR, SLOPE)


def test_progress_min_is_off_by_default_and_a_floor_when_set():
    assert progress(Q16_ONE, THR, IM) == 0  # f = 1: no progress, so m = 0 whatever the novelty
    floored = dataclasses.replace(IM, progress_min=q(0.1))
    assert progress(Q16_ONE, THR, floored) == q(0.1)
    assert progress(q(0.96), THR, floored) == progress(q(0.96), THR, IM)  # 0.8 is above the floor
    assert progress(q(0.5), THR, floored) == progress(q(0.5), THR, IM)  # below the threshold: untouched
    # with a floor, novelty can again outweigh a perfectly assessed skill's tiny progress
    assert motivation(q(100.0), progress(Q16_ONE, THR, floored), Q16_ONE) > 0


def test_progress_switches_formula_exactly_at_the_threshold():
    assert progress(THR, THR, IM) == progress(THR, THR, dataclasses.replace(IM, p_scale=0, p_offset=0))
    assert progress(THR - 1, THR, IM) > 90 * Q16_ONE  # still the ramp


def test_regression_makes_progress_jump():
    # A learned skill whose fitness falls below the threshold becomes highly motivating again.
    assert progress(q(0.9), THR, IM) > 50 * progress(q(0.96), THR, IM)


@given(st.integers(0, Q16_ONE))
def test_progress_ranges(f):
    p = progress(f, THR, IM)
    if f < THR:
        assert IM.p_offset <= p <= IM.p_offset + IM.p_scale
    else:
        assert 0 <= p <= IM.p_post


# --- difficulty -------------------------------------------------------------------------------


@pytest.mark.parametrize("pred_f, expected", [
    ((), 1.0),  # log2(2): the atomic skills
    ((0.0,), 1.0),
    ((0.5,), math.log2(2.5)),  # ML with AML at 0.5
    ((1.0,), math.log2(3)),
    ((1.0, 1.0, 1.0, 1.0), math.log2(6)),  # MS with four learned prerequisites
    ((0.96, 0.97, 0.95, 0.99), math.log2(2 + 0.96 + 0.97 + 0.95 + 0.99)),
])
def test_difficulty_is_log2_of_two_plus_the_prerequisites_fitness(pred_f, expected):
    d = difficulty([q(f) for f in pred_f])
    assert abs(d - expected * Q16_ONE) <= 2 + len(pred_f) * 0.5 * 1.5  # log2 bound + inputs' rounding


def test_difficulty_of_a_root_skill_is_exactly_one():
    assert difficulty([]) == Q16_ONE


@given(st.lists(st.integers(0, Q16_ONE), max_size=31))
def test_difficulty_grows_with_prerequisites(fs):
    assert difficulty(fs) >= Q16_ONE
    assert difficulty(fs + [Q16_ONE]) >= difficulty(fs)


# --- motivation -------------------------------------------------------------------------------


def test_motivation_exceeds_the_int32_q16_range_without_saturating():
    n, p, d = q(150.0), q(100.0), q16_log2(6 * Q16_ONE)  # high_Nlimit, fresh skill, MS
    m = motivation(n, p, d)
    assert m > Q16_MAX
    assert abs(F(m) - F(n) * F(p) * F(d)) <= F(1) / 2  # n * p = 15000 is exact: one rounding
    assert abs(q16_to_float(m) - 150 * 100 * math.log2(6)) < 0.05  # about 38,774
    assert f"is about {round(q16_to_float(m), -2):,.0f}" in " ".join(motivation_module.__doc__.split())


def test_motivation_of_the_newborn_atomic_skills():
    # n = N_init, p = p_offset (f = 0), d = 1: m = 50 * 20 * 1 = 1000, exactly
    assert motivation(IM.N_init, progress(0, THR, IM), difficulty([])) == 1000 * Q16_ONE


def test_motivation_can_be_negative_with_the_literal_progress():
    m = motivation(IM.N_init, progress(q(0.96), THR, LITERAL), difficulty([]))
    assert abs(q16_to_float(m) - 50 * (1 - 0.96 * 20)) < 0.01  # -910


big_n = st.integers(0, 10_000 * Q16_ONE)
big_p = st.integers(-Q16_MAX, Q16_MAX)
big_d = st.integers(0, 6 * Q16_ONE)


@given(big_n, big_p, big_d)
def test_motivation_is_the_product_within_its_rounding_at_the_configurable_extremes(n, p, d):
    # (n * p) is rounded by half an ulp, which d then scales; the second product adds half an ulp
    assert abs(F(motivation(n, p, d)) - F(n) * F(p) * F(d)) <= F(1) / 2 * (1 + F(d))


# --- selection --------------------------------------------------------------------------------


def test_select_picks_the_argmax_without_drawing():
    rng = Rng(3)
    before = rng.state_words()
    assert select([0, 1, 2, 3], [5, 9, 7, -2], rng) == 1
    assert select([2, 4], [-10, -3], rng) == 4  # the least negative wins
    assert rng.state_words() == before


def test_select_breaks_ties_with_one_draw_of_below_the_tie_count():
    for seed in range(20):
        expected = [1, 3, 4][Rng(seed).below(3)]
        rng = Rng(seed)
        assert select([0, 1, 3, 4], [2, 8, 8, 8], rng) == expected
        ref = Rng(seed)
        ref.below(3)
        assert rng.state_words() == ref.state_words()


def test_select_tie_is_the_same_for_the_same_seed():
    picks = [select([0, 1], [7, 7], Rng(42)) for _ in range(5)]
    assert len(set(picks)) == 1


def test_select_every_tied_skill_is_reachable():
    chosen = {select([0, 2, 3, 4], [1000, 1000, 1000, 1000], Rng(seed)) for seed in range(200)}
    assert chosen == {0, 2, 3, 4}


def test_select_never_picks_a_skill_below_the_maximum():
    for seed in range(200):
        assert select([0, 1, 2], [5, 3, 5], Rng(seed)) in (0, 2)


@given(st.lists(st.integers(-(1 << 62), 1 << 62), min_size=1, max_size=32), st.integers(0, 1 << 32))
def test_select_returns_a_candidate_of_maximal_motivation(m, seed):
    candidates = list(range(len(m)))
    assert m[select(candidates, m, Rng(seed))] == max(m)
