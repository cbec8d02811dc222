"""How a command stops on Ctrl-C or SIGTERM: the same way, once.

The CLI runs every command inside ``stop_signals``: Ctrl-C raises KeyboardInterrupt
and SIGTERM ``Terminated`` (a KeyboardInterrupt), so every clean-up written for
Ctrl-C (staged files removed, worker processes terminated and joined:
commands/common.py) runs for both. From the first of either on, both are ignored:
the process only cleans up and exits, and a second signal can neither split the
clean-up nor kill the process after its line. Standard library only, so that
``python -m tinydsm`` installs it before importing anything heavy.
"""

from __future__ import annotations

import signal
import sys
from contextlib import contextmanager
from typing import Iterator

__all__ = ["INTERRUPTED", "TERMINATED", "STOPS", "Terminated", "stop_signals", "stops_ignored", "ignore_stops",
           "settle", "report_stop"]

#: Exit status of a command stopped by Ctrl-C (128 + SIGINT), as shells report it.
INTERRUPTED = 130
#: Exit status of a command stopped by SIGTERM (128 + SIGTERM).
TERMINATED = 143


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread as Ctrl-C raises KeyboardInterrupt: every clean-up
    written for Ctrl-C (staged files, worker processes) runs for it too."""


#: The signals that stop a command: Ctrl-C and SIGTERM (`kill`, a service manager, a CI timeout).
STOPS = (signal.SIGINT, signal.SIGTERM)


#: Set by the first stop signal: from then on the handlers are never restored.
_signalled = False


def ignore_stops() -> None:
    """From the first stop signal on, the process only cleans up and exits: further ones are ignored."""
    try:
        for sig in STOPS:
            signal.signal(sig, signal.SIG_IGN)
    except ValueError:  # not the main thread: nothing to protect
        pass


def settle() -> None:
    """The command has completed: both signals are ignored for good, so that one arriving
    during interpreter shutdown cannot turn its exit status into a signal's."""
    global _signalled
    _signalled = True
    ignore_stops()


def _stop(signum: int, _frame: object) -> None:
    global _signalled
    _signalled = True
    ignore_stops()
    raise Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


@contextmanager
def stop_signals() -> Iterator[None]:
    """For the duration, Ctrl-C raises KeyboardInterrupt and SIGTERM Terminated, once: the
    first of either ignores both from then on (main thread only; elsewhere a no-op). A signal
    the process was started ignoring stays ignored, as Python itself leaves SIGINT then.

    The old handlers come back only when no signal came: a process that was stopped
    exits ignoring them, so a second Ctrl-C during interpreter shutdown cannot kill it
    with a traceback or a signal status. (A KeyboardInterrupt raised by code, as a
    test does, restores them.)
    """
    try:  # a signal ignored from the start (`nohup`, a shell's background job) stays ignored
        old = {sig: signal.signal(sig, _stop) for sig in STOPS if signal.getsignal(sig) is not signal.SIG_IGN}
    except ValueError:
        yield
        return
    try:
        yield
    except KeyboardInterrupt:
        ignore_stops()
        raise
    finally:
        if not _signalled:
            for sig, handler in old.items():
                signal.signal(sig, handler)


@contextmanager
def stops_ignored() -> Iterator[None]:
    """Ignore Ctrl-C and SIGTERM for the duration (main thread only), then restore the handlers:
    work that must not be split (moving staged files into place) completes."""
    try:
        old = {sig: signal.signal(sig, signal.SIG_IGN) for sig in STOPS}
    except ValueError:
        yield
        return
    try:
        yield
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)


def report_stop(exc: KeyboardInterrupt, command: str) -> int:
    """The one line of a stopped command, on stderr; returns its exit status."""
    word, code = ("terminated", TERMINATED) if isinstance(exc, Terminated) else ("interrupted", INTERRUPTED)
    print(f"{command}: {word}; nothing written", file=sys.stderr)
    return code
