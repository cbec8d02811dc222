"""``tinydsm scale``: a robot config with N skills of one kind, to run what the budget claims.

It writes the base config (default: the built-in millirobot) with copies of a
template skill (default ML, the linear move on the shared AML) appended, so
that it holds ``--skills`` instances of it, and a ``[persist]`` table whose flash store
holds two snapshots of its image when the base's does not (plan.scale.with_store). The
result is validated before it is written (at most the loader's MAX_CONFIG_BYTES, so it can
be read back), and written whole or not at all, with the user's umask.
"""

from __future__ import annotations

import argparse
import os
import stat
import sys
from importlib import resources
from pathlib import Path

from tinydsm.config.files import os_reason, read_input, write_whole
from tinydsm.config.tables import MAX_CONFIG_BYTES
from tinydsm.config.robot import load_robot, parse_robot
from tinydsm.model.errors import BudgetError, ConfigError, UsageError
from tinydsm.model.agent import memory_map
from tinydsm.plan.report import budget_report
from tinydsm.plan.scale import scaled_toml, with_store

__all__ = ["add_arguments", "run"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--skills", type=int, required=True, metavar="N",
                   help="instances of the template skill in the output (the template and N-1 copies)")
    p.add_argument("--template", metavar="NAME", default="ML", help="the skill to copy: an atomic, move, sequence or written skill (default: ML)")
    p.add_argument("--config", metavar="F", help="base robot config TOML (default: the built-in millirobot)")
    p.add_argument("-o", "--out", metavar="FILE", required=True, help="the robot config to write")


def _check_out(path: str) -> Path:
    """``-o``: a file name whose folder exists; refused naming -o before anything is built."""
    if not path:
        raise UsageError("-o", path, "must name a file")
    out = Path(path)
    for p, words in ((out, None), (out.parent, "its folder")):
        try:
            st = os.stat(p)
        except FileNotFoundError:
            if words is None:
                continue
            raise UsageError("-o", path, f"{words} {p} does not exist") from None
        except OSError as exc:  # a component over 255 bytes, a folder the user cannot search
            raise UsageError("-o", path, f"cannot be written ({os_reason(exc, path)})") from None
        if words is None and stat.S_ISDIR(st.st_mode):
            raise UsageError("-o", path, "is a folder; it must name a file")
        if words is not None and not stat.S_ISDIR(st.st_mode):
            raise UsageError("-o", path, f"{words} {p} is not a folder")
    return out


def run(args: argparse.Namespace) -> int:
    import tomllib

    out = _check_out(args.out)
    robot = load_robot(args.config)
    if args.template not in {s.name for s in robot.skills}:
        raise UsageError("--template", args.template,
                         f"no such skill (known: {', '.join(s.name for s in robot.skills)})")
    base = (read_input("--config", args.config, MAX_CONFIG_BYTES, "a robot config", ConfigError).decode()
            if args.config else resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text())
    text = scaled_toml(base, robot, args.template, args.skills)
    doc = tomllib.loads(text)
    scaled = parse_robot(doc)  # refuse before writing anything
    try:  # a store for two snapshots of its image; a robot over its budget is written as it is
        text = with_store(text, scaled, budget_report(memory_map(scaled)).total_bytes, own="persist" in doc)
    except BudgetError:
        pass
    write_whole("-o", args.out, text.encode("utf-8"))  # whole or not at all, with the umask's mode
    print(f"{out}: {len(scaled.skills):,} skills, {args.skills:,} of them like {args.template}",
          file=sys.stderr)
    return 0
