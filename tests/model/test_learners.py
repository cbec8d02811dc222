"""The learners' formulas: SA's schedule and acceptance, the Q update, random search, the neighbourhood."""

from __future__ import annotations

import math

from hypothesis import given
from hypothesis import strategies as st

from tinydsm.model.params import QParams, SaParams
from tinydsm.model.fixed import Q16_ONE, q16_exp, q16_from_float, q16_mul, q16_muldiv
from tinydsm.model.layout import Record
from tinydsm.model.learners import annealing, proposal, qlearning
from tinydsm.model.learners import random as rand
from tinydsm.model.rng import Rng

from tests.model.test_rng import rng_whose_next_draw_is

SA = SaParams()
Q = QParams()


def _rec(layout):
    return Record(bytearray(layout.size), 0, layout)


def test_sa_temperature_falls_linearly_by_its_step_down_to_its_floor():
    rec = _rec(annealing.layout(2, SA))
    annealing.init(rec, SA)
    temps = []
    for _ in range(4000):
        temps.append(rec.get("temperature"))
        annealing.update(rec, Q16_ONE, 0, Rng(1), SA)  # better: no draw, always accepted
    assert temps[0] == Q16_ONE and temps[1] == Q16_ONE - SA.T_step
    assert temps[-1] == SA.T_end == q16_from_float(1e-3) and min(temps) == SA.T_end
    assert SA.T_step == q16_from_float(3e-4) == 20  # 3e-4 in Q16.16


def test_sa_accepts_a_better_candidate_without_drawing_and_a_worse_one_by_metropolis():
    rec = _rec(annealing.layout(1, SA))
    annealing.init(rec, SA)
    rng = Rng(9)
    before = rng.state_words()
    assert annealing.update(rec, 40_000, 30_000, rng, SA) and rng.state_words() == before
    # a drop of 0.5 at T ~ 1 with energy scale 100: exp(-50) is 0 in Q16.16, never accepted
    assert not any(annealing.update(rec, 0, Q16_ONE // 2, rng, SA) for _ in range(200))


#: A worse candidate's drop at T = 1: exp(100 * -1000 / 2^16), about 0.22, is strictly inside (0, 1).
SA_DROP = (30_000, 29_000)


def test_sa_accepts_a_worse_candidate_only_on_a_draw_below_its_probability():
    f_cur, f_new = SA_DROP
    e = q16_exp(q16_muldiv(f_new - f_cur, SA.energy_scale, SA.T_start))
    assert 0 < e < Q16_ONE
    for unit, accepted in ((e, False), (e - 1, True)):  # the draw's top 16 bits are the Q16.16 unit
        rec = _rec(annealing.layout(1, SA))
        annealing.init(rec, SA)
        assert annealing.update(rec, f_new, f_cur, rng_whose_next_draw_is(unit << 16), SA) is accepted


@given(st.integers(1, 20_000), st.integers(66, Q16_ONE))
def test_sa_acceptance_probability_is_exp_of_energy_over_temperature(drop, t):
    x = q16_muldiv(-drop, SA.energy_scale, t)
    expected = math.exp(-drop / Q16_ONE * 100 / (t / Q16_ONE))
    assert abs(q16_exp(x) / Q16_ONE - expected) <= 2 ** -15 + 1e-3 * expected


def test_q_update_is_alpha_times_the_error_and_epsilon_decays_to_its_floor():
    rec = _rec(qlearning.layout(1, Q))
    qlearning.init(rec, Q)
    rng = Rng(3)
    cand = qlearning.propose(rec, [100], 0, [(0, 1000)], rng, Q)
    a = rec.get("action")
    assert 0 <= cand[0] <= 1000 and a < qlearning.n_actions(1) == 2
    qlearning.update(rec, 30_000, 10_000, rng, Q)  # reward r = +20,000 (Q16.16)
    assert rec.get("q", a) == q16_mul(Q.alpha, 20_000)
    assert rec.get("epsilon") == q16_mul(Q16_ONE, Q.eps_decay)
    for _ in range(1000):
        qlearning.update(rec, 0, 0, rng, Q)
    assert rec.get("epsilon") == Q.eps_end


#: An epsilon strictly inside (0, 1), and the one best move of a 2-parameter table.
Q_EPSILON, Q_BEST = Q16_ONE // 4, 5


def q_at_epsilon(unit: int) -> tuple[Record, Rng]:
    """A 2-parameter Q record at Q_EPSILON whose best move is Q_BEST, and an rng whose next
    unit draw is ``unit``."""
    rec = _rec(qlearning.layout(2, Q))
    qlearning.init(rec, Q)
    rec.set("epsilon", Q_EPSILON)
    rec.set("q", 1000, Q_BEST)
    return rec, rng_whose_next_draw_is(unit << 16)


def test_q_explores_only_on_a_draw_below_epsilon():
    for unit, explores in ((Q_EPSILON, False), (Q_EPSILON - 1, True)):
        rec, rng = q_at_epsilon(unit)
        _, twin = q_at_epsilon(unit)
        twin.next_u32()
        move = twin.below(qlearning.n_actions(2))  # what exploring would draw: another move
        assert move != Q_BEST
        qlearning.propose(rec, [0, 0], 0, [(-Q16_ONE, Q16_ONE)] * 2, rng, Q)
        assert rec.get("action") == (move if explores else Q_BEST)


def test_q_reassesses_the_current_action_after_a_full_round_of_rejections():
    rec = _rec(qlearning.layout(2, Q))
    qlearning.init(rec, Q)
    rng = Rng(4)
    for _ in range(qlearning.n_actions(2)):
        qlearning.propose(rec, [0, 0], Q16_ONE // 2, [(-Q16_ONE, Q16_ONE)] * 2, rng, Q)
        assert not qlearning.update(rec, 0, Q16_ONE // 2, rng, Q)  # worse: rejected
    assert qlearning.propose(rec, [123, -45], Q16_ONE // 2, [(-Q16_ONE, Q16_ONE)] * 2, rng, Q) == [123, -45]
    assert rec.get("action") == qlearning.REEVALUATE
    assert qlearning.update(rec, 0, Q16_ONE // 2, rng, Q) and rec.get("rejections") == 0


@given(st.integers(0, 2**32))
def test_random_search_draws_within_the_ranges_and_always_keeps_its_candidate(seed):
    rec = _rec(rand.layout(2, None))
    ranges = [(-Q16_ONE, Q16_ONE), (0, 8000)]
    cand = rand.propose(rec, [0, 0], 0, ranges, Rng(seed), None)
    assert all(lo <= v <= hi for v, (lo, hi) in zip(cand, ranges, strict=True))
    assert rand.update(rec, 0, Q16_ONE, Rng(seed), None)


@given(st.integers(0, Q16_ONE), st.integers(1, 10_000))
def test_the_neighbourhood_shrinks_with_the_remaining_error_down_to_its_floor(f, span):
    w = proposal.half_width(0, span, f, SA.step_gain, SA.step_min)
    scale = max(q16_mul(SA.step_gain, Q16_ONE - f), SA.step_min)
    assert w == max(1, q16_mul(span, scale))
    assert w <= proposal.half_width(0, span, max(0, f - 1000), SA.step_gain, SA.step_min)


def test_the_neighbourhood_keeps_its_floor_near_f_1():
    # gain (1 - f) falls below step_min once f > 1 - 0.004 / 0.25 = 0.984: the floor holds the step
    for f in (Q16_ONE, Q16_ONE - 1, q16_from_float(0.99)):
        assert proposal.half_width(0, 10_000, f, SA.step_gain, SA.step_min) == q16_mul(10_000, SA.step_min) == 40
    assert proposal.half_width(0, 10_000, q16_from_float(0.9), SA.step_gain, SA.step_min) == 250  # 10,000 * 0.025


@given(st.integers(0, 2**32 - 1), st.booleans())
def test_a_local_learner_s_candidate_stays_in_its_range_from_either_end(seed, at_top):
    # a span of 4 has the half-width 1: from an end, a third of the moves step past it
    ranges = [(0, 4)]
    for mod, params in ((annealing, SA), (qlearning, Q)):
        rec, rng = _rec(mod.layout(1, params)), Rng(seed)
        mod.init(rec, params)
        cur = [4 if at_top else 0]
        for _ in range(12):
            assert 0 <= mod.propose(rec, cur, 0, ranges, rng, params)[0] <= 4
    assert [proposal.clamp(v, 0, 4) for v in (-1, 0, 4, 5)] == [0, 0, 4, 4]


def test_every_learner_has_the_four_calls_the_package_docstring_lists():
    """tinydsm/model/learners/__init__.py lists each learner's calls with their arguments; every
    learner module has each call with exactly those arguments."""
    import inspect
    import re

    from tinydsm.model import learners

    listed = dict(re.findall(r"^    (\w+)\(([^)]*)\)", learners.__doc__, re.M))
    assert set(listed) == {"layout", "init", "propose", "update"}
    for kind, mod in learners.LEARNERS.items():
        for call, args in listed.items():
            params = list(inspect.signature(getattr(mod, call)).parameters)
            assert params == [a.strip() for a in args.split(",")], (kind, call)
