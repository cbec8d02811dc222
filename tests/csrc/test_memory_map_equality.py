"""The C++ allocators on the robot's real memory map: bound to the SRAM image at the
addresses the model's MM region gives their headers, and fed the robot's whole plan in
order (then every learner released and reacquired, under ``paper``), they hold the bytes
``tinydsm.model.memory.MemoryMap`` holds, record zeroing included."""

from __future__ import annotations

import dataclasses

import pytest

from tinydsm.model.agent import plan_allocations
from tinydsm.config.robot import load_robot
from tinydsm.model.memory import HEAP_MODULES, MemoryMap


class CMap:
    """The C side of a MemoryMap: one C allocator per region, on its own image."""

    def __init__(self, native, mm: MemoryMap) -> None:
        self.ffi, self.lib, self.mm = native.ffi, native.lib, mm
        self.image = bytearray(len(mm.sram))
        self.buf = self.ffi.from_buffer("uint8_t[]", self.image)
        meta = {what: addr for what, _, addr in mm.placement.meta}
        region = {r.name: r for r in mm.regions}
        self.arenas = {}
        for m, arena in mm.arenas.items():
            spec = self.ffi.new("dsm_arena_spec *", dict(meta=meta[f"{m.value} arena"], base=arena.base_address,
                                                         size=arena.size, alignment=arena.alignment))
            assert self.lib.dsm_arena_init(self.buf, len(self.image), spec) == 0
            self.arenas[m] = spec
        self.buddy = None
        if mm.buddy is not None:
            b = mm.buddy
            self.buddy = self.ffi.new("dsm_buddy_spec *", dict(
                meta=meta["buddy heap"], heap=region["Heap"].base, heap_bytes=b.heap_bytes,
                min_block=b.min_block, alignment=b.alignment))
            assert self.lib.dsm_buddy_init(self.buf, len(self.image), self.buddy) == 0
        # the map's own bookkeeping (live bits, in-use bytes), not an allocator's
        self.bookkeeping = [(addr, layout.size) for what, layout, addr in mm.placement.meta
                            if what in ("learner slots", "memory stats")]

    def alloc(self, request) -> int:
        """Allocate as MemoryMap._take does, zero the record as MemoryMap._hold does."""
        out = self.ffi.new("uint32_t *")
        if self.buddy is not None and request.module in HEAP_MODULES:
            assert self.lib.dsm_buddy_alloc(self.buf, len(self.image), self.buddy, request.layout.size, out) == 0
            addr = self.buddy.heap + out[0]
        else:
            spec = self.arenas[request.module]
            assert self.lib.dsm_arena_alloc(self.buf, len(self.image), spec, request.layout.size, out) == 0
            addr = spec.base + out[0]
        self.image[addr:addr + request.layout.size] = bytes(request.layout.size)
        return addr

    def free(self, addr: int) -> None:
        assert self.lib.dsm_buddy_free(self.buf, len(self.image), self.buddy, addr - self.buddy.heap) == 0

    def check(self) -> None:
        for spec in self.arenas.values():
            assert self.lib.dsm_arena_check(self.buf, len(self.image), spec) == 0
        if self.buddy is not None:
            assert self.lib.dsm_buddy_check(self.buf, len(self.image), self.buddy) == 0

    def same_as_model(self) -> None:
        model = bytearray(self.mm.sram)
        for addr, size in self.bookkeeping:
            model[addr:addr + size] = self.image[addr:addr + size]
        assert self.image == model


@pytest.mark.parametrize("policy", ["paper", "compact"])
def test_the_whole_plan_leaves_the_same_sram_image(native, policy):
    r = load_robot()
    robot = dataclasses.replace(r, memory=dataclasses.replace(r.memory, policy=policy))
    mm = MemoryMap(plan_allocations(robot), robot.memory)
    c = CMap(native, mm)
    c.same_as_model()
    records = {}
    for request in mm.requests:
        records[request.tag] = mm.alloc(request)
        assert c.alloc(request) == records[request.tag].base
        c.same_as_model()
        c.check()
    if mm.buddy is None:
        return
    learners = [q for q in mm.requests if q.releasable]
    assert learners
    for q in learners:  # resource balancing: every learner released, then reacquired
        mm.release(records[q.tag])
        c.free(records[q.tag].base)
        c.same_as_model()
    for q in reversed(learners):
        assert c.alloc(q) == mm.reacquire(q).base
        c.same_as_model()
        c.check()
