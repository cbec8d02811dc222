"""User-facing errors: each names the offending key and value.

The CLI turns any ``TinyDsmError`` into one line on stderr and exit status 2,
with no traceback and nothing written.
"""

from __future__ import annotations

import difflib
import re
from typing import Iterable

__all__ = ["TinyDsmError", "ConfigError", "UsageError", "BudgetError", "ImageError", "SHOWN_CHARS", "closest", "did_you_mean"]

#: A value read from a file is cut to this many characters: the line must stay readable.
SHOWN_CHARS = 60
#: A command-line argument (a key that is exactly an option name, ``--out`` or ``-o``: the
#: value is what was typed, e.g. a path) is echoed up to this.
SHOWN_ARG_CHARS = 1000
#: An option name: a key such as ``--file X, line 3, packets`` names a value read from a file.
_OPTION = re.compile(r"--?[A-Za-z0-9][A-Za-z0-9-]*")


def shown(value: object, limit: int = SHOWN_CHARS) -> str:
    """``repr(value)`` cut to ``limit`` characters (repr escapes control characters); a boolean
    as the config file spells it (``true``, not Python's ``True``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def closest(key: str, names: Iterable[str]) -> str | None:
    """The one of ``names`` that ``key`` most likely misspells (difflib's ratio at least 0.8), or
    None: what an unknown key's error suggests ("did you mean ...?")."""
    match = difflib.get_close_matches(key, sorted(names), n=1, cutoff=0.8)
    return match[0] if match else None


def did_you_mean(key: str, names: Iterable[str]) -> str:
    """" (did you mean 'NAME'?)" for the closest of ``names`` to ``key``, or ""."""
    near = closest(key, names)
    return f" (did you mean {near!r}?)" if near else ""


class TinyDsmError(Exception):
    """Base of every error the user can act on.

    ``value`` None means the key was not given (TOML has no null, and an absent
    command-line option is None): the message then reads ``key: problem``.
    """

    def __init__(self, key: str, value: object, problem: str) -> None:
        self.key = key
        self.value = value
        self.problem = problem
        limit = SHOWN_ARG_CHARS if _OPTION.fullmatch(key) else SHOWN_CHARS
        where = key if value is None else f"{key} = {shown(value, limit)}"
        super().__init__(f"{where}: {problem}")


class ConfigError(TinyDsmError):
    """A robot or experiment config is malformed or inconsistent."""


class UsageError(TinyDsmError):
    """A command-line argument is out of range or unknown."""


class BudgetError(TinyDsmError):
    """The memory plan does not fit the budget or the allocator settings are invalid."""


class ImageError(TinyDsmError):
    """A saved SRAM image does not belong to this robot config (size, version or plan)."""
