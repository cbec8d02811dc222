"""Whole development runs of the built-in millirobot: learning, determinism, memory."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tinydsm.config.experiment import ExperimentConfig
from tinydsm.config.robot import load_robot
from tinydsm.experiments.development import Development, develop
from tinydsm.experiments.jobs import Job, run_jobs
from tinydsm.plan.report import budget_report

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
BASIC = ("AML", "AMA", "ML", "MA")


@pytest.fixture(scope="module")
def robot():
    return load_robot()


def _runs(robot, learner, seeds, minutes=15.0):
    jobs = [Job(learner, robot.with_learner(learner), ExperimentConfig(minutes=minutes, seed=s)) for s in seeds]
    return run_jobs(jobs, workers=2)


@pytest.mark.parametrize("learner", ["sa", "q"])
def test_learner_discovers_every_skill_and_masters_the_basic_ones_within_15_minutes(robot, learner):
    for r in _runs(robot, learner, range(1, 6)):
        for name, f in r.fitness.items():  # NaN until discovery
            assert any(v == v for v in f), f"{learner} seed {r.seed}: {name} was never discovered"
        for name in BASIC:
            assert r.learned_min[name] is not None, f"{learner} seed {r.seed}: {name} never reached f_thr"
            assert r.learned_min[name] <= 15.0


def test_random_search_does_not_master_both_move_skills_in_most_seeds(robot):
    runs = _runs(robot, "random", range(1, 6))
    both = [r.seed for r in runs if r.learned_min["ML"] is not None and r.learned_min["MA"] is not None]
    assert len(both) <= 2, f"random mastered ML and MA in seeds {both}"


def _trace(robot, seed, minutes=4.0) -> str:
    return "".join(json.dumps(r, separators=(",", ":")) + "\n"
                   for r in develop(robot, ExperimentConfig(minutes=minutes, seed=seed)))


def test_same_seed_gives_a_byte_identical_trace_in_the_same_process(robot):
    assert _trace(robot, 3) == _trace(robot, 3)
    assert _trace(robot, 3) != _trace(robot, 4)


def test_same_seed_gives_a_byte_identical_trace_in_a_fresh_process(robot, tmp_path):
    subprocess.run([sys.executable, "-m", "tinydsm", "run", "--seed", "3", "--minutes", "4", "--out", str(tmp_path)],
                   check=True, cwd=ROOT, capture_output=True)
    assert (tmp_path / "trace.jsonl").read_text() == _trace(robot, 3)


def test_memory_in_use_never_exceeds_the_allocations_and_falls_as_skills_are_learned(robot):
    dev = Development(robot, ExperimentConfig(minutes=15.0, seed=1))
    rows = list(dev.rows())
    plan_total = budget_report(dev.agent.memory).total_bytes
    in_use = [r["mem_in_use"] for r in rows]
    assert max(in_use) <= dev.agent.memory.peak_bytes() <= plan_total
    released = [i for i, r in enumerate(rows) if any(e.startswith("released:") for e in r["events"])]
    assert released, "no learner was released although skills were learned"
    i = released[0]
    assert in_use[i] < max(in_use[: i + 1])


def test_no_allocation_happens_in_a_step_that_creates_no_skill(robot):
    dev = Development(robot, ExperimentConfig(minutes=6.0, seed=2))
    mem = dev.agent.memory
    calls = []
    original = mem.alloc
    mem.alloc = lambda req: calls.append(req.tag) or original(req)  # type: ignore[method-assign]
    for row in dev.rows():
        created = [e for e in row["events"] if e.startswith("discovered:")]
        tags = calls[:]
        calls.clear()
        assert all(t.startswith("skill:") for t in tags)
        assert {t.split("/")[0] for t in tags} == {f"skill:{e.split(':')[1]}" for e in created}
