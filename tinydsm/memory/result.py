"""What an allocator operation returns: an offset, or the reason it failed.

Allocators never raise on a failed ``alloc`` or ``free`` and never corrupt
their state: they return ``Err(AllocError.X)`` and leave every byte of their
metadata and heap as it was. This mirrors the C++ side, where the same codes
are the return values (``tinydsm::AllocError``) and exceptions do not exist.

``InvariantError`` is different: it is raised by ``check_invariants()`` when the
allocator's own state is inconsistent, i.e. something has corrupted it.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import ClassVar, Union

__all__ = ["AllocError", "Ok", "Err", "AllocResult", "InvariantError"]


class AllocError(enum.IntEnum):
    """Why an allocator refused an operation; the value is the C return code.

    Each member carries its one-line meaning (``.meaning``), so the code and
    its description are declared once.
    """

    meaning: str

    def __new__(cls, code: int, meaning: str) -> "AllocError":
        member = int.__new__(cls, code)
        member._value_ = code
        member.meaning = meaning
        return member

    ZERO_SIZE = (1, "a request of zero (or negative) bytes")
    TOO_LARGE = (2, "the request exceeds the whole heap")
    OUT_OF_MEMORY = (3, "no free block is large enough")
    DOUBLE_FREE = (4, "the offset is not live: it was freed already")
    FOREIGN_OFFSET = (5, "the offset is not the start of a block of this allocator")
    MISALIGNED = (6, "the offset is not a multiple of the block alignment")
    NOT_SUPPORTED = (7, "this allocator does not free single blocks (arenas only reset)")


@dataclass(frozen=True, slots=True)
class Ok:
    """Success: ``offset`` is the block's byte offset from the heap base."""

    offset: int  #: bytes from the start of the allocator's heap
    ok: ClassVar[bool] = True


@dataclass(frozen=True, slots=True)
class Err:
    """Failure: nothing was changed; ``error`` says why."""

    error: AllocError  #: the reason, also the C return code
    ok: ClassVar[bool] = False


#: The result of ``alloc``/``free`` on every allocator.
AllocResult = Union[Ok, Err]


class InvariantError(AssertionError):
    """An allocator's metadata is inconsistent (raised by ``check_invariants``)."""
