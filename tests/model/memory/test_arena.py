"""The arena (bump) allocator (tinydsm.model.memory.arena): alignment, high water, reset,
refusals that change nothing, and a checker that catches a corrupt header."""

from __future__ import annotations

import pytest
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, rule

from tinydsm.model.errors import BudgetError
from tinydsm.model.layout import align_up
from tinydsm.model.memory import ARENA_HEADER, AllocError, ArenaAllocator, Err, InvariantError, Ok


def test_the_header_is_16_bytes_as_c_stores_it():
    a = ArenaAllocator(128)
    assert a.metadata_bytes() == ARENA_HEADER.size == 16
    assert [f.offset for f in ARENA_HEADER.fields] == [0, 4, 8, 12]


def test_blocks_are_consecutive_and_rounded_to_the_alignment():
    a = ArenaAllocator(64, alignment=8)
    assert [a.alloc(n) for n in (1, 8, 12, 3)] == [Ok(0), Ok(8), Ok(16), Ok(32)]
    assert a.top == 40 == a.high_water


def test_an_arena_of_exactly_the_aligned_sizes_is_filled_exactly():
    sizes = [12, 40, 3, 8, 24]
    a = ArenaAllocator(sum(align_up(n, 8) for n in sizes), 8)
    assert all(a.alloc(n).ok for n in sizes)
    assert a.top == a.size
    assert a.alloc(1) == Err(AllocError.OUT_OF_MEMORY)


@pytest.mark.parametrize("size", [15, 16])
def test_a_block_ending_one_byte_past_an_unaligned_size_is_refused(size):
    a = ArenaAllocator(size, 8)
    assert a.alloc(8) == Ok(0)
    assert a.alloc(8) == (Err(AllocError.OUT_OF_MEMORY) if size == 15 else Ok(8))
    assert a.top <= a.size


def test_reset_empties_the_arena_and_keeps_the_high_water_mark():
    a = ArenaAllocator(64)
    a.alloc(40)
    a.reset()
    assert a.top == 0 and a.high_water == 40
    assert a.alloc(8) == Ok(0)
    a.check_invariants()


def test_invalid_operations_are_refused_and_change_nothing():
    a = ArenaAllocator(64)
    a.alloc(20)
    before = a.snapshot()
    for op, error in [
        (lambda: a.alloc(0), AllocError.ZERO_SIZE),
        (lambda: a.alloc(65), AllocError.TOO_LARGE),
        (lambda: a.alloc(48), AllocError.OUT_OF_MEMORY),
        (lambda: a.free(0), AllocError.NOT_SUPPORTED),  # arenas only reset
        (lambda: a.free(3), AllocError.MISALIGNED),
        (lambda: a.free(24), AllocError.FOREIGN_OFFSET),  # above the top
        (lambda: a.free(-8), AllocError.FOREIGN_OFFSET),
    ]:
        assert op() == Err(error)
        assert a.snapshot() == before


def test_an_empty_arena_refuses_everything():
    a = ArenaAllocator(0)
    assert a.alloc(1) == Err(AllocError.TOO_LARGE)
    a.check_invariants()


@pytest.mark.parametrize("size, align", [(64, 3), (64, 0)])
def test_a_bad_alignment_is_the_config_key_s_error(size, align):
    with pytest.raises(BudgetError) as info:
        ArenaAllocator(size, align)
    assert info.value.key == "memory.alignment"


@pytest.mark.parametrize("size", [-1, 2**32, 64.0])
def test_a_size_outside_uint32_is_a_defect_of_the_caller_not_a_config_error(size):
    """The plan sizes every arena; no config key does, so none is named."""
    with pytest.raises(ValueError, match="arena size"):
        ArenaAllocator(size)


@pytest.mark.parametrize("field, value, match", [
    ("top", 12, "aligned"),  # not a multiple of 8
    ("top", 72, "top"),  # beyond the size (and the high water)
    ("high_water", 8, "high_water"),  # below the top
    ("size", 32, "size"),
    ("base", 0x100, "base"),
])
def test_checker_catches_a_corrupt_header(field, value, match):
    a = ArenaAllocator(64)
    a.alloc(16)
    a.check_invariants()
    a.meta.set(field, value)
    with pytest.raises(InvariantError, match=match):
        a.check_invariants()


class ArenaMachine(RuleBasedStateMachine):
    """Random alloc/free/reset sequences against an independent model of the arena."""

    @initialize(size=st.integers(0, 512), align_shift=st.integers(0, 4))
    def setup(self, size, align_shift):
        self.a = ArenaAllocator(size, 1 << align_shift)
        self.live: list[tuple[int, int]] = []  # (offset, bytes as allocated)
        self.high = 0

    @rule(n=st.integers(-1, 600))
    def alloc(self, n):
        before = self.a.snapshot()
        r = self.a.alloc(n)
        cost = align_up(max(n, 1), self.a.alignment)
        top = self.live[-1][0] + self.live[-1][1] if self.live else 0
        if n < 1:
            assert r == Err(AllocError.ZERO_SIZE)
        elif n > self.a.size:
            assert r == Err(AllocError.TOO_LARGE)
        elif top + cost > self.a.size:
            assert r == Err(AllocError.OUT_OF_MEMORY)
        else:
            assert r == Ok(top) and r.offset % self.a.alignment == 0
            for o, c in self.live:
                assert o + c <= r.offset, "overlapping blocks"
            self.live.append((r.offset, cost))
            self.high = max(self.high, top + cost)
            return
        assert self.a.snapshot() == before

    @rule(off=st.integers(-16, 600))
    def free_is_always_refused(self, off):
        before = self.a.snapshot()
        r = self.a.free(off)
        assert not r.ok and self.a.snapshot() == before

    @rule()
    def reset(self):
        self.a.reset()
        self.live.clear()
        assert self.a.top == 0

    @invariant()
    def consistent(self):
        if not hasattr(self, "a"):
            return
        self.a.check_invariants()
        used = sum(c for _, c in self.live)
        assert self.a.top == used  # [0, top) used, [top, size) free: every byte once
        assert self.a.high_water == self.high


TestArenaMachine = ArenaMachine.TestCase
