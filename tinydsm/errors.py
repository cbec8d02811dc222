"""User-facing errors: each names the offending key and value.

The CLI turns any ``TinyDsmError`` into one line on stderr and exit status 2,
with no traceback and nothing written.
"""

from __future__ import annotations

__all__ = ["TinyDsmError", "ConfigError", "UsageError", "BudgetError", "ImageError"]


class TinyDsmError(Exception):
    """Base of every error the user can act on."""

    def __init__(self, key: str, value: object, problem: str) -> None:
        self.key = key
        self.value = value
        self.problem = problem
        super().__init__(f"{key} = {value!r}: {problem}")


class ConfigError(TinyDsmError):
    """A robot or experiment config is malformed or inconsistent."""


class UsageError(TinyDsmError):
    """A command-line argument is out of range or unknown."""


class BudgetError(TinyDsmError):
    """The memory plan does not fit the budget or the allocator settings are invalid."""


class ImageError(TinyDsmError):
    """A saved SRAM image does not belong to this robot config (size, version or plan)."""
