"""The ``tinydsm`` command line: one entry point, one subcommand per experiment.

Each subcommand lives in ``tinydsm.cli.commands.<name>`` with ``add_arguments`` and
``run``. User errors (``TinyDsmError``) become one line on stderr and exit 2;
Ctrl-C becomes one line and exit 130, SIGTERM one line and exit 143, with nothing
written (commands/common.py); output that finds no room (a full disk) one line and exit 2,
and so does a closed stdout, before any work.
"""

from __future__ import annotations

import argparse
import codecs
import errno
import functools
import importlib
import os
import re
import sys
from typing import Iterable

from tinydsm.model.errors import TinyDsmError

from .commands.stops import report_stop, stop_signals

__all__ = ["main", "COMMANDS"]

#: subcommand -> one-line help; the module is tinydsm.cli.commands.<subcommand>
COMMANDS = {
    "run": "one development run of a robot: trace, plot and summary",
    "budget": "the RAM budget report of a robot config, per module",
    "learners": "SA vs Q-learning vs random under the same IM (Sec. V-E-1)",
    "sweep": "the paper's six IM configurations (its Table III, Sec. V-E-2) over seeds",
    "adapt": "the load-change experiment of Sec. V-B",
    "square": "accuracy of the MOVE SQUARE skill after development (Sec. V-C)",
    "envelope": "does development complete on less kind hardware: world parameters over seeds",
    "scale": "a robot config with N skills of one kind, to run what the budget claims",
    "verify": "the Python and C++ agents in lockstep: images compared after every step",
    "generate": "a Pico SDK 2.x firmware project of a robot config: HAL, pose link, DSM loop",
    "hil": "the generated firmware in an emulated RP2040, closed loop with the world, compared with the model",
    "link": "the host end of a real robot's pose link: poses to the firmware, its development back "
            "(link calibrate: the camera)",
}


#: What ``tinydsm --help`` says first (plain text: the module docstring is RST).
DESCRIPTION = ("tinydsm models, budgets and checks the firmware of a tiny developmental robot: "
               "one subcommand per experiment.")
#: Every command's help ends with what it does with bad input and with Ctrl-C.
EPILOG = ("A bad config or argument is refused with one line naming the key, exit status 2. "
          "Ctrl-C stops the command with one line, exit status 130 (SIGTERM: 143, the same way)")
EPILOG_OUT = (", and writes nothing: the --out folder is left as it was (results are staged and "
              "moved into it only when the command completes).")
#: The same for a command whose --out is one file (``tinydsm scale -o FILE``).
EPILOG_FILE = (", and writes nothing: the -o file is left as it was (it is written under a temporary name "
               "and renamed into place only when the command completes).")


#: A negative number or a comma-separated list of numbers whose first is negative (-5, -.5, -1e3, -5,0,0).
_NEGATIVE_NUMBERS = re.compile(r"^-\d*\.?\d+(e[-+]?\d+)?(,[-+]?\d*\.?\d+(e[-+]?\d+)?)*$", re.IGNORECASE)
#: Where _Subcommands keeps the words that name no subcommand, until _Parser.parse_known_args returns them.
_STRAY = "stray_words"
#: A command's output option as its usage shows it, with its metavar: ``[--out DIR]``, ``-o FILE``.
_OUT_USAGE = re.compile(r"(?<![\w-])(?:-o|--out) ([A-Z]+)")

# argparse (3.11, the floor) has no public API for three things below, which use its private
# names, here only: the class of add_subparsers' action (_SubParsersAction), subclassed by
# _Subcommands; the check of a subcommand's word against the choices (_check_value), which
# _Subcommands makes itself; and the pattern of a negative number (_negative_number_matcher).


class _Subcommands(argparse._SubParsersAction):
    """A command's own subcommands (``link calibrate``). A word that names none of them is an
    unrecognized argument, as it is to a command that has none (``run sa``); argparse would
    report "argument calibrate: invalid choice: 'sa'", blaming calibrate for a stray word or for
    the value of an unknown option before it (``link --learner sa``: unrecognized arguments:
    --learner sa). The top level keeps argparse's own, which lists the commands."""

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        if values[0] in self.choices:
            super().__call__(parser, namespace, values, option_string)
        else:  # kept for the command's parse_known_args to return after its own unrecognized words
            vars(namespace).setdefault(_STRAY, []).extend(values)


class _Parser(argparse.ArgumentParser):
    """argparse that exits 2 with one line, as every other user error does, and takes an option
    by its whole name only: with abbreviations, ``verify --seed 3`` would be ``--seeds 3`` (three
    seeds, not seed 3) and ``learners --seed 2`` two seeds, silently."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)
        # what argparse takes for a negative number, not an option: also a list of numbers that starts
        # with one (--world-marker-at -5,0,0, refused as "expected one argument" otherwise) and 1e-3's form
        self._negative_number_matcher = _NEGATIVE_NUMBERS

    def parse_known_args(self, args=None, namespace=None):
        """argparse's, with the words _Subcommands kept as unrecognized ones (parse_args refuses them)."""
        namespace, extras = super().parse_known_args(args, namespace)
        return namespace, [*extras, *vars(namespace).pop(_STRAY, [])]

    def _check_value(self, action, value) -> None:
        if not isinstance(action, _Subcommands):  # it tells a stray word from a subcommand itself
            super()._check_value(action, value)

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


class _CommandParser(_Parser):
    """A command's parser: a command's own subcommands (``link calibrate``) are _Subcommands."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.register("action", "parsers", _Subcommands)  # what add_subparsers makes


def build_parser(commands: Iterable[str] | None = None) -> argparse.ArgumentParser:
    """The parser; only the subcommands in ``commands`` (default: all) get their arguments.

    Each of those imports its module, and a module imports what its command uses (numpy,
    pymunk, matplotlib): ``tinydsm --help`` imports none of them, ``tinydsm budget`` only its own.
    """
    wanted = set(COMMANDS if commands is None else commands)
    parser = _Parser(prog="tinydsm", description=DESCRIPTION)
    # argparse's own action: a mistyped command is an "invalid choice", and the commands are listed
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_CommandParser)
    for name, help_ in COMMANDS.items():
        p = sub.add_parser(name, help=help_, description=help_)
        if name not in wanted:
            continue
        module = importlib.import_module(f"tinydsm.cli.commands.{name}")
        module.add_arguments(p)
        out = _OUT_USAGE.search(p.format_usage())  # no command writes more than one output
        p.epilog = EPILOG + ("." if out is None else EPILOG_FILE if out.group(1) == "FILE" else EPILOG_OUT)
        p.set_defaults(_run=module.run, _parser=p)
    return parser


@functools.lru_cache(maxsize=32)  # keyed by a word of argv, which may be anything
def _parser_of(command: str | None) -> argparse.ArgumentParser:
    """The parser ``main`` uses for ``tinydsm COMMAND``, built once per process: parsing leaves
    it as it was, and building one takes argparse a few milliseconds, which a process that
    runs many commands (the tests) pays on every one."""
    return build_parser([] if command is None else [command])


def command_name(argv: list[str] | None = None) -> str:
    """``tinydsm NAME`` for the subcommand of ``argv`` (default: sys.argv), before it is parsed."""
    words = sys.argv[1:] if argv is None else argv
    return f"tinydsm {words[0]}" if words and words[0] in COMMANDS else "tinydsm"


def main(argv: list[str] | None = None) -> int:
    command = command_name(argv)  # before the parser is built (it imports every command)
    if not _standard_streams():  # `tinydsm budget >&-`: what it prints has nowhere to go
        print(f"{command}: error: cannot write its output (standard output is closed)", file=sys.stderr)
        return 2
    try:
        with stop_signals():  # SIGTERM stops a command as Ctrl-C does; a second one is ignored
            argv = sys.argv[1:] if argv is None else argv
            # the top level has no option but --help, so the first word that is none names the command
            parser = _parser_of(next((w for w in argv if not w.startswith("-")), None))
            args, extra = parser.parse_known_args(argv)
            if extra:  # named by the command they were given to, not by the top level
                getattr(args, "_parser", parser).error(f"unrecognized arguments: {' '.join(extra)}")
            if args.command is None:
                parser.print_help()
                return 2
            command = f"tinydsm {args.command}"
            code = int(args._run(args))
            sys.stdout.flush()  # here, where output that finds no room is refused, not at the interpreter's exit
            return code
    except TinyDsmError as exc:
        print(f"{command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM: workers terminated, staged files removed
        return report_stop(exc, command)
    except BrokenPipeError:  # the reader went away (`tinydsm run | head`): stop quietly
        _drop_stdout()
        return 1
    except OSError as exc:
        if exc.errno not in _NO_ROOM:  # any other failure is a defect: shown as one
            raise
        # the output's disk is full (`tinydsm budget --json > report.json`): one line, as a refusal
        print(f"{command}: error: cannot write its output ({os.strerror(exc.errno)})", file=sys.stderr)
        _drop_stdout()
        return 2


def _standard_streams() -> bool:
    """Give each standard stream the caller closed (``>&-``, ``2>&-``) /dev/null, so that the
    next file opened cannot take its descriptor: a result file that a child process (the
    compiler, node) or a C library would then write its output into. A closed stderr swallows
    the messages (the exit status still tells); returns False when stdout was closed. A stdout
    whose encoding is not UTF-8 escapes what it cannot encode, rather than fail after the work."""
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            os.open(os.devnull, os.O_RDWR)  # the lowest free descriptor: this one
    if sys.stderr is None:  # Python found fd 2 closed at its start
        sys.stderr = open(os.devnull, "w")
    if sys.stdout is None:
        return False
    if _encodes_all(sys.stdout) is False:  # an ASCII or Latin-1 locale: a table's "—" as \u2014
        sys.stdout.reconfigure(errors="backslashreplace")
    return True


def _encodes_all(stream) -> bool | None:
    """Whether ``stream`` encodes every character (UTF-8); None for a stream that cannot say or
    be reconfigured (a StringIO a caller redirected stdout to)."""
    encoding = getattr(stream, "encoding", None)
    if not encoding or not hasattr(stream, "reconfigure"):
        return None
    try:
        return codecs.lookup(encoding).name in ("utf-8", "utf-16", "utf-32")
    except LookupError:
        return None


#: The errors of a write that found no room: a full disk or device, a quota, a file size limit.
_NO_ROOM = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EFBIG})


def _drop_stdout() -> None:
    """Point stdout at /dev/null, so the interpreter's last flush of what it still buffers cannot fail again."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
