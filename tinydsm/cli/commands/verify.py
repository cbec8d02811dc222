"""``tinydsm verify``: the Python and C++ agents in lockstep, images compared after every step.

For each seed the Python agent (the specification) develops in the world and the
C++ runtime built for the same config replays each step's pose packets; with
``--target`` the Cortex-M0+ image of the same config replays them too, in the
emulator (three ways). It prints "identical: N steps, B-byte image" when every
step's image, results and actions agree on every side, else the first divergence
(step, side, record, field, both values) and exits 1. With ``--target`` it also prints each
skill's cycles per step on the Cortex-M0+ (the SDK's divider charged, as the firmware divides)
and their ms at the firmware's clock, beside the paper's time of a learning step.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import sys

from tinydsm.config import rp2040
from tinydsm.config.experiment import MAX_MINUTES, load_experiment
from tinydsm.experiments.paper import IM_CONFIG_NAMES, figures, with_im_config
from tinydsm.model.errors import UsageError
from tinydsm.model.memory.requests import POLICIES
from tinydsm.toolchain.verify import lockstep

from .common import (
    add_config,
    add_learner,
    add_seeds,
    check_counts,
    check_out,
    check_steps,
    output_folder,
    progress,
    robot_from,
    seed_range,
    write_json,
)

__all__ = ["add_arguments", "run", "FILES", "DIVERGED"]

#: Every file the command may write into --out (commands/common.py output_folder).
FILES = ("report.json",)

#: Exit status when the two agents differ (bad input is 2, as everywhere).
DIVERGED = 1


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_config(p)
    add_learner(p)
    add_seeds(p, default=1, runs="seeds, one lockstep run each, stopping at the first that diverges")
    p.add_argument("--minutes", type=float, metavar="M",
                   help=f"simulated minutes per seed, at most {MAX_MINUTES:g} (default: the experiment's, else 15)")
    p.add_argument("--im-config", metavar="NAME", default=None,
                   help=f"an IM configuration of the paper's Table III: {', '.join(IM_CONFIG_NAMES)} "
                        "(default: the config's own [im])")
    p.add_argument("--policy", choices=POLICIES, default=None,
                   help="memory policy (default: the config's memory.policy)")
    p.add_argument("--experiment", metavar="F",
                   help="experiment TOML whose minutes and [[events]] (a load change) apply; its seed and "
                        "health do not (the seeds are --seeds and --first-seed)")
    p.add_argument("--out", metavar="DIR", default=None, help="also write report.json into DIR")
    p.add_argument("--target", action="store_true",
                   help="also replay every step on the Cortex-M0+ image in the emulator (needs arm-none-eabi-g++)")


def run(args: argparse.Namespace) -> int:
    check_counts(args)
    if args.out is not None:
        check_out(args.out, files=FILES)  # refused before the runtime is built
    robot = robot_from(args, develops=True)
    if args.im_config is not None:
        if args.im_config not in IM_CONFIG_NAMES:
            raise UsageError("--im-config", args.im_config,
                             f"unknown IM configuration; choose from {', '.join(IM_CONFIG_NAMES)}")
        robot = with_im_config(robot, args.im_config)
    if args.policy is not None:
        robot = dataclasses.replace(robot, memory=dataclasses.replace(robot.memory, policy=args.policy))
    # as in `tinydsm run`: --minutes overrides the file's, and every event must fall within the run
    experiment = load_experiment(args.experiment, minutes=args.minutes, world=robot.world)
    check_steps("--minutes" if args.minutes is not None else "minutes", experiment.minutes)
    minutes, events = experiment.minutes, experiment.events
    from tinydsm.toolchain.native import module_for  # the runtime for this config: built now, before the runs

    module = module_for(robot)
    target = _target(robot) if args.target else None
    with contextlib.ExitStack() as stack:  # --out staged now: a folder it cannot write in is refused before the runs
        out = None if args.out is None else stack.enter_context(output_folder(args.out, "verify", FILES))
        runs = []
        total = args.seeds * minutes
        with progress(total, "verify", unit="min") as bar:
            for k, seed in enumerate(seed_range(args)):
                done = k * minutes
                run_ = lockstep(robot, seed, minutes, events, module=module, target=target,
                                on_step=lambda t: bar.update(done + t / 60_000 - bar.n))
                runs.append(run_)
                if run_.divergence is not None:
                    break
        steps = sum(r.steps for r in runs)
        first = next((r for r in runs if r.divergence is not None), None)
        # a cost is the target's only where the target decided as the model did: none after a divergence
        cycles = _cycles(robot, runs, target.divider) if target is not None and first is None else None
        if out is not None:
            write_json(out / "report.json", {
                "robot": robot.name, "learner": robot.learner.kind, "policy": robot.memory.policy,
                "im_config": args.im_config, "minutes": minutes, "seeds": [r.seed for r in runs],
                "sides": ["Python", *runs[0].sides],
                "steps": steps, "identical": first is None, "target_cycles": cycles,
                "runs": [r.as_json() for r in runs]})
    if first is not None:
        print(f"seed {first.seed}: {first.divergence.line()}", file=sys.stderr)
        return DIVERGED
    sides = " and ".join(["Python", *runs[0].sides])
    print(f"identical: {steps:,} steps, {runs[0].image_bytes:,}-byte image "
          f"({sides}; {len(runs)} seed{'s' if len(runs) > 1 else ''} x {minutes:g} min, {robot.learner.kind}, "
          f"{robot.memory.policy}{', ' + args.im_config if args.im_config else ''})")
    if cycles is not None:
        print(_format_cycles(cycles), end="")
    return 0


def _cycles(robot, runs, divider: str) -> dict:
    """Each skill's cycles per step on the Cortex-M0+ over every seed's run (report.json's
    ``target_cycles``, docs/verify.md), and their ms at the clock the generated firmware runs at."""
    from tinydsm.toolchain.step_costs import skill_cycles

    hz = rp2040.SDK_CLOCK_HZ
    rows = skill_cycles(robot, [c for r in runs for c in r.costs])
    return {"divider": divider, "clock_hz": hz, "paper_step_ms": list(figures()["results"]["step_time_ms"]),
            "skills": [{"skill": s.skill, "steps": s.steps, "cycles_min": s.min, "cycles_median": s.median,
                        "cycles_max": s.max, "instructions_median": s.median_instructions,
                        "ms_median": s.median * 1e3 / hz, "ms_max": s.max * 1e3 / hz}
                       for s in rows]}


def _format_cycles(cycles: dict) -> str:
    """The printed lines of ``_cycles``: one per skill, median and max, cycles and ms."""
    low, high = cycles["paper_step_ms"]
    lines = [f"cycles per step on the Cortex-M0+ ({cycles['divider']} divider), ms at "
             f"{cycles['clock_hz'] / 1e6:g} MHz against the paper's {low} to {high} ms a learning step:"]
    width = max((len(s["skill"]) for s in cycles["skills"]), default=0)
    for s in cycles["skills"]:
        lines.append(f"  {s['skill']:<{width}} {s['steps']:>6,} steps: median {s['cycles_median']:,} "
                     f"({s['ms_median']:.3f} ms), max {s['cycles_max']:,} ({s['ms_max']:.3f} ms)")
    return "\n".join(lines) + "\n"


def _target(robot):
    """The loaded Cortex-M0+ image of ``robot`` (built now, before the runs, or from the cache).
    Raises UsageError when the ARM compiler is missing."""
    from tinydsm.toolchain import target_build

    if not target_build.available():
        raise UsageError("--target", "on", f"{target_build.CXX} is not installed (scripts/toolchain installs it)")
    from tinydsm.toolchain.target_agent import target_for

    return target_for(robot, divider="sdk")  # the firmware links the SDK's divider: its cycles are the device's
