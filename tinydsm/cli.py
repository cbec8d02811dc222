"""The ``tinydsm`` command line: one entry point, one subcommand per experiment.

Each subcommand lives in ``tinydsm.commands.<name>`` with ``add_arguments`` and
``run``. User errors (``TinyDsmError``) become one line on stderr and exit 2.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from .errors import TinyDsmError

__all__ = ["main", "COMMANDS"]

#: subcommand -> one-line help; the module is tinydsm.commands.<subcommand>
COMMANDS = {
    "run": "one development run of a robot: trace, plot and summary",
    "budget": "the RAM budget report of a robot config, per module",
    "learners": "SA vs Q-learning vs random under the same IM (Sec. V-E-1)",
    "sweep": "the six IM configurations of Table im_configs over seeds",
    "adapt": "the load-change experiment of Sec. V-B",
    "square": "accuracy of the MOVE SQUARE skill after development (Sec. V-C)",
    "envelope": "does development complete on less kind hardware: world parameters over seeds",
    "scale": "a robot config with N skills of one kind, to run what the budget claims",
}


class _Parser(argparse.ArgumentParser):
    """argparse that exits 2 with one line, as every other user error does."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="tinydsm", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, help_ in COMMANDS.items():
        module = importlib.import_module(f"tinydsm.commands.{name}")
        p = sub.add_parser(name, help=help_, description=help_)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        return int(args._run(args))
    except TinyDsmError as exc:
        print(f"tinydsm {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader went away (`tinydsm run | head`): stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
