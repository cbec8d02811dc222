"""Where built modules and images are cached: the checkout's ``build/`` or the user's cache.

The checkout's ``build/<kind>`` is used when the user may write it (a development checkout).
An installed package, or a checkout owned by another user, usually is not writable; the
cache is then the user's own, ``$XDG_CACHE_HOME/tinydsm/<kind>`` or
``~/.cache/tinydsm/<kind>``. ``TINYDSM_CACHE`` names the folder instead
(``$TINYDSM_CACHE/<kind>``), and is then the only one tried. An entry already built in a
folder the user may only read is reused. When no folder may be written, CacheError says
so in one line.
"""

from __future__ import annotations

import os
from pathlib import Path

from tinydsm.model.errors import TinyDsmError

__all__ = ["ENV", "CacheError", "candidates", "root_for"]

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


def root_for(kind: str, package_root: Path, entry: str) -> Path:
    """The cache folder that already holds ``entry`` (a path below it), else the first one
    the user may write. Raises CacheError naming every folder tried when there is none."""
    tried = candidates(kind, package_root)
    for folder in tried:
        if (folder / entry).exists():
            return folder
    reasons = []
    for folder in tried:
        why = _unwritable(folder)
        if why is None:
            return folder
        reasons.append(f"{folder} ({why})")
    raise CacheError("build cache", None, f"no folder may be written: {', '.join(reasons)}; "
                                          f"set {ENV} to a folder you may write")
