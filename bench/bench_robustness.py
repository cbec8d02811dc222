"""The development envelope on noisy bodies, before and after each ``[assessment]`` option.

Each option set (``OPTIONS``: the paper's method, re-assessing a candidate as the median of k
executions, mastery on m of n, the median pose reading of ``[sas] pose_samples``, and their
combinations) develops each body of ``CONDITIONS`` (rows of ``tinydsm envelope``'s grid) over
seeds; a cell is the share of seeds complete by 15 minutes (envelope_stats.completion_min: E_t
reaches every skill, the paper's experience, with f >= f_thr after one interaction) and the
median minutes to completion. Prints the table and writes JSON.

    python bench/bench_robustness.py --seeds 10 --minutes 15 --out out/robustness.json
    python bench/bench_robustness.py --options paper,recommended --conditions "all moderate"

Seeds count from --first-seed, as the envelope's do, so a paper row is the envelope's own.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tinydsm.model.assessment import CANDIDATE_EXECUTIONS, MASTERY_WINDOW_MAX, AssessmentConfig  # noqa: E402
from tinydsm.cli.commands.common import run_all  # noqa: E402
from tinydsm.cli.commands.envelope import EARLY_MIN, FRAME_MS, SETTINGS, _robot_of  # noqa: E402
from tinydsm.cli.commands.envelope_stats import censored_median, completion_min  # noqa: E402
from tinydsm.config.experiment import ExperimentConfig
from tinydsm.config.robot import load_robot
from tinydsm.model.params import RobotConfig  # noqa: E402
from tinydsm.experiments.jobs import Job  # noqa: E402
from tinydsm.model.fixed import Q16_ONE, q16_from_float  # noqa: E402
from tinydsm.model.sas import POSE_SAMPLES  # noqa: E402

#: The bodies the acceptance names, and the default robot (whose figures must not move).
CONDITIONS = ("default robot", "all moderate", "camera 1 mm, 1° + push 45 ms", "all at the limit")

#: Option sets by name: "paper", or parts joined by " + ": "reassess K" ([assessment]
#: candidate_executions), "mastery M/N" (mastery_passes / mastery_window), "median P" ([sas]
#: pose_samples), "gain G" (the learners' proposal gain, [learner.sa] / [learner.q] step_gain).
#: The default list: each option alone and every combination, for each reading
#: of the mastery rule measured (2 of 3: mastery needs two passes; 1 of 3: a regression needs
#: three failures in a row).
OPTIONS = ("paper", "reassess 3", "mastery 2/3", "mastery 1/3", "median 5",
           "reassess 3 + mastery 2/3", "reassess 3 + mastery 1/3", "reassess 3 + median 5",
           "mastery 2/3 + median 5", "mastery 1/3 + median 5",
           "reassess 3 + mastery 2/3 + median 5", "reassess 3 + mastery 1/3 + median 5")
RECOMMENDED = "mastery 1/3 + median 9 + gain 0.4"


def parse_option(name: str) -> tuple[int, AssessmentConfig, int | None]:
    """(pose_samples, AssessmentConfig, step gain) of an option set's name; ValueError for a bad one.

    "gain G" sets the learners' proposal gain (``learner.sa.step_gain`` and ``learner.q.step_gain``,
    the neighbourhood the paper leaves open: docs/paper-notes.md, "Learners"); None keeps the config's."""
    samples, gain, kw = 1, None, {}
    for part in ([] if name == "paper" else name.split(" + ")):
        what, _, value = part.partition(" ")
        if what == "reassess":
            kw["candidate_executions"] = int(value)
        elif what == "mastery":
            m, _, n = value.partition("/")
            kw.update(mastery_passes=int(m), mastery_window=int(n))
        elif what == "median":
            samples = int(value)
        elif what == "gain":
            gain = q16_from_float(float(value))
        else:
            raise ValueError(f"unknown option {part!r}")
    rule = AssessmentConfig(**kw)
    if (samples not in POSE_SAMPLES or rule.candidate_executions not in CANDIDATE_EXECUTIONS
            or not 1 <= rule.mastery_passes <= rule.mastery_window <= MASTERY_WINDOW_MAX
            or (gain is not None and not 0 < gain <= Q16_ONE)):
        raise ValueError("a value outside what the config allows (docs/paper-notes.md)")
    return samples, rule, gain


def robot_for(base: RobotConfig, condition: str, option: str, charge_frames: bool = False) -> RobotConfig:
    """The body with the option set; ``charge_frames``: each execution's turnaround lengthened by
    the extra frames of its two readings, as the envelope's "frames charged" row does (the
    simulated camera reads in no time; a re-execution is charged by the world like any other)."""
    setting = next(s for s in SETTINGS if s.label == condition)
    samples, rule, gain = parse_option(option)
    robot = dataclasses.replace(_robot_of(base, setting), pose_samples=samples, assessment=rule)
    if gain is not None:
        lp = robot.learner
        robot = dataclasses.replace(robot, learner=dataclasses.replace(
            lp, sa=dataclasses.replace(lp.sa, step_gain=gain), q=dataclasses.replace(lp.q, step_gain=gain)))
    if charge_frames and samples > 1:
        extra = round(2 * (samples - 1) * FRAME_MS)
        robot = dataclasses.replace(robot, world=dataclasses.replace(
            robot.world, overhead_ms=robot.world.overhead_ms + extra))
    return robot


HEADER = "| body | option | complete by {by:g} min | median min | regressions |"


def table_row(cell: dict) -> str:
    """A cell as docs/results.md quotes it (tests/test_results_robustness.py checks each one)."""
    med = "—" if cell["median_min"] is None else f"{cell['median_min']:.2f}"
    return (f"| {cell['condition']} | {cell['option']} | {cell['complete']}/{cell['seeds']} | {med} | "
            f"{cell['regressions_per_run']:.0f} |")


def pivot_rows(cells: list[dict], conditions: tuple[str, ...] = CONDITIONS) -> list[str]:
    """One row per option set, one column per body: "complete · median min · regressions"
    (docs/results.md's table of every option and combination)."""
    options = list(dict.fromkeys(c["option"] for c in cells))
    rows = []
    for o in options:
        cols = []
        for body in conditions:
            c = next((c for c in cells if c["option"] == o and c["condition"] == body), None)
            med = "" if c is None else ("—" if c["median_min"] is None else f"{c['median_min']:.2f}")
            cols.append("" if c is None else f"{c['complete']}/{c['seeds']} · {med} · {c['regressions_per_run']:.0f}")
        rows.append(f"| {o} | " + " | ".join(cols) + " |")
    return rows


def grid_rows(cells: list[dict]) -> list[str]:
    """One row per body, one column per option set, in run order: the same cells as pivot_rows."""
    options = list(dict.fromkeys(c["option"] for c in cells))
    rows = []
    for body in dict.fromkeys(c["condition"] for c in cells):
        cols = []
        for o in options:
            c = next(c for c in cells if c["option"] == o and c["condition"] == body)
            med = "—" if c["median_min"] is None else f"{c['median_min']:.2f}"
            cols.append(f"{c['complete']}/{c['seeds']} · {med} · {c['regressions_per_run']:.0f}")
        rows.append(f"| {body} | " + " | ".join(cols) + " |")
    return rows


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--first-seed", type=int, default=1)
    p.add_argument("--minutes", type=float, default=EARLY_MIN)
    p.add_argument("--options", default=",".join(OPTIONS),
                   help="option sets, comma-separated: paper, or e.g. 'reassess 3 + mastery 1/3 + median 5' "
                        "(or 'recommended')")
    p.add_argument("--conditions", default="|".join(CONDITIONS), help="bodies, '|'-separated")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--charge-frames", action="store_true",
                   help="charge the extra camera frames of a median reading to each execution's turnaround")
    p.add_argument("--agent", choices=("python", "native"), default="python")
    p.add_argument("--out", type=Path, default=Path("out/robustness.json"))
    args = p.parse_args(argv)
    options = [RECOMMENDED if o == "recommended" else o for o in args.options.split(",") if o]
    conditions = [c for c in args.conditions.split("|") if c]
    for o in options:
        try:
            parse_option(o)
        except ValueError as exc:
            p.error(f"--options: {o!r}: {exc}")
    for c in conditions:
        if c not in {s.label for s in SETTINGS}:
            p.error(f"--conditions: unknown body {c!r}")
    base = load_robot()
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    jobs = [Job(f"{c}\t{o}", robot_for(base, c, o, args.charge_frames), ExperimentConfig(minutes=args.minutes, seed=s),
                agent=args.agent)
            for c in conditions for o in options for s in seeds]
    t0, c0 = time.perf_counter(), time.process_time()
    records = run_all(jobs, args.workers, "robustness")
    wall = time.perf_counter() - t0
    n_goal = len(base.skills)
    by = min(EARLY_MIN, args.minutes)
    cells = []
    for c in conditions:
        for o in options:
            runs = [r for r in records if r.label == f"{c}\t{o}"]
            done = [completion_min(r.t_min, r.experience, n_goal) for r in runs]
            regress = [sum(e.startswith("regressed:") for _, e in r.events) for r in runs]
            cells.append({"condition": c, "option": o, "seeds": len(runs), "minutes": args.minutes,
                          "complete_by": by, "complete": sum(t is not None and t <= by for t in done),
                          "median_min": censored_median(done), "regressions_per_run": sum(regress) / len(runs),
                          "completion_min": {str(r.seed): t for r, t in zip(runs, done)}})
    print("\n".join([HEADER.format(by=by), "|---|---|---|---|---|", *map(table_row, cells)]))
    print(f"{len(jobs)} runs of {args.minutes:g} min, {args.workers} workers, agent {args.agent}: "
          f"{wall:.0f} s wall (this process's CPU {time.process_time() - c0:.0f} s)")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"seeds": args.seeds, "first_seed": args.first_seed, "minutes": args.minutes,
                                    "agent": args.agent, "charge_frames": args.charge_frames, "cells": cells},
                                   indent=1, ensure_ascii=False) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
