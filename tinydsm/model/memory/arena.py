"""Bump (arena) allocator: the paper's Skills allocator, and every region of ``compact``.

An arena hands out consecutive blocks from a fixed region and never frees one:
it only resets as a whole. Each block is rounded up to ``alignment``, so the
top stays aligned and a block's cost is exactly ``align_up(nbytes, alignment)``
whatever the order of requests (which is what lets a region be sized exactly
from the plan).

Its whole state is the C header (``ARENA_HEADER``, 16 B)::

    struct ArenaAllocator {
        uint32_t base;        /* address of the region           */
        uint32_t size;        /* bytes in the region             */
        uint32_t top;         /* next free offset (aligned)      */
        uint32_t high_water;  /* largest top since construction  */
    };
"""

from __future__ import annotations

from ..errors import BudgetError
from ..layout import PTR, UINT32, Layout, Record, align_up
from .result import AllocError, AllocResult, Err, Invariant, InvariantError, Ok

__all__ = ["ArenaAllocator", "ARENA_HEADER"]

#: The arena's C header: its entire state.
ARENA_HEADER = Layout("ArenaAllocator", [
    ("base", PTR), ("size", UINT32), ("top", UINT32), ("high_water", UINT32),
])


class ArenaAllocator:
    """A bump allocator over ``size`` bytes; blocks are ``alignment``-aligned.

    ``meta`` is the buffer holding the 16-byte header (default: a fresh
    bytearray); ``base_address`` is the region's address, which must itself be
    ``alignment``-aligned for the blocks' addresses to be. Raises BudgetError
    (``memory.alignment``) unless alignment is a power of two; ValueError unless size is a
    non-negative uint32 (the plan sizes every region: no config key sets it).
    """

    def __init__(self, size: int, alignment: int = 8, *,
                 meta: bytearray | memoryview | None = None, base_address: int = 0) -> None:
        if not (isinstance(alignment, int) and alignment > 0 and alignment & (alignment - 1) == 0):
            raise BudgetError("memory.alignment", alignment, "must be a power of two")
        if not (isinstance(size, int) and 0 <= size <= UINT32.max):
            raise ValueError(f"arena size {size!r} is not an integer in [0, 2**32)")
        if base_address < 0 or base_address % alignment:
            raise ValueError(f"arena base {base_address:#x} is not {alignment}-aligned")
        self.size = size
        self.alignment = alignment
        self.base_address = base_address
        self.meta_buf = bytearray(ARENA_HEADER.size) if meta is None else meta
        if len(self.meta_buf) != ARENA_HEADER.size:
            raise ValueError(f"arena header buffer must be {ARENA_HEADER.size} bytes")
        self.meta = Record(self.meta_buf, 0, ARENA_HEADER)  # type: ignore[arg-type]
        self.meta.zero()
        self.meta.set("base", base_address)
        self.meta.set("size", size)

    @property
    def top(self) -> int:
        """The next free offset (= bytes in use, padding included)."""
        return self.meta.get("top")

    @property
    def high_water(self) -> int:
        """The largest ``top`` ever reached (survives ``reset``)."""
        return self.meta.get("high_water")

    def metadata_bytes(self) -> int:
        """Bytes of C metadata: the header, 16. O(1)."""
        return ARENA_HEADER.size

    def block_bytes(self, nbytes: int) -> int:
        """What a request of ``nbytes`` costs: ``align_up(nbytes, alignment)``. O(1)."""
        return align_up(nbytes, self.alignment)

    def alloc(self, nbytes: int) -> AllocResult:
        """Take ``align_up(nbytes, alignment)`` bytes at the top; return their offset.

        O(1). The offset is a multiple of ``alignment``. Fails, changing
        nothing, with ZERO_SIZE (nbytes < 1), TOO_LARGE (nbytes > size) or
        OUT_OF_MEMORY (not enough left above the top).
        """
        if nbytes < 1:
            return Err(AllocError.ZERO_SIZE)
        if nbytes > self.size:
            return Err(AllocError.TOO_LARGE)
        top = self.top
        end = top + align_up(nbytes, self.alignment)
        if end > self.size:
            return Err(AllocError.OUT_OF_MEMORY)
        self.meta.set("top", end)
        if end > self.high_water:
            self.meta.set("high_water", end)
        return Ok(top)

    def free(self, offset: int) -> AllocResult:
        """Refuse to free a single block: arenas only ``reset``.

        O(1); never changes anything. Returns FOREIGN_OFFSET (not below the
        top), MISALIGNED (not a multiple of alignment) or NOT_SUPPORTED.
        """
        if not 0 <= offset < self.top:
            return Err(AllocError.FOREIGN_OFFSET)
        if offset % self.alignment:
            return Err(AllocError.MISALIGNED)
        return Err(AllocError.NOT_SUPPORTED)

    def reset(self) -> None:
        """Release every block at once (top = 0; high_water is kept). O(1)."""
        self.meta.set("top", 0)

    def snapshot(self) -> bytes:
        """The complete state (the header bytes): equal snapshots, equal state."""
        return bytes(self.meta_buf)

    def check_invariants(self) -> None:
        """Validate the header; raise InvariantError at the first inconsistency.

        O(1). base and size match the construction; top and high_water are
        aligned and 0 <= top <= high_water <= size, so [0, top) is used,
        [top, size) is free, and every byte is exactly one of the two.
        """
        m = self.meta
        if m.get("base") != self.base_address or m.get("size") != self.size:
            raise InvariantError(Invariant.HEADER, f"ArenaAllocator: header base/size = "
                                 f"{m.get('base')}/{m.get('size')}, expected "
                                 f"{self.base_address}/{self.size}")
        top, hw = m.get("top"), m.get("high_water")
        if top % self.alignment or hw % self.alignment:
            raise InvariantError(Invariant.ARENA_ALIGN, f"ArenaAllocator: top {top} / high_water "
                                 f"{hw} not {self.alignment}-aligned")
        if not 0 <= top <= hw <= self.size:
            raise InvariantError(Invariant.ARENA_ORDER, f"ArenaAllocator: need 0 <= top ({top}) "
                                 f"<= high_water ({hw}) <= size ({self.size})")
