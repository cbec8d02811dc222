"""Sizing the regions of a plan: allocate it once in scratch allocators of the policy.

``place_plan`` returns the ``Placement``: each region's span, each record's
size as allocated, and where every allocator's metadata lies in MM. The whole
plan is sized first; ``MemoryMap`` then places the records in regions of these
sizes (and the generator writes them as the firmware's constants).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from ..errors import BudgetError
from ..layout import UINT32, Layout, align_up
from .arena import ARENA_HEADER, ArenaAllocator
from .buddy import MAX_LEAVES, BuddyAllocator
from .requests import HEAP_MODULES, PLAN_MODULES, MemoryConfig, Module, Request

__all__ = ["Placement", "RegionSpan", "Sizer", "place_plan", "slots_layout", "overflow_line",
           "AUTO_HEAP_LIMIT", "MEMORY_STATS"]

#: The map's own accounting (MM): bytes held now (blocks as allocated, MM included) and the peak.
MEMORY_STATS = Layout("MemoryStats", [("in_use", UINT32), ("peak", UINT32)])


@dataclass(frozen=True, kw_only=True)
class RegionSpan:
    """One region of the simulated SRAM, laid out from address 0."""

    name: str  #: e.g. "Learners", "Heap", "MM"
    base: int  #: first byte address
    size: int  #: bytes reserved
    allocator: str  #: "arena", "buddy" or "metadata"
    modules: tuple[str, ...]  #: the modules whose records live here

    @property
    def end(self) -> int:
        """One past the last byte."""
        return self.base + self.size


def overflow_line(region: RegionSpan, budget_bytes: int, startup_bytes: int, total_bytes: int) -> str:
    """One line naming the region that does not fit the budget (the agent's refusal, the report's line).

    When regions follow it, the whole image is further over than the region: the line says how far,
    which is what the plan must lose to fit.
    """
    line = (f"does not fit: region {region.name} [{region.base:#07x}, {region.end:#07x}) ends "
            f"{region.end - budget_bytes:,} B past the {budget_bytes:,} B budget")
    if total_bytes > region.end:
        line += f"; the whole image of {total_bytes:,} B is {total_bytes - budget_bytes:,} B over"
    if startup_bytes > budget_bytes:
        line += f" (the startup allocations alone need {startup_bytes:,} B)"
    return line


@dataclass(frozen=True)
class Placement:
    """The outcome of allocating a whole plan in scratch allocators."""

    regions: tuple[RegionSpan, ...]  #: address order, MM last
    used: dict[str, int]  #: tag -> bytes as allocated
    grain: dict[Module, int]  #: arena alignment of each arena module
    meta: tuple[tuple[str, Layout, int], ...]  #: MM contents: (what, layout, address)
    heap_bytes: int | None  #: the buddy heap (paper policy)

    @property
    def total(self) -> int:
        return self.regions[-1].end


def slots_layout(n: int) -> Layout:
    return Layout("LearnerSlots", [("live", UINT32, (n + 31) // 32)])


#: The largest buddy heap the automatic sizing tries (16x the RP2040's SRAM).
AUTO_HEAP_LIMIT = 1 << 22


class Sizer:
    """Allocates requests one at a time in scratch allocators of the policy.

    Arenas are unbounded; regions are then cut to fit (exact fit). The
    automatically sized buddy heap is a scratch heap of ``heap_cap`` bytes:
    with no frees and first-fit-by-order, the allocations in a heap of size h
    behave exactly as the first h bytes of a larger one until h would run
    out, so the smallest power-of-two heap that holds the plan is the smallest
    power of two >= the end of the highest block in the scratch heap.
    ``layouts`` are all the (module, layout) pairs that will be added, so the
    granularity of each arena is fixed before the first allocation.
    """

    def __init__(self, cfg: MemoryConfig, layouts: Sequence[tuple[Module, Layout]],
                 heap_cap: int = AUTO_HEAP_LIMIT) -> None:
        self.cfg = cfg
        self.grain = {m: cfg.alignment for m in PLAN_MODULES}
        self.region_align = max(cfg.alignment, 4)
        for m, layout in layouts:
            self.grain[m] = max(self.grain[m], layout.align)
            self.region_align = max(self.region_align, layout.align)
            if cfg.policy == "paper" and m in HEAP_MODULES and layout.align > cfg.buddy_min_block:
                raise BudgetError("memory.buddy_min_block", cfg.buddy_min_block,
                                  f"below the alignment {layout.align} of {layout.name}")
        arena_modules = PLAN_MODULES if cfg.policy == "compact" else (Module.SKILLS,)
        self.arenas = {m: ArenaAllocator(UINT32.max - UINT32.max % self.grain[m], self.grain[m])
                       for m in arena_modules}
        self.buddy: BuddyAllocator | None = None
        if cfg.policy == "paper":
            mb = cfg.buddy_min_block
            cap = cfg.buddy_heap_bytes or max(mb, min(MAX_LEAVES * mb, heap_cap))
            self.buddy = BuddyAllocator(cap, mb, cfg.alignment)
        self.heap_end = 0
        self.n_slots = 0

    def add(self, r: Request) -> int | None:
        """Allocate r; return its bytes as allocated, or None if the heap cannot hold it."""
        if self.buddy is not None and r.module in HEAP_MODULES:
            res = self.buddy.alloc(r.layout.size)
            if not res.ok:
                return None
            used = self.buddy.block_bytes(r.layout.size)
            self.heap_end = max(self.heap_end, res.offset + used)
        else:
            arena = self.arenas[r.module]
            arena.alloc(r.layout.size)
            used = arena.block_bytes(r.layout.size)
        self.n_slots += r.releasable
        return used

    def heap_bytes(self) -> int | None:
        if self.buddy is None:
            return None
        mb = self.cfg.buddy_min_block
        return self.cfg.buddy_heap_bytes or max(mb, 1 << (self.heap_end - 1).bit_length())

    def layout(self) -> tuple[tuple[RegionSpan, ...], tuple[tuple[str, Layout, int], ...]]:
        """The regions (address order, MM last) and MM's contents for what was added."""
        ra = self.region_align
        sizes: list[tuple[str, int, str, tuple[Module, ...]]] = []
        meta: list[tuple[str, Layout]] = []
        heap = self.heap_bytes()
        if heap is not None:
            sizes.append(("Heap", heap, "buddy", HEAP_MODULES))
            meta.append(("buddy heap", BuddyAllocator.layout_for(
                heap, self.cfg.buddy_min_block, self.cfg.alignment)))
        for m, arena in self.arenas.items():
            sizes.append((m.value, align_up(arena.top, ra), "arena", (m,)))
            meta.append((f"{m.value} arena", ARENA_HEADER))
        if self.buddy is None and self.cfg.resource_balancing and self.n_slots:
            meta.append(("learner slots", slots_layout(self.n_slots)))
        meta.append(("memory stats", MEMORY_STATS))
        spans: list[RegionSpan] = []
        addr = 0
        for name, size, kind, modules in sizes:
            addr = align_up(addr, ra)
            spans.append(RegionSpan(name=name, base=addr, size=size, allocator=kind,
                                    modules=tuple(m.value for m in modules)))
            addr += size
        mm_base = align_up(addr, ra)
        placed: list[tuple[str, Layout, int]] = []
        addr = mm_base
        for what, layout in meta:
            addr = align_up(addr, layout.align)
            placed.append((what, layout, addr))
            addr += layout.size
        spans.append(RegionSpan(name="MM", base=mm_base, size=align_up(addr - mm_base, ra),
                                allocator="metadata", modules=(Module.MM.value,)))
        return tuple(spans), tuple(placed)

    def total(self) -> int:
        return self.layout()[0][-1].end


def place_plan(requests: Sequence[Request], cfg: MemoryConfig) -> Placement:
    """Size every region by allocating ``requests`` in order with the policy's allocators.

    Raises BudgetError when the buddy heap (explicit, or at most
    AUTO_HEAP_LIMIT) cannot hold the plan.
    """
    sizer = Sizer(cfg, [(r.module, r.layout) for r in requests])
    used: dict[str, int] = {}
    for r in requests:
        u = sizer.add(r)
        if u is None:
            heap = [x for x in requests if x.module in HEAP_MODULES]
            assert sizer.buddy is not None
            need = sum(sizer.buddy.block_bytes(x.layout.size) for x in heap
                       if x.layout.size <= sizer.buddy.heap_bytes)
            raise BudgetError("memory.buddy_heap_bytes", cfg.buddy_heap_bytes,
                              f"a heap of {sizer.buddy.heap_bytes:,} B cannot hold the plan's "
                              f"{len(heap)} heap records (at least {need:,} B as blocks)")
        used[r.tag] = u
    regions, meta = sizer.layout()
    grain = {m: sizer.grain[m] for m in sizer.arenas}
    return Placement(regions, used, grain, meta, sizer.heap_bytes())


