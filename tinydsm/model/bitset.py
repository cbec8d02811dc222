"""Skill sets as bitsets of uint32 words, sized by the config: ceil(n / 32) words.

A set of skills is a Python int while the model computes with it (bit i =
skill i) and ``words(n)`` little-endian uint32 words in a record, as the C++
``tinydsm::bitset`` functions hold it (csrc/src/bitset.hpp).
"""

from __future__ import annotations

from .layout import Record

__all__ = ["words", "load", "store", "members", "WORD_BITS"]

WORD_BITS = 32
_M32 = 0xFFFF_FFFF


def words(n: int) -> int:
    """Words of a set of ``n`` skills (at least one, as C has no empty arrays)."""
    return max(1, (n + WORD_BITS - 1) // WORD_BITS)


def load(rec: Record, name: str) -> int:
    """The set held in the uint32 array field ``name``. O(words)."""
    return int.from_bytes(rec.view(name), "little")


def store(rec: Record, name: str, value: int) -> None:
    """Write the set ``value`` into the uint32 array field ``name``. O(words).

    Raises ValueError if it has a member beyond the field's words.
    """
    view = rec.view(name)
    for j in range(len(view)):
        view[j] = value >> (WORD_BITS * j) & _M32
    if value >> (WORD_BITS * len(view)):
        raise ValueError(f"{rec.layout.name}.{name}: set {value:#x} exceeds {len(view)} words")


def members(value: int, n: int) -> list[int]:
    """The members of the set, ascending. O(n)."""
    return [i for i in range(n) if value >> i & 1]
