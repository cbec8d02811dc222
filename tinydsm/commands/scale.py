"""``tinydsm scale``: a robot config with N skills of one kind, to run what the budget claims.

It writes the base config (default: the built-in millirobot) with copies of a
template skill (default ML, the linear move on the shared AML) appended, so
that it holds ``--skills`` instances of it. The result is validated before it
is written, and written whole or not at all.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from importlib import resources
from pathlib import Path

from ..config import load_robot, parse_robot
from ..errors import UsageError
from ..scale import scaled_toml

__all__ = ["add_arguments", "run"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--skills", type=int, required=True, metavar="N",
                   help="instances of the template skill in the output (the template and N-1 copies)")
    p.add_argument("--template", metavar="NAME", default="ML", help="the skill to copy (default: ML)")
    p.add_argument("--config", metavar="F", help="base robot config TOML (default: the built-in millirobot)")
    p.add_argument("-o", "--out", metavar="FILE", required=True, help="the robot config to write")


def run(args: argparse.Namespace) -> int:
    import tomllib

    robot = load_robot(args.config)
    if args.template not in {s.name for s in robot.skills}:
        raise UsageError("--template", args.template,
                         f"no such skill (known: {', '.join(s.name for s in robot.skills)})")
    base = (Path(args.config).read_text(encoding="utf-8") if args.config else
            resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text())
    text = scaled_toml(base, robot, args.template, args.skills)
    scaled = parse_robot(tomllib.loads(text))  # refuse before writing anything
    out = Path(args.out)
    if not args.out or out.is_dir():
        raise UsageError("-o", args.out, "must name a file")
    try:
        fd, tmp = tempfile.mkstemp(dir=out.parent if str(out.parent) else ".", prefix=".scale-")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, out)
    except OSError as exc:
        raise UsageError("-o", args.out, exc.strerror or "cannot be written") from None
    print(f"{out}: {len(scaled.skills):,} skills, {args.skills:,} of them like {args.template}",
          file=sys.stderr)
    return 0
