"""``tinydsm run``: one development run of a robot, with its trace, plot and summary."""

from __future__ import annotations

import argparse
from pathlib import Path

from tinydsm.config.experiment import DEFAULT_MINUTES, DEFAULT_SEED, MAX_MINUTES, load_experiment
from tinydsm.experiments.development import Development, has_masterable_skills
from tinydsm.experiments.plots import plot_development
from tinydsm.experiments.power_cuts import MAX_POWER_CUTS, OVERTIME_MINUTES, PowerCutRun, format_cuts
from tinydsm.experiments.summary import format_summary, summarise
from tinydsm.model.errors import ImageError, UsageError
from tinydsm.model.fixed import q16_to_float

from .common import (
    add_agent,
    add_config,
    add_health,
    add_learner,
    add_out,
    agent_from,
    check_counts,
    check_steps,
    health_from,
    output_folder,
    progress,
    read_image,
    robot_from,
    write_json,
    write_jsonl,
)

__all__ = ["add_arguments", "run", "FILES"]


#: Every file the command may write into --out (commands/common.py output_folder).
FILES = ("trace.jsonl", "summary.json", "development.png", "image.bin", "power_cuts.json")


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_config(p)
    add_learner(p)
    p.add_argument("--seed", type=int, metavar="N",
                   help=f"random seed, 0 to 2**64 - 1 (default: the experiment's, else {DEFAULT_SEED})")
    p.add_argument("--minutes", type=float, metavar="M",
                   help=f"simulated minutes, at most {MAX_MINUTES:g} (default: the experiment's, else "
                        f"{DEFAULT_MINUTES:g})")
    p.add_argument("--experiment", metavar="F", help="experiment TOML: minutes, seed, health, [[events]]")
    add_health(p)
    add_agent(p)
    p.add_argument("--resume", metavar="IMAGE",
                   help="continue from a saved SRAM image (a run's image.bin): the agent's whole state; "
                        "the world starts afresh")
    p.add_argument("--power-cuts", type=int, metavar="N", default=0,
                   help="snapshot the image into a simulated flash ([persist]) and cut the power N times "
                        "during random snapshot writes, drawn from the seed; reports what each cut cost. The run "
                        "goes past its minutes until all N cuts are made and every skill is learned, at most "
                        f"{OVERTIME_MINUTES:g} min more (default: 0, no snapshots)")
    add_out(p, "out/run")


def run(args: argparse.Namespace) -> int:
    check_counts(args)
    robot = robot_from(args)
    experiment = load_experiment(args.experiment, minutes=args.minutes, seed=args.seed, health=health_from(args),
                                 world=robot.world)
    check_steps("--minutes" if args.minutes is not None else "minutes", experiment.minutes)
    if not has_masterable_skills(robot):
        print(f"tinydsm run: robot {robot.name} has no masterable skills (its skill pool is empty)")
        return 0
    agent = agent_from(args, [robot])
    image = None
    if args.resume is not None:
        image = read_image(args.resume, robot)
    if not 0 <= args.power_cuts <= MAX_POWER_CUTS:
        raise UsageError("--power-cuts", args.power_cuts, f"must be in [0, {MAX_POWER_CUTS}]")
    if args.power_cuts and image is not None:
        raise UsageError("--power-cuts", args.power_cuts, "starts from a clean flash: not with --resume")
    cuts = PowerCutRun(robot, experiment, args.power_cuts, agent) if args.power_cuts else None
    try:
        dev = cuts.dev if cuts else Development(robot, experiment, agent, image)  # refuses another config's image
    except ImageError as exc:  # the image's field is named; so is the file it came from
        raise ImageError("--resume", args.resume, str(exc)) from None
    out = Path(args.out)
    with output_folder(args.out, "run", FILES) as stage:
        with progress(experiment.minutes, f"run seed {experiment.seed}") as bar:
            try:
                tick = lambda t: bar.update(min(t / 60_000, experiment.minutes) - bar.n)  # noqa: E731
                # with power cuts the run may go on past its minutes (PowerCutRun.rows)
                rows = cuts.rows(on_step=tick) if cuts else list(dev.rows(on_step=tick))
            except RuntimeError as exc:  # the image passed both checks: a runtime refusal is still its fault
                from tinydsm.toolchain.native import NativeError  # with the runtime, which --agent native has loaded

                if image is None or not isinstance(exc, NativeError):
                    raise
                raise ImageError("--resume", args.resume, f"the runtime refused a step on it: {exc}") from None
        write_jsonl(stage / "trace.jsonl", rows)
        (stage / "image.bin").write_bytes(bytes(dev.agent.memory.sram))
        # the minutes run: past the experiment's when power cuts were still due (PowerCutRun)
        minutes = experiment.minutes if cuts is None else max(experiment.minutes, round(cuts.end_ms / 60_000, 2))
        summary = summarise(robot, rows, seed=experiment.seed, minutes=minutes,
                            health=experiment.health)
        write_json(stage / "summary.json", summary.to_json())
        if cuts is not None:
            write_json(stage / "power_cuts.json", cuts.report())
        plot_development(rows, [s.name for s in robot.skills], stage / "development.png",
                         f"{robot.name}: {robot.learner.kind}, seed {experiment.seed}",
                         f_threshold=q16_to_float(robot.im.f_threshold), developable=summary.developable_skills)
    print(format_summary(summary))
    if cuts is not None:
        print(format_cuts(cuts, rows))
    written = [name for name in FILES if cuts is not None or name != "power_cuts.json"]
    print("wrote " + ", ".join(str(out / name) for name in written))
    return 0
