"""docs/target.md's measured figures of the Cortex-M0+ image as the runs of docs/results/target/ hold
them: the steps `bench/bench_verify_target.py` compares three ways (verify_target.json), and the
cycles, instructions and stack of a step, per skill, from `bench/bench_target_step.py`
(target_step.json). The targets themselves are the bench's (`--check`); these tests tie the
quoted figures to a run, so a rerun that moves them fails here until the doc follows."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.results_doc import section_text, tables

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "target.md"
RUNS = ROOT / "docs" / "results" / "target"
VERIFY = "## `tinydsm verify --target`"
STEP = "## A step's cost: `bench/bench_target_step.py`"
CYCLE_TARGET, SEQUENCE_TARGET, STACK_TARGET = 13_300, 40_000, 1024  # bench/bench_target_step.py's


def n(v: int) -> str:
    return f"{v:,}"


def test_the_three_way_step_counts_are_the_bench_s_runs():
    data = json.loads((RUNS / "verify_target.json").read_text())
    rows = tables(VERIFY, "\n## ", doc=DOC)[0]
    steps = {k: sum(v.values()) for k, v in data["runs"].items()}
    want = [[k.upper(), f"{data['seeds']} x {data['minutes']:g} min", n(steps[k])] for k in data["runs"]]
    want.append(["total", str(data["seeds"] * len(steps)), f"{n(sum(steps.values()))}, every image identical"])
    assert rows == want
    text = section_text(VERIFY, "\n## ", doc=DOC)
    assert (f"`bench/bench_verify_target.py` runs {data['minutes']:g}-minute runs for SA and Q on seeds 1 to "
            f"{data['seeds']} ({data['wall_s']:.0f} s") in text
    per_run = sum(steps.values()) / (data["seeds"] * len(steps))
    assert f"A {data['minutes']:g}-minute run has about {round(per_run, -1):.0f} steps" in text


def _step_rows(data: dict) -> list[list[str]]:
    """The step-cost table as the bench's figures give it: the limit named on its first row."""
    rows, named = [], set()
    for learner, res in data["learners"].items():
        for s in res["skills"]:
            lib, sdk = s["libgcc"], s["sdk"]
            limit = SEQUENCE_TARGET if s["kind"] == "sequence" else CYCLE_TARGET
            margin = limit - sdk["cycles_median"]
            verdict = (f"met, {n(margin)} under" if margin >= 0 else f"missed by {n(-margin)}")
            if limit not in named:
                verdict, named = f"≤ {n(limit)}: {verdict}", named | {limit}
            rows.append([learner.upper(), sdk["skill"], s["kind"], str(sdk["steps"]),
                         " / ".join(n(lib[k]) for k in ("cycles_min", "cycles_median", "cycles_max")),
                         " / ".join(n(sdk[k]) for k in ("cycles_min", "cycles_median", "cycles_max")),
                         n(sdk["instructions_median"]), f"{sdk['median_us']:.1f}", verdict])
    return rows


def test_the_step_cost_table_is_the_bench_s_run():
    data = json.loads((RUNS / "target_step.json").read_text())
    step_table, targets = tables(STEP, "\n## ", doc=DOC)[:2]
    assert step_table == _step_rows(data)
    skills = [s["sdk"] | {"kind": s["kind"]} for res in data["learners"].values() for s in res["skills"]]
    plain = sorted(s["cycles_median"] for s in skills if s["kind"] != "sequence")
    seq = sorted(s["cycles_median"] for s in skills if s["kind"] == "sequence")
    stack = max(res["stack_bytes"] for res in data["learners"].values())
    by_figure = {r[0]: r[2:] for r in targets}
    assert by_figure["cycles of an atomic or move step (median, sdk)"] == [
        f"{n(plain[0])} to {n(plain[-1])}", "met" if plain[-1] <= CYCLE_TARGET else "missed"]
    assert by_figure["cycles of a MOVE SQUARE step (median, sdk)"] == [
        f"{n(seq[0])} to {n(seq[-1])}", "met" if seq[-1] <= SEQUENCE_TARGET else "missed"]
    assert by_figure["stack high-water mark of a step"] == [f"{stack} B painted", "met" if stack <= STACK_TARGET else "missed"]
    us = sorted(s["median_us"] for s in skills if s["kind"] != "sequence")
    us_seq = sorted(s["median_us"] for s in skills if s["kind"] == "sequence")
    text = section_text(STEP, "\n## ", doc=DOC)
    assert (f"A step is {us[0]:.0f} to {us[-1]:.0f} µs at 125 MHz (a MOVE SQUARE step {us_seq[0]:.0f} to "
            f"{us_seq[-1]:.0f} µs)") in text
    assert f"The default run ({data['seeds']} seeds × {data['minutes']:g} min, both learners" in text
    ten = json.loads((RUNS / "verify_target.json").read_text())  # the same runs: seeds 1-10, 15 min
    steps = {k: n(sum(v.values())) for k, v in ten["runs"].items()}
    assert f"with `--seeds {ten['seeds']}` ({steps['sa']} SA and {steps['q']} Q steps)" in text


@pytest.mark.slow
def test_the_runs_step_counts_are_what_the_model_runs_now():
    """The steps of each committed run, and which skill each step selected, are the model's: the
    Python agent's development runs, made again (the images' identity three ways is the bench's to
    show; a change that moves a run's steps fails here until the runs are made again)."""
    from tinydsm.config.experiment import ExperimentConfig
    from tinydsm.config.robot import load_robot
    from tinydsm.experiments.development import develop

    def selected(learner: str, seed: int, minutes: float) -> list[str]:
        robot = load_robot().with_learner(learner)
        return [r["selected"] for r in develop(robot, ExperimentConfig(minutes=minutes, seed=seed))]

    verify = json.loads((RUNS / "verify_target.json").read_text())
    for learner, runs in verify["runs"].items():
        assert {s: len(selected(learner, int(s), verify["minutes"])) for s in runs} == runs, learner
    costs = json.loads((RUNS / "target_step.json").read_text())
    for learner, res in costs["learners"].items():
        picks = [k for seed in range(1, costs["seeds"] + 1) for k in selected(learner, seed, costs["minutes"])]
        assert {s["sdk"]["skill"]: s["sdk"]["steps"] for s in res["skills"]} == {k: picks.count(k) for k in set(picks)}
        assert res["steps"] == len(picks)


@pytest.mark.slow
def test_the_1000_skill_robot_runs_three_ways_as_quoted():
    """"(`lockstep(robot, 2, 0.3, target=True)`: N steps identical); its first steps (atomic) cost
    about C cycles each (their median, T ms at 125 MHz ...)", and its B-byte dsm_image (some 20 s)."""
    import re
    import statistics

    from tinydsm.config.robot import load_robot
    from tinydsm.plan.scale import with_copies
    from tinydsm.toolchain import target_build
    from tinydsm.toolchain.verify import lockstep

    if not target_build.available():
        pytest.skip(f"{target_build.CXX} is not installed (scripts/toolchain installs it)")
    text = " ".join((ROOT / "docs" / "target.md").read_text().split())
    (image,) = re.findall(r'with_copies\(load_robot\(\), "ML", 995\)`, a ([\d,]+)-byte `dsm_image`', text)
    ((steps, cycles, ms),) = re.findall(r"`lockstep\(robot, 2, 0\.3, target=True\)`: (\d+) steps identical\); its "
                                        r"first steps \(atomic\) cost about ([\d,]+) cycles each \(their median, "
                                        r"([\d.]+) ms at 125 MHz", text)
    run = lockstep(with_copies(load_robot(), "ML", 995), 2, 0.3, target=True)
    assert run.divergence is None and run.steps == int(steps) and run.image_bytes == int(image.replace(",", ""))
    median = statistics.median(c.cycles for c in run.costs)
    assert {c.skill for c in run.costs} <= {"AML", "AMA"}  # the first steps: atomic
    assert round(median, -3) == int(cycles.replace(",", "")) and f"{median / 125e3:.1f}" == ms


def test_the_stack_prose_is_the_bench_s_run_and_the_image_s_frames():
    """"The stack: the painted mark of every step is M B. gcc's -fstack-usage frames on the path
    are dsm_replay_step A, step_with B and agent_step C B ... gives D B": the mark is the
    bench's run, the frames and the bound the built image's (bench_target_step prints both)."""
    import re

    from tinydsm.config.robot import load_robot
    from tinydsm.toolchain import target_build
    from tinydsm.toolchain.step_costs import step_stack_bound

    if not target_build.available():
        pytest.skip(f"{target_build.CXX} is not installed (scripts/toolchain installs it)")
    text = " ".join(DOC.read_text().split())
    ((mark, replay, step_with, agent_step, bound),) = re.findall(
        r"The stack: the painted mark of every step is (\d+) B\. gcc's `-fstack-usage` frames on the path are "
        r"`dsm_replay_step` (\d+), `step_with` (\d+) and `agent_step` (\d+) B\..*? of the image and gives "
        r"([\d,]+) B, an over-approximation", text)
    data = json.loads((RUNS / "target_step.json").read_text())
    assert {res["stack_bytes"] for res in data["learners"].values()} == {int(mark)}
    built = target_build.build(load_robot())
    frames = target_build.stack_usage(built)
    assert (frames["dsm_replay_step"], frames["{anonymous}::step_with"], frames["tinydsm::agent_step"]) == (
        int(replay), int(step_with), int(agent_step))
    assert step_stack_bound(built.elf) == int(bound.replace(",", ""))


def test_the_step_medians_against_the_kinds_switches_are_as_quoted():
    """"each median 1.8 to 1.9 % above those (... SA 10,998 / ... and Q 11,491 / ... for AML / AMA
    / ML / MA / MS)": the bench's sdk medians over the switches' figures the text gives."""
    import re

    text = " ".join(DOC.read_text().split())
    ((low, high),) = re.findall(r"switch`es before the skill language, each median ([\d.]+) to ([\d.]+) % above", text)
    ((sa, q),) = re.findall(r"\(SA ([\d, /]+) and Q ([\d, /]+) for AML / AMA / ML / MA / MS\)", text)
    data = json.loads((RUNS / "target_step.json").read_text())
    ratios = []
    for learner, quoted in (("sa", sa), ("q", q)):
        old = [int(v.replace(",", "")) for v in quoted.split(" / ")]
        new = [s["sdk"]["cycles_median"] for s in data["learners"][learner]["skills"]]
        ratios += [100 * (b / a - 1) for a, b in zip(old, new, strict=True)]
    assert (f"{min(ratios):.1f}", f"{max(ratios):.1f}") == (low, high)
