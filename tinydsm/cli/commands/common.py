"""Arguments and helpers shared by the subcommands.

Two mechanisms every command that writes results uses, defined here once:

- ``output_folder``: the files are staged in a hidden folder beside ``--out`` and
  moved into it only when the command completes, so a refused input, an error or
  an interrupt (Ctrl-C, SIGTERM) leaves ``--out`` exactly as it was: nothing is written.
  Each command declares the files it may write, so that a folder in the place of one is
  refused before any work, and records what it wrote in ``--out`` (``RESULTS_MANIFEST``),
  so that its next run removes the files it no longer writes, and only those.
- ``run_all``: the runs of an experiment across worker processes that ignore
  SIGINT; on Ctrl-C or SIGTERM the parent terminates and joins them, so none is
  orphaned and a second signal cannot deadlock them. With ``--scheduler`` the runs
  go to a Dask cluster through the same executor interface, and a stop cancels them
  there (docs/cluster.md).

Both hold for SIGTERM as for Ctrl-C: the CLI raises it as ``Terminated``, a
KeyboardInterrupt (commands/stops.py), and exits 130 or 143 with one line.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import fcntl
import hashlib
import json
import math
import multiprocessing
import os
import shutil
import signal
import socket
import stat
import sys
import tempfile
import threading
from concurrent.futures import Executor, Future
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Sequence

from tqdm import tqdm

from tinydsm.config.files import NAME_MAX, os_reason, read_input
from tinydsm.config.experiment import DEFAULT_MINUTES, DEFAULT_SEED, MAX_MINUTES, check_minutes, check_steps
from tinydsm.config.robot import load_robot
from tinydsm.config.experiment import HEALTH_SCOPES
from tinydsm.model.errors import ConfigError, UsageError
from tinydsm.model.params import RobotConfig

from .stops import INTERRUPTED, STOPS as _STOPS, TERMINATED, Terminated, stop_signals
from .stops import ignore_stops as _ignore_stops, stops_ignored as _stops_ignored

__all__ = ["add_agent", "agent_from", "add_config", "body_flags", "add_out", "add_seed", "add_seeds", "add_minutes", "add_learner", "add_workers",
           "add_scheduler",
           "add_health", "health_from", "seed_range", "seeds_flag", "check_counts", "robot_from", "progress", "bar_format",
           "positive", "strict", "write_json", "write_jsonl", "write_text", "output_folder", "run_all", "markdown_table", "fmt_min", "minutes_text",
           "check_out", "lock_folder", "moving_into", "RESULTS_MANIFEST", "read_input", "read_image", "check_steps", "stop_signals", "Terminated",
           "INTERRUPTED", "TERMINATED", "MAX_RUNS", "MAX_WORKERS", "SEED_LIMIT"]

#: The environment variable that stands for --scheduler when it is not given.
SCHEDULER_ENV = "TINYDSM_SCHEDULER"
#: Seconds --scheduler waits for its scheduler to answer: a wrong address fails fast.
CONNECT_TIMEOUT_S = 5
#: Times the cluster reruns a job whose task failed; a job on a worker that was lost is
#: rescheduled by the scheduler itself (up to its ``allowed-failures``). Jobs are pure
#: functions of their seed, so a rerun gives the same record.
CLUSTER_RETRIES = 2

#: Upper bounds of the count arguments: far beyond any experiment, short of a hang.
MAX_RUNS = 100_000
MAX_WORKERS = 256
SEED_LIMIT = 1 << 64  #: seeds are uint64


def add_config(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="F", help="robot config TOML (default: the built-in millirobot)")


def add_out(p: argparse.ArgumentParser, default: str) -> None:
    p.add_argument("--out", metavar="DIR", default=default, help=f"results folder (default: {default})")


def add_seed(p: argparse.ArgumentParser, default: int = DEFAULT_SEED) -> None:
    p.add_argument("--seed", type=int, default=default, metavar="N",
                   help=f"random seed, 0 to 2**64 - 1 (default: {default})")


def add_minutes(p: argparse.ArgumentParser, default: float = DEFAULT_MINUTES) -> None:
    p.add_argument("--minutes", type=float, default=default, metavar="M",
                   help=f"simulated minutes per run, at most {MAX_MINUTES:g} (default: {default:g})")


def add_learner(p: argparse.ArgumentParser) -> None:
    p.add_argument("--learner", metavar="sa|q|random",
                   help="the learner of every learnable skill (default: the config's)")


def add_agent(p: argparse.ArgumentParser) -> None:
    p.add_argument("--agent", metavar="python|native", default="python",
                   help="the agent that drives the world: the Python model (default) or the C++ "
                        "runtime built for the config (compiled on first use, then cached)")


def agent_from(args: argparse.Namespace, robots: Sequence[RobotConfig] = ()) -> str:
    """The --agent, refused unless it is one of tinydsm.toolchain.native.AGENTS; builds the native runtime
    of each of ``robots`` up front, so that workers find it in the cache."""
    from tinydsm.toolchain.native import AGENTS

    if args.agent not in AGENTS:
        raise UsageError("--agent", args.agent, f"unknown agent; choose one of {', '.join(AGENTS)}")
    if args.agent == "native":
        from tinydsm.toolchain.native_build import build, build_errors

        for robot in robots:
            with build_errors():  # a missing compiler or a failed build: one line
                build(robot)
    return args.agent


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
    if value != value:  # NaN
        raise UsageError(name, value, "must be a number")
    if not value > 0:
        raise UsageError(name, value, "must be positive")


#: The highest --rate: a camera's, far above any; the link's baud may carry fewer (check_frame_rate).
MAX_RATE_HZ = 500


def check_frame_rate(rate: int, baud: int) -> None:
    """--rate of the HIL's camera (tinydsm hil, and tinydsm link on an emulated board) within
    [1, 500] frames/s and no faster than the config's link carries whole frames (10 bits a
    byte), as the camera sends none before the previous one's bytes are out."""
    from tinydsm.hil.lockstep import byte_ns
    from tinydsm.protocol.frame import FRAME_BYTES

    frame_ns = FRAME_BYTES * byte_ns(baud)
    top = min(MAX_RATE_HZ, 1_000_000_000 // frame_ns)
    if not 1 <= rate <= top:
        raise UsageError("--rate", rate, f"must be in [1, {top}] frames/s (a {FRAME_BYTES}-byte frame takes "
                                         f"{frame_ns / 1e6:.2f} ms at the config's {baud:,} baud)")


def robot_from(args: argparse.Namespace, *, develops: bool = False, moves: str | None = None) -> RobotConfig:
    """The robot of --config (and --learner), refused here if its plan exceeds its budget.

    ``develops``: the command compares or measures development, so a robot whose
    skill pool is empty from the start (no motors, say) is refused, naming --config.
    ``moves``: the command measures what the motion world does, so a body that develops no
    skill driving a motor (the LED robot) is refused, naming --config, with these words why.
    """
    from tinydsm.model.agent import memory_map
    from tinydsm.experiments.development import develops_motion, has_masterable_skills

    robot = load_robot(args.config)
    learner = getattr(args, "learner", None)
    if learner is not None:
        try:
            robot = robot.with_learner(learner)
        except ConfigError as exc:  # an unknown learner: named as the option it came from
            raise UsageError("--learner", learner, exc.problem) from None
    memory_map(robot)  # the plan of the learner that will run
    if develops and not has_masterable_skills(robot):
        raise ConfigError("--config", args.config or "built-in",
                          f"robot {robot.name} has no masterable skills (its body lacks what every skill "
                          "needs, so its skill pool is empty): there is no development to measure")
    if moves is not None and not develops_motion(robot):
        raise ConfigError("--config", args.config or "built-in",
                          f"robot {robot.name} develops no skill that drives a motor: {moves}")
    return robot


def read_image(path: str, robot: RobotConfig) -> bytes:
    """The saved SRAM image of ``--resume path`` for ``robot``: a regular file of at most the
    config's image size, read through ``read_input`` (a larger file is refused unread).
    Its content is the agent's to check (``Agent.from_image``). Raises UsageError."""
    from tinydsm.model.agent import memory_map

    size = len(memory_map(robot).sram)
    return read_input("--resume", path, size, "a saved image",
                      too_large=f"is larger than this config's {size:,}-byte image; not an image of it")


def bar_format(unit: str) -> str:
    """A progress bar's tqdm format: simulated minutes counted to a tenth, runs and views whole."""
    counts = "{n:.1f}/{total:.1f}" if unit == "min" else "{n:.0f}/{total:.0f}"
    return "{l_bar}{bar}| " + counts + " {unit} [{elapsed}<{remaining}]"


def progress(total: float, desc: str, unit: str = "min") -> tqdm:
    """A progress bar on a terminal, silent otherwise (CI logs, tests)."""
    return tqdm(total=total, desc=desc, unit=unit, disable=not sys.stderr.isatty(), leave=False,
                bar_format=bar_format(unit))


def check_out(path: str, key: str = "--out", files: Sequence[str] = ()) -> Path:
    """``path`` as an output folder, checked before any work: it must not be empty or name
    a file, and no component may be unusable (too long, unreadable). When it exists, none of
    ``files`` (the names the command may write) may be a folder there, and its manifest
    must be readable. Returns the nearest existing folder, where the staging folder goes.
    Raises UsageError naming ``key``."""
    if not path:
        raise UsageError(key, path, "must name a folder")
    out = Path(path).absolute()
    longest = max(len(os.fsencode(part)) for part in out.parts)  # the folders still to make, too
    if longest > NAME_MAX:
        raise UsageError(key, path, f"cannot be used (a path component is {longest} bytes; "
                                    f"at most {NAME_MAX})")
    anchor = out
    while True:  # the nearest existing ancestor; a missing one (or a file in the way) is skipped
        try:
            st = os.stat(anchor)
            break
        except (FileNotFoundError, NotADirectoryError):
            if os.path.islink(anchor):  # a dangling link: the folders could not be made through it
                raise UsageError(key, path, f"{anchor} is a symbolic link to {os.readlink(anchor)}, "
                                            "which does not exist") from None
            anchor = anchor.parent
        except OSError as exc:  # a path over PATH_MAX, a folder the user cannot search
            raise UsageError(key, path, f"cannot be used ({os_reason(exc, out)})") from None
    if anchor == out and not stat.S_ISDIR(st.st_mode):
        raise UsageError(key, path, "exists and is not a folder")
    if not stat.S_ISDIR(st.st_mode):
        raise UsageError(key, path, f"{anchor} is a file, not a folder")
    if anchor == out and files:
        _check_places(out, path, key, files)
    return anchor


def _check_places(out: Path, path: str, key: str, files: Sequence[str]) -> None:
    """Each of ``files`` and the manifest can be moved into ``out``: no folder stands in the
    place of one, and the manifest, if there is one, can be read. Raises UsageError."""
    for name in (*files, RESULTS_MANIFEST):
        there = out / name
        try:
            mode = os.lstat(there).st_mode
        except FileNotFoundError:
            continue
        except OSError as exc:  # a folder the user cannot search
            raise UsageError(key, path, f"cannot be used ({os_reason(exc, there)})") from None
        if stat.S_ISDIR(mode):
            raise UsageError(key, path, f"{there} is a folder where the file {name} goes")
    _read_manifest(out, path, key)


@contextmanager
def output_folder(path: str, command: str, files: Sequence[str]) -> Iterator[Path]:
    """Yield a staging folder for the files of ``--out path``; move them into ``path`` on success.

    ``files``: every name ``command`` may write (a flat list; it raises RuntimeError, a bug,
    when it stages another). ``path`` is checked up front (``check_out``: a UsageError,
    nothing created): it must not be empty or a file, no folder may stand where one of
    ``files`` goes, and its nearest existing folder must be writable (the staging folder,
    ``.<name>.*.partial``, is made there). On success the staged files replace those of
    the same name, and the files of the command's earlier run that this one did not write
    are removed (``_record``); a file another command or the user wrote is kept. A run that
    completes and writes nothing makes no folder, and removes its earlier run's files all the
    same (``_forget``). On any
    exception, Ctrl-C and SIGTERM included, the staging folder is removed and ``path`` is
    left as it was. The move is all or nothing too (``_install``).
    """
    anchor = check_out(path, files=files)
    out = Path(path)
    lock_at = lock_folder(out)  # found now: the same folder for every command moving into this --out
    name = out.absolute().name[:64] or "out"  # the staging folder's name must fit in 255 bytes too
    try:
        stage = Path(tempfile.mkdtemp(prefix=f".{name}.", suffix=".partial", dir=anchor))
    except OSError as exc:
        raise UsageError("--out", path, f"cannot write in {anchor}: {os_reason(exc)}") from None
    try:
        yield stage
        written = sorted(f.name for f in stage.iterdir())
        if not written:  # the command wrote nothing: make no folder, but take its earlier results away
            with moving_into(lock_at):
                _forget(stage, out, path, command, files)
            return
        undeclared = [n for n in written if n not in files or not (stage / n).is_file()]
        if undeclared:  # the up-front check would have missed a folder in its place
            raise RuntimeError(f"tinydsm {command} wrote {', '.join(undeclared)}, which is not a file it declares")
        with moving_into(lock_at):  # another command completing into the same --out waits for this one
            stale = _record(stage, out, path, command, files, written)  # reads and hashes: still interruptible
            with _stops_ignored():  # the command has completed: a signal now must not split the move
                _install(stage, out, path, stale)
    except KeyboardInterrupt:
        _ignore_stops()
        raise
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def lock_folder(out: Path) -> Path:
    """The folder ``moving_into`` locks for a move into ``out``: its parent, or, when that does
    not exist yet, the nearest existing folder above it. Found when the command starts, so that
    a command that makes the parent meanwhile does not lead the next one to another lock."""
    folder = out.absolute().parent
    while not folder.is_dir():
        folder = folder.parent
    return folder


@contextmanager
def moving_into(folder: Path) -> Iterator[None]:
    """Hold the move into an output folder whose ``lock_folder`` is ``folder`` for this process
    alone: two commands that complete into the same --out at once (a second sweep started
    beside the first, two generates) take turns, so that neither moves its files and its
    manifest in between the other's, nor reads a folder the other is halfway through. An
    exclusive ``flock``, released when the move is done or the process ends; waiting for it
    stays interruptible. A folder that cannot be opened or locked (no read permission, a file
    system without locks) is moved into unlocked, as before."""
    try:
        fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
    except OSError:
        yield
        return
    try:
        with contextlib.suppress(OSError):
            fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock


#: In --out: the files each command wrote there in its last run, one ``command  sha256  name`` a line.
RESULTS_MANIFEST = ".tinydsm-results"
_MANIFEST_HEADER = "tinydsm-results 1"


def _read_manifest(out: Path, path: str, key: str = "--out") -> dict[str, dict[str, str]]:
    """command -> name -> sha256 of the manifest in ``out``; empty when there is none, or when
    it is not one (it is then replaced, and nothing is removed on its word). A manifest that
    cannot be read is refused: its files could not be told from the user's. Raises UsageError."""
    manifest = out / RESULTS_MANIFEST
    try:
        if not stat.S_ISREG(os.lstat(manifest).st_mode):
            return {}
        lines = manifest.read_bytes().decode("utf-8").splitlines()
    except (FileNotFoundError, UnicodeDecodeError):
        return {}
    except OSError as exc:
        raise UsageError(key, path, f"cannot read {manifest} ({os_reason(exc)})") from None
    if not lines or lines[0] != _MANIFEST_HEADER:
        return {}
    entries: dict[str, dict[str, str]] = {}
    for line in lines[1:]:
        command, digest, name = (line.split("  ", 2) + ["", ""])[:3]
        if not command or len(digest) != 64 or name in ("", ".", "..") or "/" in name or "\0" in name:
            return {}
        entries.setdefault(command, {})[name] = digest
    return entries


def _digest(path: Path) -> str | None:
    """The sha256 of the regular file at ``path``; None for anything else or a file that cannot be read."""
    try:
        if not stat.S_ISREG(os.lstat(path).st_mode):
            return None
        with open(path, "rb") as fh:
            return hashlib.file_digest(fh, "sha256").hexdigest()
    except OSError:
        return None


def _record(stage: Path, out: Path, path: str, command: str, files: Sequence[str], written: list[str]) -> list[str]:
    """Stage the new manifest; return the stale files: those of ``command``'s last run in ``out``
    that this one did not write. A file is stale only while it is one of ``files`` and has the
    bytes the manifest recorded: one the user has since replaced or edited is theirs, kept and
    forgotten. The entries of other commands are kept, but for the names this run takes over."""
    old = _read_manifest(out, path) if out.is_dir() else {}
    mine = old.pop(command, {})
    stale = [n for n, d in sorted(mine.items()) if n in files and n not in written and _digest(out / n) == d]
    entries = {c: {n: d for n, d in names.items() if n not in written and os.path.lexists(out / n)}
               for c, names in old.items()}
    if written:
        entries[command] = {n: _digest(stage / n) for n in written}
    lines = [_MANIFEST_HEADER] + [f"{c}  {d}  {n}" for c in sorted(entries) for n, d in sorted(entries[c].items())]
    (stage / RESULTS_MANIFEST).write_text("\n".join(lines) + "\n", encoding="utf-8")
    return stale


def _forget(stage: Path, out: Path, path: str, command: str, files: Sequence[str]) -> None:
    """After a run of ``command`` that completed and wrote nothing: remove the files its earlier
    run left in ``out`` (``_record``'s stale files), so that they are not read as this run's,
    and say so. Nothing else changes; with nothing recorded, not even the manifest."""
    if not out.is_dir() or not _read_manifest(out, path).get(command):
        return
    stale = _record(stage, out, path, command, files, [])
    with _stops_ignored():
        _install(stage, out, path, stale)
    if stale:
        print(f"tinydsm {command}: removed its earlier run's {', '.join(stale)} from {path}", file=sys.stderr)


#: Inside the staging folder: what the move replaced, kept until the move has completed.
_REPLACED = ".replaced"


def _install(stage: Path, out: Path, path: str, stale: Sequence[str] = ()) -> None:
    """Move every staged entry into ``out`` and the ``stale`` files out of it, all or nothing.

    An entry whose place holds another kind (a folder where a file goes, made while the
    command ran) is refused before anything moves. Each replaced or stale entry is moved
    aside into the stage, so that a failure midway moves everything back, and is removed
    with the stage. O(entries).
    """
    names = sorted(f.name for f in stage.iterdir())
    aside = stage / _REPLACED
    moved: list[str] = []
    made: list[Path] = []  # the folders the move made, leaf first: removed again on failure
    try:
        for name in names:
            there = out / name
            if there.is_dir() and not there.is_symlink() and not (stage / name).is_dir():
                raise UsageError("--out", path, f"{there} is a folder where the file {name} goes; nothing written")
        made = [d for d in (out, *out.parents) if not d.exists()]
        out.mkdir(parents=True, exist_ok=True)
        aside.mkdir()
        for name in names:
            if os.path.lexists(out / name):
                os.replace(out / name, aside / name)
            os.replace(stage / name, out / name)
            moved.append(name)
        for name in stale:
            os.replace(out / name, aside / name)
    except OSError as exc:
        undo = [(out / n, stage / n) for n in reversed(moved)]  # the new entries back into the stage,
        undo += [(old, out / old.name) for old in (aside.iterdir() if aside.exists() else ())]  # the old back
        for src, dst in undo:
            with contextlib.suppress(OSError):
                os.replace(src, dst)
        for d in made:
            with contextlib.suppress(OSError):
                d.rmdir()
        raise UsageError("--out", path, f"cannot write: {exc.strerror or exc}; nothing written") from None


def _worker_init() -> None:
    """A worker ignores Ctrl-C (the parent stops it) and dies at once by SIGTERM (the parent's
    ``terminate``), with no handler inherited from the parent. It is forked with both signals
    blocked, so that none can reach it before this."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, _STOPS)


class _PoolExecutor(Executor):
    """A ``concurrent.futures`` executor over ``multiprocessing.Pool``, whose workers
    ignore SIGINT and which can be terminated (ProcessPoolExecutor cannot, in 3.11)."""

    def __init__(self, workers: int) -> None:
        blocked = signal.pthread_sigmask(signal.SIG_BLOCK, _STOPS)  # the pool's threads keep this mask
        try:
            self._pool = multiprocessing.get_context().Pool(workers, initializer=_worker_init)
        finally:
            try:  # a signal that came meanwhile is raised here, by its handler
                signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
            except BaseException:
                if hasattr(self, "_pool"):
                    self.terminate()
                raise

    def submit(self, fn: Callable, /, *args: Any, **kwargs: Any) -> Future:
        fut: Future = Future()
        fut.set_running_or_notify_cancel()
        self._pool.apply_async(fn, args, kwargs, callback=fut.set_result, error_callback=fut.set_exception)
        return fut

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._pool.close()
        if wait:
            self._pool.join()

    def terminate(self) -> None:
        """Stop every worker now (SIGTERM) and wait for them: no orphan is left."""
        self._pool.terminate()
        self._pool.join()


def run_all(jobs: Sequence, workers: int | None, desc: str, scheduler: str | None = None) -> list:
    """Run ``jobs`` (tinydsm.experiments.jobs.Job) with a progress bar; records in job order.

    Several workers: a pool of processes that ignore SIGINT. On Ctrl-C, SIGTERM or
    any error the pool is terminated and joined before the exception goes on.
    ``scheduler`` (else $TINYDSM_SCHEDULER): the jobs run on that Dask cluster instead.
    """
    from tinydsm.experiments.jobs import default_workers, run_jobs

    address = scheduler if scheduler is not None else os.environ.get(SCHEDULER_ENV) or None
    if address is not None:  # a bad address is named as where it came from: the option or the variable
        return _run_on_cluster(jobs, address, desc, "--scheduler" if scheduler is not None else SCHEDULER_ENV)
    n = min(workers or default_workers(), max(len(jobs), 1))
    with progress(len(jobs), desc, unit="runs") as bar:
        if n == 1:
            return run_jobs(jobs, 1, on_done=lambda: bar.update(1))
        pool = _PoolExecutor(n)
        try:
            records = run_jobs(jobs, n, on_done=lambda: bar.update(1), executor=pool)
        except BaseException as exc:
            if isinstance(exc, KeyboardInterrupt):
                _ignore_stops()
            pool.terminate()
            raise
        pool.shutdown()
        return records


def _connect(address: str, key: str = "--scheduler") -> Any:
    """A Dask client of the scheduler at ``address``, whose workers run this tinydsm.
    Raises UsageError naming ``key`` (--scheduler, or the variable it came from): distributed not
    installed, no scheduler there, another version."""
    from tinydsm import __version__

    if not address.strip():
        raise UsageError(key, address, "must name a scheduler, e.g. tcp://HOST:8786")
    try:
        from distributed import Client
        from distributed.comm.addressing import get_address_host_port
    except ImportError:
        raise UsageError(key, address,
                         "needs Dask distributed: pip install 'tinydsm[cluster]'") from None
    # Checked before a Client exists: one stopped while it connects (a bad address, Ctrl-C)
    # would hang the exit for seconds closing itself.
    try:
        host, port = get_address_host_port(address)
    except ValueError as exc:  # an unknown protocol, no port, a malformed host:port
        raise UsageError(key, address, f"is not a scheduler address ({exc})") from None
    silent = f"no Dask scheduler answered within {CONNECT_TIMEOUT_S} s"
    if not address.startswith("ucx://"):  # every other scheme runs over TCP: is anything there?
        try:
            socket.create_connection((host, port), timeout=CONNECT_TIMEOUT_S).close()
        except TimeoutError:
            raise UsageError(key, address, silent) from None
        except OSError as exc:  # refused, no route, an unknown host
            raise UsageError(key, address, f"no Dask scheduler answers there ({os_reason(exc)})") from None
    try:  # a listener that never answers would hang a Client: ask it who it is, within the timeout
        identity = _asked(address)
    except (OSError, TimeoutError, asyncio.TimeoutError):
        raise UsageError(key, address, silent) from None
    except Exception as exc:  # it answered, in another protocol
        raise UsageError(key, address, f"is not a Dask scheduler ({type(exc).__name__})") from None
    if not isinstance(identity, dict) or identity.get("type") != "Scheduler":
        raise UsageError(key, address, "is not a Dask scheduler")
    try:
        client = Client(address, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
    except (OSError, TimeoutError):  # it has just stopped
        raise UsageError(key, address, silent) from None
    try:  # a worker of another version would give other results; a worker joining later is not checked
        from importlib.metadata import version

        versions = client.run(version, "tinydsm")
    except BaseException as exc:
        client.close()
        if isinstance(exc, KeyboardInterrupt):
            raise
        raise UsageError(key, address, f"a worker cannot run tinydsm ({type(exc).__name__}: {exc}); "
                         f"install tinydsm {__version__} on every worker") from None
    for worker, v in sorted(versions.items()):
        if v != __version__:
            client.close()
            raise UsageError(key, address, f"worker {worker} runs tinydsm {v}, this is {__version__}; "
                             "every worker needs the same version")
    return client


def _asked(address: str) -> object:
    """``_identity(address)`` within CONNECT_TIMEOUT_S, its event loop in a thread of its own: a
    Ctrl-C (or SIGTERM) interrupts the wait here, in this thread, and so never lands inside one
    of the loop's tasks, whose stored KeyboardInterrupt asyncio would report at exit as a task
    exception never retrieved. The thread ends within the timeout; it does not hold the exit."""
    outcome: dict[str, Any] = {}

    def ask() -> None:
        try:
            outcome["identity"] = asyncio.run(asyncio.wait_for(_identity(address), CONNECT_TIMEOUT_S))
        except BaseException as exc:  # re-raised in the caller's thread
            outcome["error"] = exc

    thread = threading.Thread(target=ask, name="tinydsm-identity", daemon=True)
    thread.start()
    thread.join()
    if "error" in outcome:
        raise outcome["error"]
    return outcome["identity"]


async def _identity(address: str) -> object:
    """What the Dask server at ``address`` says it is (a scheduler: ``{"type": "Scheduler", ...}``)."""
    from distributed.comm import connect

    comm = await connect(address, timeout=CONNECT_TIMEOUT_S)
    try:
        await comm.write({"op": "identity", "reply": True})
        return await comm.read()
    finally:
        comm.abort()


def _run_on_cluster(jobs: Sequence, address: str, desc: str, key: str = "--scheduler") -> list:
    """The jobs on the cluster at ``address``, through the same ``concurrent.futures`` interface.

    ``pure=False``: every job is its own task, even two equal ones (Dask would otherwise key
    them by their arguments and run one). Records are ordered by job (run_jobs), so neither
    the number of workers nor the order of completion changes them. On Ctrl-C, SIGTERM or any
    error the cluster's futures are cancelled before the exception goes on. ``key``: what a bad
    address is named as (``_connect``).
    """
    from tinydsm.experiments.jobs import run_jobs

    client = _connect(address, key)
    try:
        pool = client.get_executor(pure=False, retries=CLUSTER_RETRIES)
        with progress(len(jobs), desc, unit="runs") as bar:
            try:
                return run_jobs(jobs, on_done=lambda: bar.update(1), executor=pool)
            except BaseException as exc:
                if isinstance(exc, KeyboardInterrupt):
                    _ignore_stops()
                pool.shutdown(wait=False)  # cancels every future still on the cluster
                raise
    finally:
        client.close()


def strict(data: Any) -> Any:
    """``data`` with every NaN or infinite float as None: JSON has no such number (a strict
    parser refuses Python's NaN token), and null says "no value" (a skill not yet reached)."""
    if isinstance(data, float):
        return data if math.isfinite(data) else None
    if isinstance(data, dict):
        return {k: strict(v) for k, v in data.items()}
    if isinstance(data, (list, tuple)):
        return [strict(v) for v in data]
    return data


def write_text(path: Path, text: str) -> None:
    """A result file's text in UTF-8, whatever the locale: its bytes are no more the machine's than
    the seed's, and an ASCII locale (LANG unset, no coercion) cannot refuse its "—" after the run."""
    path.write_text(text, encoding="utf-8")


def write_json(path: Path, data: Any) -> None:
    write_text(path, json.dumps(strict(data), indent=2, allow_nan=False) + "\n")


def write_jsonl(path: Path, rows: Iterable[dict]) -> None:
    with path.open("w", encoding="utf-8") as fh:
        for r in rows:
            fh.write(json.dumps(r, separators=(",", ":")) + "\n")


def add_seeds(p: argparse.ArgumentParser, runs: str, default: int = 10) -> None:
    p.add_argument("--seeds", type=int, default=default, metavar="N",
                   help=f"{runs} (default: {default})")
    p.add_argument("--first-seed", type=int, default=1, metavar="S",
                   help="seeds S..S+N-1, each 0 to 2**64 - 1, to repeat an experiment on fresh seeds (default: 1)")


def seed_range(args: argparse.Namespace) -> range:
    return range(args.first_seed, args.first_seed + args.seeds)


def seeds_flag(args: argparse.Namespace) -> str:
    """The --seeds (and --first-seed) part of a command line, for the summaries."""
    first = "" if args.first_seed == 1 else f" --first-seed {args.first_seed}"
    return f"--seeds {args.seeds}{first}"


def body_flags(args: argparse.Namespace) -> str:
    """The --config and --learner part of a summary's command line, each where it was given, so
    that a summary names the body it was measured on."""
    return "".join(f" --{k} {getattr(args, k)}" for k in ("config", "learner") if getattr(args, k, None))


def add_workers(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=int, metavar="N",
                   help="worker processes (default: one per core; with --scheduler, the cluster's workers)")


def add_scheduler(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help=f"run the jobs on the Dask cluster of this scheduler, e.g. tcp://HOST:8786; the "
                        f"results are the local pool's (default: the {SCHEDULER_ENV} environment variable, else "
                        "local processes; needs tinydsm[cluster], docs/cluster.md)")


def check_counts(args: argparse.Namespace) -> None:
    """--seeds, --runs, --workers and --minutes: positive and bounded where given; --seed and the
    seeds of --first-seed: in [0, 2**64), as every seed is."""
    for name, hi in (("seeds", MAX_RUNS), ("runs", MAX_RUNS), ("workers", MAX_WORKERS)):
        v = getattr(args, name, None)
        if v is not None:
            flag = f"--{name.replace('_', '-')}"
            positive(flag, v)
            if hi is not None and v > hi:
                raise UsageError(flag, v, f"must be at most {hi}")
    if getattr(args, "minutes", None) is not None:
        check_minutes("--minutes", args.minutes)
        check_steps("--minutes", args.minutes)
    seed = getattr(args, "seed", None)
    if seed is not None and not 0 <= seed < SEED_LIMIT:
        raise UsageError("--seed", seed, "must be in [0, 2**64)")
    first = getattr(args, "first_seed", None)
    if first is not None and first < 0:
        raise UsageError("--first-seed", first, "must be in [0, 2**64)")
    if first is not None and first + args.seeds > SEED_LIMIT:
        raise UsageError("--first-seed", first, f"the last seed, {first + args.seeds - 1}, must be below 2**64")


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def fmt_min(v: float | None) -> str:
    return "—" if v is None else f"{v:.2f}"


def minutes_text(minutes: float, kind: str = "") -> str:
    """``minutes`` in words, one minute singular: "1 simulated minute", "0.5 minutes"."""
    return f"{minutes:g} {kind + ' ' if kind else ''}minute{'' if minutes == 1 else 's'}"
