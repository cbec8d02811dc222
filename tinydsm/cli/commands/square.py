"""``tinydsm square``: after development, execute the MOVE SQUARE skill repeatedly (Sec. V-C).

The error of a run is the cumulative endpoint error of the square: the
distance between where it started and where it ended (true positions; the
camera's reading of it is reported too).
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from tinydsm.config.experiment import ExperimentConfig
from tinydsm.experiments.development import Development, never_developable
from tinydsm.experiments.plots import plt, save_figure
from tinydsm.model.errors import ConfigError, UsageError
from tinydsm.model.fixed import q16_to_float
from tinydsm.model.kg import MOTOR
from tinydsm.model.sas import Action, PosePacket, ScalarPacket

from .common import (
    add_config,
    add_learner,
    add_minutes,
    add_out,
    add_seed,
    body_flags,
    check_counts,
    markdown_table,
    minutes_text,
    output_folder,
    progress,
    robot_from,
    write_json,
    write_text,
)

__all__ = ["add_arguments", "run", "FILES", "RecordingIO"]


#: Every file the command may write into --out (commands/common.py output_folder).
FILES = ("results.json", "square.png", "summary.md")


class RecordingIO:
    """The world as the agent sees it, recording the true pose after every action."""

    def __init__(self, world) -> None:  # noqa: ANN001 - emulator.World
        self.world = world
        self.path = [world.true_pose()]

    def read_pose(self) -> PosePacket:
        return self.world.read_pose()

    def read_scalar(self, sensor: int) -> ScalarPacket:
        return self.world.read_scalar(sensor)

    def execute(self, action: Action) -> None:
        self.world.execute(action)
        self.path.append(self.world.true_pose())


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_config(p)
    add_learner(p)
    add_seed(p)
    add_minutes(p)
    p.add_argument("--runs", type=int, default=10, metavar="N", help="squares to execute (default: 10)")
    p.add_argument("--skill", metavar="NAME",
                   help="the sequence skill, one that drives a motor (default: the config's first such)")
    add_out(p, "out/square")


def _projected(path: list[tuple[float, float, float]]) -> np.ndarray:
    """The path relative to its start, rotated so that the first segment points along +x."""
    xy = np.array([(p[0], p[1]) for p in path]) - np.array(path[0][:2])
    first = xy[1] if len(xy) > 1 and np.hypot(*xy[1]) > 1e-9 else np.array([1.0, 0.0])
    a = -math.atan2(first[1], first[0])
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    return xy @ rot.T


def run(args: argparse.Namespace) -> int:
    check_counts(args)
    robot = robot_from(args, develops=True)
    # the error of a square is where the robot ends: a sequence that drives no motor has none
    kinds = dict(robot.kg_actuators)
    moving = [s.name for s in robot.skills if s.is_sequence and any(kinds.get(a) == MOTOR for a in s.actuators)]
    if args.skill is None and not moving:
        raise ConfigError("--config", args.config or "built-in",
                          f"robot {robot.name} has no sequence skill that drives a motor: no square to execute")
    never = never_developable(robot)
    # an empty --skill is refused below, as any other name that is no moving sequence: not taken for none
    name = args.skill if args.skill is not None else next((m for m in moving if m not in never), moving[0])
    if name not in moving:
        sequences = [s.name for s in robot.skills if s.is_sequence]
        why = "drives no motor, so it has no endpoint error" if name in sequences else "is not a sequence skill"
        raise UsageError("--skill", args.skill, f"{why}; choose one of {', '.join(moving)}")
    if name in never:  # it would never be discovered: the run would only end saying so
        why = (f"robot {robot.name} can never develop {name} (the body lacks what it or a skill it requires "
               "needs): no square to execute")
        if args.skill is not None:
            raise UsageError("--skill", args.skill, why)
        raise ConfigError("--config", args.config or "built-in", why)
    with output_folder(args.out, "square", FILES) as out:
        dev = Development(robot, ExperimentConfig(minutes=args.minutes, seed=args.seed))
        with progress(args.minutes, f"develop seed {args.seed}") as bar:
            for _ in dev.rows(on_step=lambda t: bar.update(t / 60_000 - bar.n)):
                pass
        agent, world = dev.agent, dev.world
        i = agent.kg.names.index(name)
        if agent.slots[i] is None:
            print(f"tinydsm square: {name} was not discovered within {minutes_text(args.minutes, 'simulated')}; "
                  "nothing written", file=sys.stderr)
            return 1  # a result, not bad input; nothing staged: nothing written
        runs = []
        for k in range(args.runs):
            world.reset_if_near_wall()
            io = RecordingIO(world)
            res = agent.perform(name, io)
            (x0, y0, _), (x1, y1, _) = io.path[0], io.path[-1]
            measured = math.hypot(q16_to_float(res.end.x - res.start.x), q16_to_float(res.end.y - res.start.y))
            runs.append({"run": k + 1, "error_mm": math.hypot(x1 - x0, y1 - y0), "camera_error_mm": measured,
                         "fitness": q16_to_float(res.f_new), "path": [list(p) for p in io.path]})
        errors = [r["error_mm"] for r in runs]
        fit = {s.name: q16_to_float(agent.fitness_of(j)) for j, s in enumerate(robot.skills)}
        write_json(out / "results.json", {"skill": name, "seed": args.seed, "minutes": args.minutes,
                                          "mean_error_mm": float(np.mean(errors)), "fitness_after_development": fit,
                                          "runs": runs})
        fig, ax = plt.subplots(figsize=(6, 6))
        for k, r in enumerate(runs):
            xy = _projected(r["path"])
            ax.plot(xy[:, 0], xy[:, 1], lw=1, alpha=0.8, label="path of one square (true pose)" if k == 0 else None)
            ax.plot(xy[-1, 0], xy[-1, 1], "x", color="k", ms=5, label="where a square ended" if k == 0 else None)
        ax.plot(0, 0, "o", color="red", ms=8, zorder=5, label="start (every square, overlaid)")
        ax.legend(loc="best", fontsize=8)
        ax.set_aspect("equal")
        ax.set_xlabel("x [mm] (first segment horizontal)")
        ax.set_ylabel("y [mm]")
        ax.set_title(f"{name}: {args.runs} squares, mean endpoint error {np.mean(errors):.1f} mm")
        ax.grid(alpha=0.3)
        save_figure(fig, out / "square.png")
        md = markdown_table(["run", "endpoint error [mm]", "camera's reading [mm]", "fitness"],
                            [[str(r["run"]), f"{r['error_mm']:.2f}", f"{r['camera_error_mm']:.2f}",
                              f"{r['fitness']:.3f}"] for r in runs])
        text = (f"# Square accuracy (Sec. V-C)\n\n`tinydsm square --seed {args.seed} --minutes {args.minutes:g} "
                f"--runs {args.runs}{body_flags(args)}" + (f" --skill {name}" if args.skill is not None else "") + "`\n\n"
                f"Mean cumulative endpoint error: **{np.mean(errors):.2f} mm** (paper: about 7.5 mm)\n\n"
                f"{md}\n\n![squares](square.png)\n")
        write_text(out / "summary.md", text)
    print(md)  # once the files are in --out: a reader gone (`| head`) cannot take them away
    print(f"mean cumulative endpoint error {np.mean(errors):.2f} mm over {args.runs} squares (paper: ~7.5 mm)")
    print(f"wrote {args.out}/summary.md, results.json, square.png")
    return 0
