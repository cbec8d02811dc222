"""Reading a file the user names: bounded, never blocking, every failure one line naming the option;
and writing one whole (``write_whole``).

Every file option of every command (``--config``, ``--experiment``, ``--resume``,
``--trace``, ``--diff``, ``link --calibration``, ``hil --bootrom``) reads through ``read_input``:

- the path must be a regular file. A FIFO would block the open or the read forever
  and ``/dev/zero`` would fill memory, so the type is checked with ``os.stat``
  before the open, and again on the open descriptor (opened non-blocking, so a FIFO
  swapped in between cannot block either);
- at most ``limit`` bytes are read: the most the file can mean (a robot config is a
  few KiB, an image exactly the plan's size), so a larger file is refused by its size;
- an ``OSError`` (a missing file, a permission, a path component over 255 bytes)
  becomes the option's error with the system's reason.

A parsed document is also bounded in depth (``check_depth``): a robot config or a
budget report nests a few levels, and a document nested 50,000 deep would otherwise
end in a ``RecursionError`` in the parser or in the repr of an error message. A parser
that fails otherwise than by the format's own error (its stack, a number of more than
4,300 digits) is one line too (``unparsable``).

A single file a command writes where the user says (``scale -o``, ``link calibrate -o`` and
``--print-board``) is written by ``write_whole``: under a temporary name beside it, renamed
over it only when whole, so an error, Ctrl-C or SIGTERM leaves the old file as it was and no
temporary one. (A command's results folder is staged as a whole: cli/commands/common.py.)
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import sys
import tempfile
from typing import Any

from tinydsm.model.errors import TinyDsmError, UsageError

__all__ = ["read_input", "write_whole", "check_depth", "nesting_depth", "unparsable", "os_reason", "MAX_DEPTH", "NAME_MAX",
           "PATH_MAX"]

#: The longest file name (one path component) and path, in bytes, Linux file systems take.
NAME_MAX, PATH_MAX = 255, 4096
#: Deepest nesting of tables and arrays a document may have. A robot config nests 4 levels
#: ([[skills]] requires = [...]), a budget report 4 (regions[].modules) and a trace row 4
#: ("command": [[[f, tau]]]); this leaves room, and stays far from the parsers' stack.
MAX_DEPTH = 32

_KINDS = ((stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


def os_reason(exc: OSError, path: str | os.PathLike[str] | None = None) -> str:
    """The system's words for ``exc`` ("No such file or directory"); for a name too long,
    which part of ``path`` is (a component over NAME_MAX bytes, or the whole over PATH_MAX)."""
    if exc.errno == errno.ENAMETOOLONG and path is not None:
        raw = os.fsencode(path)
        longest = max(len(part) for part in raw.split(b"/"))
        if longest > NAME_MAX:
            return f"a path component is {longest} bytes; at most {NAME_MAX}"
        return f"the path is {len(raw)} bytes; at most {PATH_MAX}"
    return exc.strerror or str(exc)


def _size(n: int) -> str:
    if n >= 1 << 20 and n % (1 << 20) == 0:
        return f"{n >> 20} MiB"
    if n >= 1 << 10 and n % (1 << 10) == 0:
        return f"{n >> 10} KiB"
    return f"{n:,} B"


def _check_type(key: str, path: str, st: os.stat_result, what: str, error: type[TinyDsmError]) -> None:
    if stat.S_ISDIR(st.st_mode):
        raise error(key, path, f"is a folder, not {what}")
    if not stat.S_ISREG(st.st_mode):
        kind = next((words for test, words in _KINDS if test(st.st_mode)), "not a file")
        raise error(key, path, f"is {kind}, not a regular file; {what} is read from a file")


def read_input(key: str, path: str | os.PathLike[str], limit: int, what: str,
               error: type[TinyDsmError] = UsageError, too_large: str | None = None) -> bytes:
    """The bytes of the regular file ``path``, given as option ``key``, at most ``limit``. O(limit).

    ``what`` names the content in errors ("a robot config"); ``too_large`` replaces the
    reason given for a file over ``limit``. Raises ``error`` naming ``key`` and the path.
    """
    text = os.fspath(path)
    if not text:
        raise error(key, text, "must name a file")
    big = error(key, text, too_large or f"is larger than {_size(limit)}; not {what}")
    try:
        st = os.stat(text)
        _check_type(key, text, st, what, error)
        if st.st_size > limit:  # refused unread
            raise big
        fd = os.open(text, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY | os.O_CLOEXEC)
    except OSError as exc:
        raise error(key, text, f"cannot be read ({os_reason(exc, text)})") from None
    chunks: list[bytes] = []
    n = 0
    try:
        _check_type(key, text, os.fstat(fd), what, error)  # the path may name another file by now
        while n <= limit:  # a file that grows while it is read is still bounded
            chunk = os.read(fd, min(limit + 1 - n, 1 << 20))
            if not chunk:
                break
            chunks.append(chunk)
            n += len(chunk)
    except OSError as exc:
        raise error(key, text, f"cannot be read ({os_reason(exc)})") from None
    finally:
        os.close(fd)
    if n > limit:
        raise big
    return b"".join(chunks)


def write_whole(key: str, path: str | os.PathLike[str], data: bytes, error: type[TinyDsmError] = UsageError) -> None:
    """Write ``data`` to ``path`` whole or not at all, with the mode a plain write would give
    (0o666 less the umask): to a temporary file in its folder, renamed over it. On any failure,
    Ctrl-C and SIGTERM included, the temporary file is removed and ``path`` is left as it was.
    Raises ``error`` naming ``key`` and the path, with the system's reason. O(len(data))."""
    text = os.fspath(path)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=os.path.dirname(text) or ".", prefix=f".{os.path.basename(text)[:64]}.",
                                   suffix=".partial")
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, text)
        tmp = None
    except OSError as exc:
        raise error(key, text, f"cannot be written ({os_reason(exc, text)})") from None
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def _umask() -> int:
    """The process's umask (reading it means setting it; it is set back at once)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def nesting_depth(data: Any, limit: int = MAX_DEPTH) -> int:
    """The nesting depth of a parsed document (a scalar is 0, ``[1]`` is 1), counted
    without recursion and only up to ``limit + 1``. O(size)."""
    deepest = 0
    stack = [(data, 0)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, dict):
            children = item.values()
        elif isinstance(item, list):
            children = item
        else:
            continue
        depth += 1
        deepest = max(deepest, depth)
        if deepest > limit:
            break
        stack.extend((c, depth) for c in children)
    return deepest


def check_depth(key: str, path: str, data: Any, what: str, error: type[TinyDsmError] = UsageError) -> None:
    """Refuse a document nested deeper than MAX_DEPTH, naming ``key`` and the path."""
    if nesting_depth(data) > MAX_DEPTH:
        raise error(key, path, f"nests more than {MAX_DEPTH} levels deep; not {what}")


def unparsable(key: str, path: str, exc: BaseException, what: str,
               error: type[TinyDsmError] = UsageError) -> TinyDsmError:
    """The error of a document its parser could not take: nested beyond the parser's stack
    (a RecursionError), or a number of more digits than Python converts (a ValueError)."""
    if isinstance(exc, RecursionError):
        return error(key, path, f"nests too deeply to be parsed; not {what}")
    return error(key, path, f"holds a number of more than {sys.get_int_max_str_digits():,} digits; not {what}")
