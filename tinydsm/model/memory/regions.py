"""Per-module memory regions on the simulated SRAM, under the two policies.

Each paper module (Agent, Skills, Learners, SAS, Scheduler) owns a region; MM is
the allocators' own metadata. The model allocates only at startup and at skill
creation, and only what its plan (a list of ``Request``) announced, so the
whole layout is fixed before the first step:

- ``compact`` (default): one exact-fit arena per module, sized by allocating
  the module's planned records in a scratch arena.
- ``paper``: one buddy heap (64 B minimum block) for Agent, Learners, SAS and
  Scheduler plus an arena for Skills, as Sec. V-D describes; the heap is the
  smallest power of two the plan fits in (found by allocating it).

Regions lie one after another from address 0 in ``MemoryMap.sram``, each
aligned; records are ``Record`` views at absolute addresses, and so is every
allocator's metadata (in the MM region).

Resource balancing (Sec. V-D): a learner record (``releasable``) is released
when its skill reaches the fitness threshold and reacquired, zeroed, when it
regresses. The budget always counts the worst case, every learner held. In
``compact`` each learner record keeps its slot in the Learners arena and a live
bit in the ``LearnerSlots`` bitmap (MM) says whether it is held; in ``paper``
the record goes back to the buddy heap and may come back at another address.
"""

from __future__ import annotations

from typing import Sequence

from ..layout import Record
from .arena import ArenaAllocator
from .buddy import BuddyAllocator
from .requests import HEAP_MODULES, PLAN_MODULES, POLICIES, MemoryConfig, Module, PlanError, Request
from .sizing import Placement, RegionSpan, place_plan

# The plan's types are re-exported: a region is where a Request lands.
__all__ = ["Module", "Request", "MemoryConfig", "MemoryMap", "PlanError", "POLICIES",
           "PLAN_MODULES", "HEAP_MODULES"]


class MemoryMap:
    """The regions of a whole plan on a simulated SRAM, and the allocations in them.

    The whole plan is sized first (``placement``, from ``sizing.place_plan``; computed
    here when not given, raising BudgetError for settings the plan cannot live with),
    then every region is laid out at those sizes; ``alloc`` then hands out the planned
    records. Anything off-plan raises PlanError: that is a model bug. The budget report
    of a map is ``tinydsm.plan.report.budget_report``.
    """

    def __init__(self, requests: Sequence[Request], config: MemoryConfig,
                 placement: Placement | None = None) -> None:
        self.config = config
        self.requests: tuple[Request, ...] = tuple(requests)
        self._planned: dict[str, Request] = {}
        for r in self.requests:
            if r.module is Module.MM:
                raise PlanError(f"{r.tag}: MM is the allocators' metadata; nothing is planned in it")
            if r.tag in self._planned:
                raise PlanError(f"duplicate tag {r.tag!r} in the plan")
            self._planned[r.tag] = r
        plan = place_plan(self.requests, config) if placement is None else placement
        #: the sized plan the regions are laid out from
        self.placement: Placement = plan
        self.regions: tuple[RegionSpan, ...] = plan.regions
        self.sram = bytearray(plan.total)
        view = memoryview(self.sram)
        region = {r.name: r for r in plan.regions}
        meta = {what: (layout, addr) for what, layout, addr in plan.meta}

        def meta_view(what: str) -> memoryview:
            layout, addr = meta[what]
            return view[addr:addr + layout.size]

        #: the arena of each arena module (all five in compact, Skills in paper)
        self.arenas: dict[Module, ArenaAllocator] = {}
        for m, g in plan.grain.items():
            self.arenas[m] = ArenaAllocator(region[m.value].size, g, base_address=region[m.value].base,
                                             meta=meta_view(f"{m.value} arena"))
        #: the buddy heap of the paper policy (None in compact)
        self.buddy: BuddyAllocator | None = None
        if plan.heap_bytes is not None:
            h = region["Heap"]
            self.buddy = BuddyAllocator(plan.heap_bytes, config.buddy_min_block, config.alignment,
                                        heap=view[h.base:h.end], meta=meta_view("buddy heap"),
                                        base_address=h.base)
        self._slot_of = {r.tag: i for i, r in enumerate(x for x in self.requests if x.releasable)}
        self._slots: Record | None = None
        if "learner slots" in meta:
            self._slots = Record(self.sram, meta["learner slots"][1], meta["learner slots"][0])
        self._mm_bytes = region["MM"].size
        self._live: dict[str, Record] = {}
        self._live_used: dict[str, int] = {}
        self._by_base: dict[int, str] = {}
        self._released: dict[str, int] = {}  # tag -> slot address (compact) / last address
        #: in_use and peak live in the image (MM), as the firmware keeps them
        self._stats = Record(self.sram, meta["memory stats"][1], meta["memory stats"][0])
        self._stats.set("in_use", self._mm_bytes)
        self._stats.set("peak", self._mm_bytes)

    # -- the plan ----------------------------------------------------------------

    def planned(self, phase: str | None = None) -> tuple[Request, ...]:
        """The plan's requests, all or those of one phase, in plan order."""
        return tuple(r for r in self.requests if phase is None or r.phase == phase)

    def _check(self, request: Request) -> Request:
        planned = self._planned.get(request.tag)
        if planned is None:
            raise PlanError(f"unplanned allocation {request.tag!r} ({request.module.value})")
        if (planned.module, planned.phase, planned.releasable, planned.layout.size,
                planned.layout.align) != (request.module, request.phase, request.releasable,
                                          request.layout.size, request.layout.align):
            raise PlanError(f"request {request.tag!r} differs from the plan: {request} vs {planned}")
        return planned

    def _set_slot(self, tag: str, live: bool) -> None:
        if self._slots is not None and tag in self._slot_of:
            i = self._slot_of[tag]
            word = self._slots.get("live", i // 32)
            bit = 1 << (i % 32)
            self._slots.set("live", word | bit if live else word & ~bit, i // 32)

    # -- allocation --------------------------------------------------------------

    def _take(self, r: Request) -> tuple[int, int]:
        """Allocate r's block; return (address, bytes as allocated)."""
        if self.buddy is not None and r.module in HEAP_MODULES:
            res = self.buddy.alloc(r.layout.size)
            base, used = self.buddy.base_address, self.buddy.block_bytes(r.layout.size)
            where = "buddy heap"
        else:
            arena = self.arenas[r.module]
            res = arena.alloc(r.layout.size)
            base, used = arena.base_address, arena.block_bytes(r.layout.size)
            where = f"{r.module.value} arena"
        if not res.ok:
            raise PlanError(f"{r.tag}: the {where} refused {r.layout.size} B: {res.error.meaning}")
        return base + res.offset, used

    def _hold(self, r: Request, addr: int, used: int) -> Record:
        record = Record(self.sram, addr, r.layout)
        record.zero()
        self._live[r.tag] = record
        self._live_used[r.tag] = used
        self._by_base[addr] = r.tag
        in_use = self._stats.get("in_use") + used
        self._stats.set("in_use", in_use)
        if in_use > self._stats.get("peak"):
            self._stats.set("peak", in_use)
        return record

    def alloc(self, request: Request) -> Record:
        """Allocate a planned record (once), zeroed; return its view in ``sram``.

        O(1) for arenas, O(log N) for the buddy heap. Aligned to the layout's
        alignment. Raises PlanError for an unplanned or repeated request, or an
        allocator refusal (impossible for a plan the map was built from).
        """
        r = self._check(request)
        if r.tag in self._live or r.tag in self._released:
            raise PlanError(f"{r.tag!r} is already allocated")
        addr, used = self._take(r)
        self._set_slot(r.tag, True)
        return self._hold(r, addr, used)

    def alloc_phase(self, phase: str) -> dict[str, Record]:
        """Allocate every planned record of ``phase``; return them by tag."""
        return {r.tag: self.alloc(r) for r in self.planned(phase)}

    def release(self, record: Record) -> None:
        """Give back a learner record (its skill reached the threshold).

        O(1) compact (clears the slot's live bit), O(log N) paper (frees the
        block). Raises PlanError when balancing is off or the record is not a
        live releasable record of this map.
        """
        if not self.config.resource_balancing:
            raise PlanError("resource balancing is off (memory.resource_balancing = false)")
        tag = self._by_base.get(record.base)
        if tag is None or self._live[tag].layout is not record.layout:
            raise PlanError(f"release of a record at {record.base:#x} that is not live here")
        if not self._planned[tag].releasable:
            raise PlanError(f"{tag!r} is not releasable")
        if self.buddy is not None:
            res = self.buddy.free(record.base - self.buddy.base_address)
            if not res.ok:
                raise PlanError(f"{tag}: the buddy heap refused the free: {res.error.meaning}")
        self._set_slot(tag, False)
        del self._live[tag], self._by_base[record.base]
        self._stats.set("in_use", self._stats.get("in_use") - self._live_used.pop(tag))
        self._released[tag] = record.base

    def reacquire(self, request: Request) -> Record:
        """Hold a released learner record again (its skill regressed), zeroed.

        Compact: the same slot, O(1). Paper: a fresh buddy block, O(log N),
        possibly at another address. Raises PlanError when balancing is off,
        the record is not released, or the heap cannot serve it.
        """
        if not self.config.resource_balancing:
            raise PlanError("resource balancing is off (memory.resource_balancing = false)")
        r = self._check(request)
        if r.tag not in self._released:
            raise PlanError(f"{r.tag!r} is not released")
        if self.buddy is not None:
            addr, used = self._take(r)
        else:
            addr, used = self._released[r.tag], self.arenas[r.module].block_bytes(r.layout.size)
        del self._released[r.tag]
        self._set_slot(r.tag, True)
        return self._hold(r, addr, used)

    # -- restoring from an image ---------------------------------------------------

    def restore(self, image: bytes) -> None:
        """Take the state of a saved image: every allocator's metadata, every record's bytes.

        Call it on a map that holds exactly its startup records (whose places
        are fixed by the plan), then ``adopt`` each record the image says a
        created skill holds. Raises ValueError for an image of another size.
        """
        if len(image) != len(self.sram):
            raise ValueError(f"image of {len(image)} B, the plan's is {len(self.sram)} B")
        if any(r.phase != "startup" for r in (self._planned[t] for t in self._live)) or self._released:
            raise PlanError("restore needs a map holding only its startup records")
        self.sram[:] = image
        if self.buddy is not None:  # the ledger (a diagnostic) of the startup blocks
            for tag, rec in self._live.items():
                if self._planned[tag].module in HEAP_MODULES:
                    self.buddy.ledger[rec.base - self.buddy.base_address] = rec.layout.size

    def adopt(self, request: Request, addr: int | None, *, live: bool = True) -> Record | None:
        """Book a record an image holds at ``addr`` (after ``restore``), changing no byte.

        ``live=False`` books a released learner record: ``addr`` is its slot
        (compact) or None (paper: its block went back to the heap). Returns the
        live record's view, or None for a released one. O(1).
        """
        r = self._check(request)
        if r.tag in self._live or r.tag in self._released:
            raise PlanError(f"{r.tag!r} is already booked")
        if not live:
            self._released[r.tag] = -1 if addr is None else addr
            return None
        assert addr is not None
        used = (self.buddy.block_bytes(r.layout.size)
                if self.buddy is not None and r.module in HEAP_MODULES
                else self.arenas[r.module].block_bytes(r.layout.size))
        record = Record(self.sram, addr, r.layout)
        self._live[r.tag] = record
        self._live_used[r.tag] = used
        self._by_base[addr] = r.tag
        if self.buddy is not None and r.module in HEAP_MODULES:
            self.buddy.ledger[addr - self.buddy.base_address] = r.layout.size
        return record

    # -- accounting --------------------------------------------------------------

    def in_use_bytes(self) -> int:
        """Bytes of live blocks as allocated (rounding, padding) plus the MM region."""
        return self._stats.get("in_use")

    def peak_bytes(self) -> int:
        """The largest ``in_use_bytes()`` so far."""
        return self._stats.get("peak")

    # -- read-only views of the image's bookkeeping (tinydsm.model.image_check reads them) ------

    @property
    def mm_bytes(self) -> int:
        """The MM region's own bytes, counted in ``in_use_bytes()`` from startup."""
        return self._mm_bytes

    @property
    def stats(self) -> Record:
        """The memory-stats record of the image (in_use, peak), as the firmware keeps it."""
        return self._stats

    @property
    def slots(self) -> Record | None:
        """The learner-slots record of the image (a live bit per releasable request), if any."""
        return self._slots

    @property
    def slot_count(self) -> int:
        """How many learner slots the plan has: one per releasable request."""
        return len(self._slot_of)

    def slot_of(self, tag: str) -> int | None:
        """The learner slot of request ``tag``; None if it is not releasable."""
        return self._slot_of.get(tag)

    def check_invariants(self) -> None:
        """Run every allocator's checker and check the map's own bookkeeping. O(heap)."""
        for a in self.arenas.values():
            a.check_invariants()
        if self.buddy is not None:
            self.buddy.check_invariants()
        addr = 0
        for span in self.regions:
            if span.base < addr:
                raise AssertionError(f"region {span.name} overlaps its predecessor")
            addr = span.end
        if addr != len(self.sram):
            raise AssertionError("regions do not end at the end of sram")
        if self.in_use_bytes() != self._mm_bytes + sum(self._live_used.values()):
            raise AssertionError("in_use_bytes disagrees with the live records")
        if self._slots is not None:
            for tag, i in self._slot_of.items():
                bit = (self._slots.get("live", i // 32) >> (i % 32)) & 1
                if bit != (tag in self._live):
                    raise AssertionError(f"learner slot {i} ({tag}) live bit {bit} is wrong")
