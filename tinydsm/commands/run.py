"""``tinydsm run``: one development run of a robot, with its trace, plot and summary."""

from __future__ import annotations

import argparse

from ..config import load_experiment
from ..development import develop, has_masterable_skills
from ..fixed import q16_to_float
from ..plots import plot_development
from ..summary import format_summary, summarise
from .common import (
    add_config,
    add_health,
    add_learner,
    add_out,
    health_from,
    positive,
    prepare_out,
    progress,
    robot_from,
    write_json,
    write_jsonl,
)

__all__ = ["add_arguments", "run"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_config(p)
    add_learner(p)
    p.add_argument("--seed", type=int, metavar="N", help="random seed (default: the experiment's, else 1)")
    p.add_argument("--minutes", type=float, metavar="M", help="simulated minutes (default: 15)")
    p.add_argument("--experiment", metavar="F", help="experiment TOML: minutes, seed, health, [[events]]")
    add_health(p)
    add_out(p, "out/run")


def run(args: argparse.Namespace) -> int:
    robot = robot_from(args)
    if args.minutes is not None:
        positive("--minutes", args.minutes)
    experiment = load_experiment(args.experiment, minutes=args.minutes, seed=args.seed, health=health_from(args))
    if not has_masterable_skills(robot):
        print(f"tinydsm run: robot {robot.name} has no masterable skills (its skill pool is empty)")
        return 0
    out = prepare_out(args.out)
    with progress(experiment.minutes, f"run seed {experiment.seed}") as bar:
        rows = list(develop(robot, experiment, on_step=lambda t: bar.update(t / 60_000 - bar.n)))
    write_jsonl(out / "trace.jsonl", rows)
    summary = summarise(robot, rows, seed=experiment.seed, minutes=experiment.minutes,
                        health=experiment.health)
    write_json(out / "summary.json", summary.to_json())
    plot_development(rows, [s.name for s in robot.skills], out / "development.png",
                     f"{robot.name}: {robot.learner.kind}, seed {experiment.seed}",
                     f_threshold=q16_to_float(robot.im.f_threshold))
    print(format_summary(summary))
    print(f"wrote {out / 'trace.jsonl'}, {out / 'summary.json'}, {out / 'development.png'}")
    return 0
