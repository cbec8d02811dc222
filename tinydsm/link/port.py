"""The serial port of the link: opened with pyserial, each way it can fail told in one line.

The port is opened exclusively (``flock``), so a second ``tinydsm link`` or a terminal
program holding it is "busy", not a silent fight over the bytes. The baud must be one the
firmware's ``[pins] baud`` may take; that it is the firmware's is shown by its log: a
wrong baud gives bytes that are no line (session.wait_for_boot says so).
"""

from __future__ import annotations

import errno

from tinydsm.config.pins import BAUDS
from tinydsm.model.errors import UsageError

__all__ = ["open_port", "BAUDS"]

#: The bauds ``[pins] baud`` allows, which the firmware can be built for.
BAUDS = BAUDS


def open_port(path: str, baud: int, key: str = "--port", timeout_s: float = 0.02):
    """``path`` opened at ``baud`` for reading and writing (pyserial). UsageError naming
    ``key`` when it does not exist, is busy, cannot be opened, or the baud is not one of
    BAUDS (named ``--baud``)."""
    import serial

    if baud not in BAUDS:
        raise UsageError("--baud", baud, f"must be one of {', '.join(map(str, BAUDS))} (the firmware's [pins] baud)")
    try:
        return serial.Serial(path, baud, timeout=timeout_s, write_timeout=2.0, exclusive=True)
    except serial.SerialException as exc:
        code = exc.errno
        cause = exc.__context__  # pyserial wraps termios' errors (ENOTTY) without an errno
        if code is None and cause is not None and cause.args and isinstance(cause.args[0], int):
            code = cause.args[0]
        if code in (errno.ENOENT, errno.ENODEV, errno.ENXIO):
            why = "does not exist (is the board or the radio plugged in?)"
        elif code in (errno.EAGAIN, errno.EBUSY, errno.EWOULDBLOCK):
            why = "is busy: another program holds it (a terminal, another tinydsm link)"
        elif code in (errno.EACCES, errno.EPERM):
            why = "cannot be opened: permission denied (add yourself to the dialout group)"
        elif code in (errno.ENOTTY, errno.EINVAL, errno.EISDIR):
            why = "is not a serial port"
        else:
            why = f"cannot be opened: {exc.strerror or exc}"
        raise UsageError(key, path, why) from None
    except (OSError, ValueError) as exc:
        raise UsageError(key, path, f"cannot be opened: {getattr(exc, 'strerror', None) or exc}") from None
