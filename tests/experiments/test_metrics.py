"""Development metrics: E_t (Appendix B), N_max and H (Appendix C), the IM Score (Sec. IV-E)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tinydsm.experiments.metrics import (
    LAMBDA,
    MU,
    NEGLECT_EPS,
    RunMetrics,
    SelectionTracker,
    experience,
    im_score,
    max_neglect,
    mean_fitness,
    selection_entropy,
    time_average,
)

# --- experience -------------------------------------------------------------------------------


def test_experience_counts_pool_skills_at_or_above_their_threshold():
    fitness = [0.96, 0.5, 0.95, 0.99, 0.2]
    thresholds = [0.95, 0.95, 0.95, 0.95, 0.90]
    assert experience(fitness, thresholds, pool=[0, 1, 2]) == 2  # 0.95 >= 0.95 counts
    assert experience(fitness, thresholds, pool=[0, 1, 2, 3]) == 3
    assert experience(fitness, thresholds, pool=[]) == 0


def test_experience_ignores_learned_skills_outside_the_pool():
    assert experience([1.0, 1.0], [0.95, 0.95], pool=[1]) == 1


def test_experience_uses_each_skills_own_threshold():
    assert experience([0.91, 0.91], [0.90, 0.95], pool=[0, 1]) == 1


# --- maximum neglect --------------------------------------------------------------------------


def test_max_neglect_is_log10_of_the_largest_recency_plus_eps():
    assert NEGLECT_EPS == 1e-3
    assert max_neglect([0, 3, 99]) == pytest.approx(math.log10(99.001))
    assert max_neglect([10]) == pytest.approx(math.log10(10.001))
    assert max_neglect([0, 0]) == pytest.approx(-3.0)


def test_max_neglect_of_an_empty_pool_is_log10_eps():
    assert max_neglect([]) == pytest.approx(-3.0)


# --- selection entropy ------------------------------------------------------------------------


@pytest.mark.parametrize("k", [2, 3, 5, 32])
def test_entropy_of_uniform_counts_is_one(k):
    assert selection_entropy([7] * k) == pytest.approx(1.0)


@pytest.mark.parametrize("counts", [[10], [10, 0], [0, 0, 4], []])
def test_entropy_with_one_selected_skill_is_zero(counts):
    assert selection_entropy(counts) == 0.0


def test_entropy_before_any_selection_is_zero():
    assert selection_entropy([0, 0, 0]) == 0.0


def test_entropy_hand_computed():
    # p = (1/2, 1/4, 1/4): H = (0.5 ln 2 + 0.5 ln 4) / ln 3
    assert selection_entropy([2, 1, 1]) == pytest.approx((0.5 * math.log(2) + 0.5 * math.log(4)) / math.log(3))
    assert selection_entropy([2, 1, 1]) == pytest.approx(0.946395, abs=1e-6)


@given(st.lists(st.integers(0, 10_000), min_size=2, max_size=32))
def test_entropy_is_in_the_unit_interval_and_scale_free(counts):
    h = selection_entropy(counts)
    assert -1e-12 <= h <= 1 + 1e-12
    assert selection_entropy([3 * c for c in counts]) == pytest.approx(h)


# --- IM Score ---------------------------------------------------------------------------------


def test_im_score_weights_are_the_papers():
    assert (LAMBDA, MU) == (0.25, 0.05)


def test_im_score_of_the_papers_baseline_row():
    assert im_score(0.976, 1.38, 0.834) == pytest.approx(0.976 - 0.25 * 1.38 + 0.05 * 0.834)
    assert im_score(0.976, 1.38, 0.834) == pytest.approx(0.6727, abs=1e-9)


# Table im_scores: (f_bar, H_bar, Nmax_bar, IM Score as printed)
TABLE_IM_SCORES = {
    "baseline": (0.976, 0.834, 1.38, 0.673),
    "high_exploit": (0.962, 0.817, 1.50, 0.628),
    "high_Nlimit": (0.943, 0.808, 1.53, 0.600),
    "lower_fthr": (0.922, 0.827, 1.75, 0.525),
    "high_postslope": (0.903, 0.803, 1.75, 0.506),
    "high_explore": (0.932, 0.763, 2.27, 0.403),
}


@pytest.mark.parametrize("config", TABLE_IM_SCORES)
def test_im_score_reproduces_table_im_scores_from_its_columns(config):
    f, h, nmax, printed = TABLE_IM_SCORES[config]
    assert im_score(f, nmax, h) == pytest.approx(printed, abs=1e-3)


def test_im_score_ranks_the_table_as_the_paper_does():
    ranked = sorted(TABLE_IM_SCORES, key=lambda c: -im_score(TABLE_IM_SCORES[c][0], TABLE_IM_SCORES[c][2],
                                                              TABLE_IM_SCORES[c][1]))
    assert ranked == list(TABLE_IM_SCORES)


def test_run_metrics_average_over_simulated_time_not_steps():
    # step 0 ends at 1 s and its values hold 3 s (until step 1 ends); step 1's hold 1 s
    rows = [{"f_mean": 0.2, "H": 0.0, "N_max": -3.0, "t_end_ms": 1000},
            {"f_mean": 0.6, "H": 1.0, "N_max": 1.0, "t_end_ms": 4000}]
    m = RunMetrics.from_rows(rows, until_ms=5000)
    # N_max -3 (no neglect yet) counts as 0: 0 for 3 s, 1 for 1 s
    assert (m.f_bar, m.h_bar, m.nmax_bar, m.final_mean_fitness) == pytest.approx((0.3, 0.25, 0.25, 0.6))
    assert m.score == pytest.approx(0.3 - 0.25 * 0.25 + 0.05 * 0.25)


def test_no_neglect_is_no_bonus_so_a_one_step_run_cannot_outscore_a_developed_one():
    # a one-step run: every watched skill was just selected, N_max = log10(eps) = -3
    one = RunMetrics.from_rows([{"f_mean": 0.0, "H": 0.0, "N_max": -3.0, "t_end_ms": 1500}], until_ms=600)
    assert one.nmax_bar == 0.0 and one.score == 0.0  # was 0.75 with the -3 averaged in
    developed = RunMetrics(f_bar=0.6, h_bar=0.8, nmax_bar=1.4, final_mean_fitness=0.9)
    assert developed.score > one.score


def test_score_of_real_runs_never_exceeds_f_bar_plus_the_entropy_reward():
    """Every prefix of a real development run: short runs get no reward for being short."""
    from tinydsm.config.experiment import ExperimentConfig
    from tinydsm.config.robot import load_robot
    from tinydsm.experiments.development import develop

    rows = list(develop(load_robot(), ExperimentConfig(minutes=1.0, seed=3)))
    assert rows[0]["N_max"] == pytest.approx(-3.0)  # the trace keeps Appendix C's value
    for n in (1, 2, 5, len(rows)):
        m = RunMetrics.from_rows(rows[:n], rows[n - 1]["t_end_ms"])
        assert m.nmax_bar >= 0
        assert m.score <= m.f_bar + 0.05 * m.h_bar + 1e-12


def test_time_average_holds_each_value_until_the_next_step_ends():
    assert time_average([1.0, 0.0], [0, 10], until=20) == pytest.approx(0.5)
    assert time_average([1.0, 0.0], [0, 10], until=10) == pytest.approx(1.0)
    assert time_average([5.0], [7], until=7) == 5.0


def test_averages_of_nothing_are_zero():
    assert time_average([], [], until=1.0) == 0.0
    assert mean_fitness([]) == 0.0
    assert mean_fitness([1.0, 0.0, 0.5, 0.5]) == 0.5
    m = RunMetrics.from_rows([], until_ms=1.0)
    assert (m.f_bar, m.h_bar, m.nmax_bar, m.final_mean_fitness) == (0.0, 0.0, 0.0, 0.0)


# --- SelectionTracker -------------------------------------------------------------------------


def test_tracker_follows_a_hand_worked_run():
    t = SelectionTracker(3, "pool")
    # step 0: AML and AMA discovered, AML selected; only one skill ever selected -> H = 0
    assert t.record(0, 0, [0, 1]) == pytest.approx((-3.0, 0.0))
    # step 1: AMA selected; R = (1, 0); counts (1, 1) -> H = 1
    assert t.record(1, 1, [0, 1]) == pytest.approx((math.log10(1.001), 1.0))
    # step 2: skill 2 discovered and selected; R = (2, 1, 0); counts (1, 1, 1)
    assert t.record(2, 2, [0, 1, 2]) == pytest.approx((math.log10(2.001), 1.0))
    # step 3: skill 0 again; R = (0, 2, 1); counts (2, 1, 1)
    assert t.record(3, 0, [0, 1, 2]) == pytest.approx((math.log10(2.001), 0.946395), abs=1e-6)
    assert t.counts == [2, 1, 1]
    assert t.last == [3, 1, 2]


def test_tracker_neglect_counts_from_discovery_not_from_step_zero():
    t = SelectionTracker(2, "pool")
    for step in range(10):
        t.record(step, 0, [0])
    n_max, _ = t.record(10, 0, [0, 1])  # skill 1 discovered now: R_1 = 0
    assert n_max == pytest.approx(-3.0)
    n_max, _ = t.record(11, 0, [0, 1])
    assert n_max == pytest.approx(math.log10(1.001))


def test_tracker_neglect_covers_the_pool_only_but_entropy_all_discovered():
    t = SelectionTracker(2, "pool")
    t.record(0, 0, [0, 1])
    t.record(1, 1, [0, 1])
    # skill 0 leaves the pool (a prerequisite regressed): its recency no longer counts
    n_max, h = t.record(5, 1, [1])
    assert n_max == pytest.approx(-3.0)
    assert h == pytest.approx(selection_entropy([1, 2]))


def test_tracker_undiscovered_skills_do_not_dilute_entropy():
    t = SelectionTracker(5, "pool")
    t.record(0, 0, [0, 1])
    _, h = t.record(1, 1, [0, 1])
    assert h == pytest.approx(1.0)  # K = 2 discovered, not 5


# --- SelectionTracker over every KG skill ("kg") -----------------------------------------------


def test_kg_scope_counts_neglect_from_step_zero_for_every_skill():
    t = SelectionTracker(3, "kg")
    # skill 2 is not discovered yet, but it has been "unselected" since t0
    assert t.record(0, 0, [0, 1]) == pytest.approx((-3.0, 0.0))
    n_max, h = t.record(4, 1, [0, 1])
    assert n_max == pytest.approx(math.log10(4.001))  # R = (4, 0, 4)
    assert h == pytest.approx(selection_entropy([1, 1, 0]))  # normalised by log 3, not log 2
    assert h == pytest.approx(math.log(2) / math.log(3))
    n_max, _ = t.record(5, 2, [0, 1, 2])  # discovered and selected: R = (5, 1, 0)
    assert n_max == pytest.approx(math.log10(5.001))


def test_kg_scope_keeps_watching_a_skill_that_left_the_pool():
    t = SelectionTracker(2, "kg")
    t.record(0, 0, [0, 1])
    t.record(1, 1, [0, 1])
    n_max, _ = t.record(5, 1, [1])  # skill 0 left the pool at step 5: R_0 = 5 still counts
    assert n_max == pytest.approx(math.log10(5.001))


@given(st.lists(st.tuples(st.integers(0, 3), st.sets(st.integers(0, 3))), min_size=1, max_size=40))
def test_kg_scope_never_sees_less_neglect_or_more_entropy_than_the_pool_scope(steps):
    """Skills enter and leave the pool at random; the selected one is always in it."""
    pool_t, kg_t = SelectionTracker(4, "pool"), SelectionTracker(4, "kg")
    for step, (k, others) in enumerate(steps):
        pool = sorted(others | {k})
        n_pool, h_pool = pool_t.record(step, k, pool)
        n_kg, h_kg = kg_t.record(step, k, pool)
        assert n_kg >= n_pool
        # the same counts over more (zero-count) skills: lower normalised entropy
        assert h_kg <= h_pool + 1e-12


def test_an_unknown_health_scope_is_refused():
    with pytest.raises(ValueError, match="health scope"):
        SelectionTracker(2, "everything")
