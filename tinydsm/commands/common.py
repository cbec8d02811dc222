"""Arguments and helpers shared by the subcommands."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, Iterable

from tqdm import tqdm

from ..config import LEARNER_KINDS, RobotConfig, load_robot
from ..errors import UsageError
from ..metrics import HEALTH_SCOPES

__all__ = ["add_config", "add_out", "add_seed", "add_seeds", "add_minutes", "add_learner", "add_workers",
           "add_health", "health_from", "seed_range", "seeds_flag", "check_counts", "robot_from", "progress",
           "positive", "write_json", "write_jsonl", "prepare_out", "markdown_table", "fmt_min"]


def add_config(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="F", help="robot config TOML (default: the built-in millirobot)")


def add_out(p: argparse.ArgumentParser, default: str) -> None:
    p.add_argument("--out", metavar="DIR", default=default, help=f"results folder (default: {default})")


def add_seed(p: argparse.ArgumentParser, default: int = 1) -> None:
    p.add_argument("--seed", type=int, default=default, metavar="N", help=f"random seed (default: {default})")


def add_minutes(p: argparse.ArgumentParser, default: float = 15.0) -> None:
    p.add_argument("--minutes", type=float, default=default, metavar="M",
                   help=f"simulated minutes per run (default: {default:g})")


def add_learner(p: argparse.ArgumentParser) -> None:
    p.add_argument("--learner", metavar="sa|q|random",
                   help="the learner of every learnable skill (default: the config's)")


def add_health(p: argparse.ArgumentParser) -> None:
    p.add_argument("--health", metavar="kg|pool",
                   help="skills the neglect and entropy metrics range over: every skill of the KG from "
                        "the start (default), or the current pool for neglect and the skills "
                        "discovered so far for entropy (docs/paper-notes.md)")


def health_from(args: argparse.Namespace) -> str | None:
    """The --health scope, refused unless it is one of HEALTH_SCOPES; None when not given."""
    if args.health is not None and args.health not in HEALTH_SCOPES:
        raise UsageError("--health", args.health, f"unknown scope; choose one of {', '.join(HEALTH_SCOPES)}")
    return args.health


def positive(name: str, value: float | int) -> None:
    if not value > 0:
        raise UsageError(name, value, "must be positive")


def robot_from(args: argparse.Namespace) -> RobotConfig:
    """The robot of --config (and --learner), refused here if its plan exceeds its budget."""
    from ..agent import memory_map

    robot = load_robot(args.config)
    memory_map(robot)
    learner = getattr(args, "learner", None)
    if learner is not None:
        if learner not in LEARNER_KINDS:
            raise UsageError("--learner", learner, f"unknown learner; choose one of {', '.join(LEARNER_KINDS)}")
        robot = robot.with_learner(learner)
    return robot


def progress(total: float, desc: str, unit: str = "min") -> tqdm:
    """A progress bar on a terminal, silent otherwise (CI logs, tests)."""
    return tqdm(total=total, desc=desc, unit=unit, disable=not sys.stderr.isatty(), leave=False,
                bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} {unit} [{elapsed}<{remaining}]")


def prepare_out(path: str) -> Path:
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise UsageError("--out", path, "exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    return out


def write_json(path: Path, data: Any) -> None:
    path.write_text(json.dumps(data, indent=2) + "\n")


def write_jsonl(path: Path, rows: Iterable[dict]) -> None:
    with path.open("w") as fh:
        for r in rows:
            fh.write(json.dumps(r, separators=(",", ":")) + "\n")


def add_seeds(p: argparse.ArgumentParser, default: int = 10) -> None:
    p.add_argument("--seeds", type=int, default=default, metavar="N",
                   help=f"runs per group (default: {default})")
    p.add_argument("--first-seed", type=int, default=1, metavar="S",
                   help="seeds S..S+N-1, to repeat an experiment on fresh seeds (default: 1)")


def seed_range(args: argparse.Namespace) -> range:
    return range(args.first_seed, args.first_seed + args.seeds)


def seeds_flag(args: argparse.Namespace) -> str:
    """The --seeds (and --first-seed) part of a command line, for the summaries."""
    first = "" if args.first_seed == 1 else f" --first-seed {args.first_seed}"
    return f"--seeds {args.seeds}{first}"


def add_workers(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=int, metavar="N", help="worker processes (default: one per core)")


def check_counts(args: argparse.Namespace) -> None:
    """--seeds, --first-seed, --runs, --minutes and --workers must be positive where given."""
    for name in ("seeds", "first_seed", "runs", "minutes", "workers"):
        v = getattr(args, name, None)
        if v is not None:
            positive(f"--{name.replace('_', '-')}", v)
    first = getattr(args, "first_seed", None)
    if first is not None and first + args.seeds > 2**64:
        raise UsageError("--first-seed", first, f"the last seed, {first + args.seeds - 1}, must be below 2**64")


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def fmt_min(v: float | None) -> str:
    return "—" if v is None else f"{v:.2f}"
