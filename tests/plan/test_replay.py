"""Replaying a run's memory events (tinydsm.plan.replay) over a plan's placed records."""

from __future__ import annotations

import pytest

from tinydsm.model.agent import plan_allocations
from tinydsm.config.experiment import ExperimentConfig
from tinydsm.config.robot import load_robot
from tinydsm.experiments.development import Development
from tinydsm.model.layout import UINT8, Layout
from tinydsm.model.memory import MemoryConfig, MemoryMap, Module, Request
from tinydsm.plan.replay import PartialTrace, TraceMismatch, replay, trace_skills
from tinydsm.plan.report import budget_report

B16 = Layout("B16", [("b", UINT8, 16)])


def records(policy: str = "compact"):
    """Startup 16 B, skill X 16 B + a 16 B learner, skill Y 16 B (no learner)."""
    plan = [Request(Module.AGENT, B16, "agent", "startup"),
            Request(Module.SKILLS, B16, "skill:X/state", "skill:X"),
            Request(Module.LEARNERS, B16, "skill:X/learner", "skill:X", releasable=True),
            Request(Module.SKILLS, B16, "skill:Y/state", "skill:Y")]
    return budget_report(MemoryMap(plan, MemoryConfig(policy=policy))).records


def row(step: int, mem: int, *events: str) -> dict:
    return {"step": step, "mem_in_use": mem, "events": list(events), "selected": "X",
            "pool": ["X"], "skills": {"X": {}}}


def test_the_peak_counts_a_creation_that_a_release_in_the_same_step_hides():
    recs = records()
    base = sum(r.allocated_bytes for r in recs if r.phase == "startup")
    rows = [row(0, base + 32, "discovered:X"),
            row(1, base + 32, "discovered:Y", "learned:X", "released:X")]
    got = replay(recs, rows, balancing=True, check=True)
    assert got.peak_bytes == base + 48 > got.recorded_peak_bytes == base + 32
    assert got.final_bytes == got.recorded_final_bytes == base + 32


@pytest.mark.parametrize("rows, words", [
    ([row(0, 0, "discovered:Z")], "does not create"),
    ([row(0, 0, "discovered:X"), row(1, 0, "discovered:X")], "not create again"),
    ([row(0, 0, "released:X")], "does not follow"),
    ([row(0, 0, "discovered:Y"), row(1, 0, "released:Y")], "does not follow"),
    ([row(0, 0, "discovered:X"), row(1, 0, "reacquired:X")], "does not follow"),
])
def test_events_the_plan_cannot_produce_are_a_mismatch(rows, words):
    with pytest.raises(TraceMismatch, match=words):
        replay(records(), rows, balancing=True, check=False)


def test_a_release_without_resource_balancing_is_a_mismatch():
    rows = [row(0, 0, "discovered:X"), row(1, 0, "released:X")]
    with pytest.raises(TraceMismatch, match="resource balancing is off"):
        replay(records(), rows, balancing=False, check=False)


@pytest.mark.parametrize("steps, words", [((5, 6), "starts at step 5: a resumed run (--resume)"),
                                          ((0, 1, 2, 1), "step 2 is followed by step 1: the agent rebooted"),
                                          ((0, 0), "step 0 is followed by step 0: the agent rebooted")])
def test_a_trace_that_does_not_hold_the_run_from_its_start_is_partial_not_a_mismatch(steps, words):
    rows = [row(s, 0) for s in steps]
    with pytest.raises(PartialTrace, match=words.replace("(", r"\(").replace(")", r"\)")):
        replay(records(), rows, balancing=True, check=False)


def test_check_names_the_first_step_whose_bytes_differ():
    recs = records()
    base = sum(r.allocated_bytes for r in recs if r.phase == "startup")
    rows = [row(0, base + 32, "discovered:X"), row(7, base + 40)]
    assert replay(recs, rows, balancing=True, check=False).final_bytes == base + 32
    with pytest.raises(TraceMismatch, match=f"step 7 holds {base + 40:,} B, the plan of this "
                                            f"config {base + 32:,} B"):
        replay(recs, rows, balancing=True, check=True)


def test_trace_skills_reads_every_place_a_skill_is_named():
    rows = [{"selected": "A", "pool": ["B"], "skills": {"C": {}},
             "events": ["discovered:D", "learned:E", "payload:5g", "released:F"]}]
    assert trace_skills(rows) == {"A", "B", "C", "D", "F"}


@pytest.mark.slow
def test_replaying_a_real_run_gives_the_maps_own_peak_and_every_sample():
    robot = load_robot()
    dev = Development(robot, ExperimentConfig(minutes=15.0, seed=1))
    rows = list(dev.rows())
    assert any(e.startswith("released:") for r in rows for e in r["events"])
    recs = budget_report(MemoryMap(plan_allocations(robot), robot.memory)).records
    got = replay(recs, rows, balancing=True, check=True)
    assert got.peak_bytes == dev.agent.memory.peak_bytes()
    assert got.final_bytes == dev.agent.memory.in_use_bytes() == rows[-1]["mem_in_use"]
    paper = budget_report(MemoryMap(plan_allocations(robot), MemoryConfig(policy="paper"))).records
    assert replay(paper, rows, balancing=True, check=False).peak_bytes > got.peak_bytes
