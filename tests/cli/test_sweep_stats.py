"""The sweep's seed-by-seed comparison with the baseline."""

from __future__ import annotations

import math

import pytest

from tinydsm.cli.commands.sweep_stats import paired_against, rank, rank_odds


def test_paired_difference_is_the_mean_of_the_per_seed_differences():
    scores = {"baseline": {1: 0.50, 2: 0.60, 3: 0.55}, "other": {1: 0.40, 2: 0.52, 3: 0.44}}
    d = paired_against(scores, "baseline")["other"]
    diffs = [-0.10, -0.08, -0.11]
    mean = sum(diffs) / 3
    sd = math.sqrt(sum((x - mean) ** 2 for x in diffs) / 2)
    assert d["mean"] == pytest.approx(mean) and d["se"] == pytest.approx(sd / math.sqrt(3))
    assert d["resolved"] and not d["identical"]


def test_a_shift_shared_by_every_seed_is_resolved_even_when_runs_spread_widely():
    # the runs spread by 0.3 between seeds, but the other configuration is 0.01 below on every seed
    base = {s: 0.3 * (s % 3) for s in range(1, 11)}
    other = {s: v - 0.01 + 0.001 * (s % 2) for s, v in base.items()}
    assert paired_against({"baseline": base, "other": other}, "baseline")["other"]["resolved"]


def test_a_difference_that_changes_sign_is_within_noise():
    scores = {"baseline": {1: 0.5, 2: 0.5, 3: 0.5, 4: 0.5}, "other": {1: 0.55, 2: 0.46, 3: 0.53, 4: 0.47}}
    d = paired_against(scores, "baseline")["other"]
    assert not d["resolved"]


def test_identical_runs_are_reported_as_such():
    scores = {"baseline": {1: 0.5, 2: 0.6}, "same": {1: 0.5, 2: 0.6}}
    d = paired_against(scores, "baseline")["same"]
    assert d["identical"] and not d["resolved"]


def test_rank_orders_by_mean_score_best_first():
    stats = {c: {"score": {"mean": m}} for c, m in (("a", 0.5), ("b", 0.7), ("c", 0.6))}
    assert rank(stats) == ["b", "c", "a"]


def test_one_seed_has_no_standard_error_and_orders_nothing():
    d = paired_against({"baseline": {1: 0.5}, "other": {1: 0.7}}, "baseline")["other"]
    assert d["se"] is None and not d["resolved"] and d["mean"] == pytest.approx(0.2)


def test_a_configuration_ahead_on_every_seed_is_always_first():
    scores = {"a": {s: 0.6 + 0.01 * s for s in range(1, 6)}, "b": {s: 0.5 + 0.01 * s for s in range(1, 6)},
              "c": {s: 0.4 for s in range(1, 6)}}
    odds = rank_odds(scores)
    assert odds["a"] == {"first": 1.0, "last": 0.0} and odds["c"] == {"first": 0.0, "last": 1.0}
    assert odds["b"] == {"first": 0.0, "last": 0.0}


def test_rank_odds_sum_to_one_and_identical_configurations_share_them():
    scores = {"a": {1: 0.5, 2: 0.7, 3: 0.6}, "twin": {1: 0.5, 2: 0.7, 3: 0.6}, "b": {1: 0.65, 2: 0.55, 3: 0.6}}
    odds = rank_odds(scores)
    for key in ("first", "last"):
        assert sum(o[key] for o in odds.values()) == pytest.approx(1.0)
        assert odds["a"][key] == pytest.approx(odds["twin"][key])
    assert 0.0 < odds["b"]["first"] < 1.0  # the order flips between resamples
    assert rank_odds(scores) == odds  # seeded: the same odds every time


def test_one_seed_gives_no_rank_odds():
    assert rank_odds({"a": {1: 0.5}, "b": {1: 0.6}}) is None
    assert rank_odds({}) is None


def test_rank_odds_keep_the_runs_of_a_seed_together():
    # seeds spread widely, but "a" is 0.001 above "b" on every seed: an unpaired resampling
    # would often draw better seeds for "b"; a paired one never puts "b" first
    base = {s: 0.3 * (s % 5) for s in range(1, 11)}
    odds = rank_odds({"a": {s: v + 0.001 for s, v in base.items()}, "b": base})
    assert odds["a"]["first"] == 1.0 and odds["b"]["last"] == 1.0


def test_pareto_efficiency_in_two_objectives_and_with_the_entropy():
    from tinydsm.cli.commands.sweep_stats import pareto_efficient

    def c(f, n, h):
        return {"f": {"mean": f}, "Nmax": {"mean": n}, "H": {"mean": h}}

    stats = {"a": c(0.9, 1.5, 0.8), "b": c(0.8, 1.4, 0.8), "c": c(0.8, 1.6, 0.9), "d": c(0.7, 1.7, 0.7),
             "e": c(0.9, 1.5, 0.8)}  # e ties a: neither dominates the other
    assert pareto_efficient(stats) == {"a": True, "b": True, "c": False, "d": False, "e": True}
    # c has the highest H: efficient once H counts; d is beaten in every objective
    assert pareto_efficient(stats, with_entropy=True) == {"a": True, "b": True, "c": True, "d": False, "e": True}
