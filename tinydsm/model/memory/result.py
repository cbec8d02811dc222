"""What an allocator operation returns: an offset, or the reason it failed.

Allocators never raise on a failed ``alloc`` or ``free`` and never corrupt
their state: they return ``Err(AllocError.X)`` and leave every byte of their
metadata and heap as it was. This mirrors the C++ side, where the same codes
are the return values (``tinydsm::AllocError``) and exceptions do not exist.

``InvariantError`` is different: it is raised by ``check_invariants()`` when the
allocator's own state is inconsistent, i.e. something has corrupted it. Its
``code`` (an ``Invariant``) says which rule failed; the C++ checkers return the
same codes, so the two checkers can be compared on the same corrupted image.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import ClassVar, Union

__all__ = ["AllocError", "Ok", "Err", "AllocResult", "Invariant", "InvariantError"]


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


class Invariant(enum.IntEnum):
    """Which rule of an allocator's state a ``check_invariants()`` found broken.

    The value is the C++ checker's return code (0 there means all hold). Codes
    start at 32 so that no one-byte return of the C API can be read as both an
    ``AllocError`` and an ``Invariant``. TILING and LEDGER are Python-only: the
    tiling follows from the tree rules, and the ledger is a Python diagnostic.
    """

    HEADER = 32  #: a header field differs from the allocator's settings
    UNUSED_TREE_BITS = 33  #: state bits set past the last tree node
    NONE_UNDER_SPLIT = 34  #: a child of a SPLIT node (or the root) is NONE
    BLOCK_UNDER_BLOCK = 35  #: a node below a FREE/USED/NONE node is not NONE
    LEAF_SPLIT = 36  #: a leaf marked SPLIT
    UNCOALESCED = 37  #: a SPLIT node with two FREE children
    TILING = 38  #: the blocks do not cover every min block exactly once
    LIST_INDEX = 39  #: a free list holds an index that is no block of its order
    LIST_NOT_FREE = 40  #: a free list holds a block whose node is not FREE
    LIST_CYCLE = 41  #: a free list holds more blocks than the tree has FREE
    LIST_PREV = 42  #: a free-list back link is wrong
    LIST_COUNT = 43  #: a free list misses FREE blocks of its order
    LEDGER = 44  #: the ledger disagrees with the USED blocks
    ARENA_ALIGN = 45  #: an arena's top or high-water mark is not aligned
    ARENA_ORDER = 46  #: not 0 <= top <= high_water <= size


class InvariantError(AssertionError):
    """An allocator's metadata is inconsistent (raised by ``check_invariants``)."""

    def __init__(self, code: Invariant, message: str) -> None:
        super().__init__(message)
        self.code = code  #: which rule failed
