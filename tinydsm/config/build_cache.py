"""Where built modules and images are cached: the checkout's ``build/`` or the user's cache.

The checkout's ``build/<kind>`` is used when the user may write it (a development checkout).
An installed package, or a checkout owned by another user, usually is not writable; the
cache is then the user's own, ``$XDG_CACHE_HOME/tinydsm/<kind>`` or
``~/.cache/tinydsm/<kind>``. ``TINYDSM_CACHE`` names the folder instead
(``$TINYDSM_CACHE/<kind>``), and is then the only one tried. An entry already built in a
folder the user may only read is reused. When no folder may be written, CacheError says
so in one line.

An entry is built in a temporary folder beside it and renamed into place (``publish``), so a
failed or concurrent build never leaves half an entry; the folder is given the mode the user's
umask gives a new one, so that another user may reuse what this one built. A build of an entry
holds a lock file beside it (``build_once``), so a concurrent build of the same entry (another
test worker, a second command) waits and reuses it instead of compiling it too.
"""

from __future__ import annotations

import fcntl
import functools
import os
import shutil
import subprocess
import tempfile
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import Callable, Iterator

from tinydsm.model.errors import TinyDsmError

__all__ = ["ENV", "CacheError", "candidates", "root_for", "readable", "publish", "staged", "build_once", "shared_mode",
           "tool_id"]

#: The environment variable that names the cache folder.
ENV = "TINYDSM_CACHE"


class CacheError(TinyDsmError):
    """No build cache folder may be written."""


def candidates(kind: str, package_root: Path) -> list[Path]:
    """The folders tried for ``kind`` ("native", "target"), in order."""
    explicit = os.environ.get(ENV)
    if explicit:
        return [Path(explicit).expanduser() / kind]
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    if os.path.isabs(xdg):  # the XDG spec: a relative path is invalid and ignored
        user: Path | None = Path(xdg)
    else:
        try:
            user = Path.home() / ".cache"
        except RuntimeError:  # no HOME and no passwd entry
            user = None
    return [package_root, *([user / "tinydsm" / kind] if user is not None else [])]


def _unwritable(folder: Path) -> str | None:
    """Why the user may not build in ``folder`` (made if missing), or None."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return exc.strerror or type(exc).__name__
    if not os.access(folder, os.W_OK | os.X_OK):
        return "Permission denied"
    return None


def readable(path: Path) -> bool:
    """Whether ``path`` exists and this user may read it. Never raises: an entry another user
    built in a folder this one may not enter is simply not there for it."""
    return os.access(path, os.R_OK)


def shared_mode(base: int = 0o777) -> int:
    """``base`` less the user's umask: the mode ``mkdir`` (0o777) or ``open`` (0o666) gives."""
    mask = os.umask(0o077)
    os.umask(mask)
    return base & ~mask


def publish(tmp: Path, dest: Path, entry: str) -> None:
    """Move the finished build ``tmp`` (a ``tempfile.mkdtemp`` folder, which is 0700) to
    ``dest``, readable as the umask allows. When a concurrent build of the same key renamed
    its folder there first, that one is kept (``entry``, a file below ``dest``, is its proof)."""
    os.chmod(tmp, shared_mode())
    try:
        os.rename(tmp, dest)
    except OSError:  # another build of the same key won the race: use that one
        if not readable(dest / entry):
            raise


@contextmanager
def staged(out: Path, entry: str) -> Iterator[Path]:
    """A temporary folder beside ``out`` to build in; published as ``out`` (``publish``) when
    the block completes, and removed in any case (a failed build leaves nothing)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=out.parent, prefix=".build-"))
    try:
        yield tmp
        publish(tmp, out, entry)
    finally:  # gone when it was renamed; left when a concurrent build won or this one failed
        shutil.rmtree(tmp, ignore_errors=True)


@contextmanager
def _locked(out: Path) -> Iterator[None]:
    """An exclusive lock on ``out``'s lock file while the block runs, the file removed after it
    (a cache holds entries, not locks); none where the lock file may not be made (a folder of
    another user, whose entries this one only reads)."""
    lock = out.parent / f".{out.name}.lock"
    while True:
        try:
            fd = os.open(lock, os.O_RDONLY | os.O_CREAT, shared_mode(0o666))
        except OSError:
            yield
            return
        fcntl.flock(fd, fcntl.LOCK_EX)  # released when the file is closed
        try:  # the file locked is still the lock, not one its last holder removed meanwhile
            if os.stat(lock).st_ino == os.fstat(fd).st_ino:
                break
        except FileNotFoundError:
            pass
        os.close(fd)
    try:
        yield
    finally:
        with suppress(OSError):
            os.unlink(lock)  # before the close: whoever waits on it then locks a removed file, and retries
        os.close(fd)


def build_once(out: Path, entry: str, make: Callable[[Path], None]) -> None:
    """Build ``out`` (its proof ``entry``, a file below it) by ``make(folder)`` in a staged
    folder, unless it is there. A concurrent build of the same entry waits for this one and then
    finds it built."""
    if readable(out / entry):
        return
    out.parent.mkdir(parents=True, exist_ok=True)
    with _locked(out):
        if readable(out / entry):  # built while this one waited
            return
        with staged(out, entry) as tmp:
            make(tmp)


@functools.cache  # one process asks each tool once
def tool_id(tool: str) -> str:
    """The first line of ``tool --version``: in a build's key, another compiler or cmake is
    another build."""
    return subprocess.run([tool, "--version"], capture_output=True, text=True, check=True).stdout.split("\n")[0]


def root_for(kind: str, package_root: Path, entry: str) -> Path:
    """The cache folder that already holds ``entry`` (a path below it), else the first one
    the user may write. Raises CacheError naming every folder tried when there is none."""
    tried = candidates(kind, package_root)
    for folder in tried:
        if readable(folder / entry):
            return folder
    reasons = []
    for folder in tried:
        why = _unwritable(folder)
        if why is None:
            return folder
        reasons.append(f"{folder} ({why})")
    raise CacheError("build cache", None, f"no folder may be written: {', '.join(reasons)}; "
                                          f"set {ENV} to a folder you may write")
