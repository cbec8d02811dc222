"""bench/calibrate_world.py's reading of Sec. V-B (docs/paper-notes.md, "The calibration's reading
of Sec. V-B"): a relearning that never ends is a miss, and a load that stops the robot at the
atomic skills' learned forces is penalised."""

from __future__ import annotations

import dataclasses
import json
import math
import sys
from pathlib import Path

import pytest

from tinydsm.config.robot import load_robot
from tinydsm.config.world import WorldParams

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))
import calibrate_world as cal  # noqa: E402

#: The first fit's world (docs/results/calibration/fit-first.json: dead zone 14 %), where seed 1's
#: forces below were learned and docs/results.md's drive table drives them (bench/relearn_step.py).
FIRST_FIT = json.loads((ROOT / "docs/results/calibration/fit-first.json").read_text())["world_fields"]


def test_w_is_the_last_skill_back_zero_when_none_was_hit_and_never_ended_when_one_never_is():
    assert cal.segment_w([]) == 0.0
    assert cal.segment_w([1.5, 4.25]) == 4.25
    assert cal.segment_w([1.5, None]) is None
    assert cal.segment_w([None]) is None


def test_the_median_w_never_ends_when_most_seeds_never_relearn():
    never = None
    assert cal.relearn_figure([0.0, 2.0, 9.0]) == (2.0, pytest.approx(11 / 3), [0.0, 9.0])
    # one seed in three never ends: the median still does, the mean is over the seeds that ended
    assert cal.relearn_figure([2.0, 9.0, never]) == (9.0, 5.5, [2.0, 9.0])
    # two of three never end: the median seed never relearns
    assert cal.relearn_figure([2.0, never, never]) == (None, 2.0, [2.0, 2.0])
    assert cal.relearn_figure([never, never]) == (None, None, None)


def _figures(relearn: float | None, stops: float = 0.0) -> dict:
    fig = {"ama_min": 1.8, "ama_interactions": 50.0, "basics_min": 4.5, "all_min": 6.0, "relearn_min": relearn,
           "square_mm": 7.5, "complete_by_15": 1.0, "load_stops": stops}
    return fig


def test_a_median_seed_that_never_relearns_costs_more_than_any_relearning_the_run_can_see():
    never = cal.residuals(_figures(None))
    longest = cal.residuals(_figures(cal.ADAPT_MINUTES - cal.LOAD_AT_MIN))
    assert never["relearn_min"] == cal.NEVER_RELEARNED_RESIDUAL
    assert longest["relearn_min"] < never["relearn_min"]
    assert cal.loss(longest) < cal.loss(never)
    assert cal.residuals(_figures(9.0))["relearn_min"] == 0.0


def test_the_share_of_seeds_whose_load_stops_the_robot_enters_the_loss():
    assert cal.loss(cal.residuals(_figures(9.0))) == 0.0
    assert cal.residuals(_figures(9.0, 0.3))["load_stops"] == 0.3
    assert cal.loss(cal.residuals(_figures(9.0, 1.0))) == 1.0


def test_the_threshold_reach_is_where_ml_and_ma_score_f_thr():
    # f = 1 - |o - t| / r, r = t / 2: at f_thr = 0.95, ML's 50 mm need 48.75 mm, MA's 90 deg 87.75 deg
    assert cal.threshold_reach(50.0, 0.95) == pytest.approx(48.75)
    assert cal.threshold_reach(90.0, 0.95) == pytest.approx(87.75)
    target = {"mm": 50.0, "deg": 90.0}
    assert not cal.load_stops({"mm": 48.75, "deg": 87.75}, target, 0.95)
    assert cal.load_stops({"mm": 48.7, "deg": 120.0}, target, 0.95)
    assert cal.load_stops({"mm": 120.0, "deg": 87.7}, target, 0.95)
    assert not cal.load_stops({}, target, 0.95)  # neither atomic skill learned by the load: nothing stopped
    assert cal.load_stops({"deg": 0.0}, target, 0.95)


def test_the_load_stops_the_robot_at_seed_1s_forces_at_a_high_resistance_not_at_a_low_one():
    """docs/results.md's drive table (the first fit's world): MA's forces (-0.393, 0.447) at tau's
    ceiling turn the loaded robot 153.7 deg at a resistance of 1 and not at all at 2.5."""
    robot = load_robot(None)
    forces = {"AMA": (-0.393, 0.447), "AML": (0.444, 0.513)}
    reach = {}
    for r in (1.0, 2.5):
        world = WorldParams(**{**FIRST_FIT, "payload_resistance": r})
        reach[r] = cal.load_reach(dataclasses.replace(robot, world=world), forces, seed=3)
    assert reach[1.0]["deg"] > 100 > 1 > reach[2.5]["deg"]
    assert reach[1.0]["mm"] > 100 > 1 > reach[2.5]["mm"]
    target = {"mm": 50.0, "deg": 90.0}
    assert not cal.load_stops(reach[1.0], target, 0.95) and cal.load_stops(reach[2.5], target, 0.95)


def test_a_turn_that_wraps_past_180_degrees_at_taus_ceiling_is_not_read_as_a_stop():
    """With a load that only adds mass (payload_resistance 0) seed 1's AMA forces turn the robot
    past 272.25 deg in 8,000 ms, which a heading in [-180, 180) reads as 61 deg: the ladder of
    shorter taus sees the turn pass MA's 87.75 deg."""
    from tinydsm.sim.world import World

    world = WorldParams(**{**FIRST_FIT, "payload_resistance": 0.0})
    w = World(world, seed=3)
    w.add_payload(cal.LOAD_G)
    h0 = w.true_pose()[2]
    w.drive((-0.393, 0.447), (8000, 8000), 8000)
    ceiling = abs((w.true_pose()[2] - h0 + 180) % 360 - 180)
    assert ceiling < cal.threshold_reach(90.0, 0.95)
    reach = cal.load_reach(dataclasses.replace(load_robot(None), world=world), {"AMA": (-0.393, 0.447)}, seed=3)
    assert reach["deg"] > 100 and not cal.load_stops(reach, {"mm": 50.0, "deg": 90.0}, 0.95)
