"""The buddy allocator (tinydsm.model.memory.buddy): splitting, coalescing, refusals, metadata,
and a checker that catches corruption anywhere in the tree, the free lists or the header."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import strategies as st
from hypothesis.stateful import (
    RuleBasedStateMachine,
    initialize,
    invariant,
    precondition,
    rule,
)

from tinydsm.model.errors import BudgetError
from tinydsm.model.layout import align_up
from tinydsm.model.memory import AllocError, BuddyAllocator, Err, InvariantError, Ok
from tinydsm.model.memory.buddy import NIL, NODE_FREE, NODE_NONE, NODE_SPLIT, NODE_USED


def layout_of(a: BuddyAllocator) -> list[tuple[int, int, bool]]:
    return list(a.blocks())


# --- settings -------------------------------------------------------------------------------


@pytest.mark.parametrize("heap, block, align, key", [
    (1000, 64, 8, "memory.buddy_heap_bytes"),  # not a power of two
    (32, 64, 8, "memory.buddy_heap_bytes"),  # smaller than a block
    (1 << 22, 64, 8, "memory.buddy_heap_bytes"),  # 65536 leaves > uint16 indices
    (1024, 48, 8, "memory.buddy_min_block"),  # not a power of two
    (1024, 4, 8, "memory.buddy_min_block"),  # below the alignment
    (1024, 2, 1, "memory.buddy_min_block"),  # cannot hold its free-list link
    (1024, 64, 12, "memory.alignment"),
    (1024, 64, 0, "memory.alignment"),
])
def test_bad_settings_raise_budget_error_naming_the_key(heap, block, align, key):
    with pytest.raises(BudgetError) as info:
        BuddyAllocator(heap, block, align)
    assert info.value.key == key


@pytest.mark.parametrize("heap, block", [(64, 64), (1024, 64), (8192, 64), (1 << 18, 64),
                                         (4096, 4), (1 << 21, 64)])
def test_metadata_bytes_follow_the_documented_formula(heap, block):
    a = BuddyAllocator(heap, block, alignment=min(8, block))
    n = heap // block
    levels = n.bit_length() - 1
    assert a.metadata_bytes() == align_up(10 + 2 * (levels + 1) + (2 * n - 1 + 3) // 4, 4)
    assert a.metadata_bytes() == a.meta_layout.size == len(a.meta_buf)


def test_the_metadata_docs_memory_md_quotes_is_the_allocators():
    """docs/memory.md: "92 B for an 8 KiB heap, 2,084 B for 256 KiB" (64 B blocks)."""
    small, large = BuddyAllocator(8 << 10, 64).metadata_bytes(), BuddyAllocator(256 << 10, 64).metadata_bytes()
    assert large == 2084
    text = " ".join((Path(__file__).resolve().parents[3] / "docs" / "memory.md").read_text().split())
    assert f"{small:,} B for an 8 KiB heap, {large:,} B for 256 KiB" in text


# --- allocation, splitting, coalescing --------------------------------------------------------


def test_a_16_byte_request_takes_a_whole_64_byte_block():
    a = BuddyAllocator(1024, 64)
    assert a.alloc(16) == Ok(0)
    frag = a.fragmentation()
    assert (frag.requested_bytes, frag.used_bytes, frag.internal_bytes) == (16, 64, 48)


def test_the_first_allocation_splits_down_and_frees_the_right_halves():
    a = BuddyAllocator(1024, 64)
    a.alloc(64)
    assert layout_of(a) == [(0, 64, False), (64, 64, True), (128, 128, True),
                            (256, 256, True), (512, 512, True)]
    assert [a.free_head(k) for k in range(5)] == [1, 2, 4, 8, NIL]


def test_requests_round_up_to_powers_of_two_and_offsets_are_block_aligned():
    a = BuddyAllocator(4096, 64)
    for n, block in [(1, 64), (64, 64), (65, 128), (200, 256), (1000, 1024)]:
        r = a.alloc(n)
        assert r.ok and r.offset % block == 0 and a.block_bytes(n) == block
    a.check_invariants()


def test_freeing_everything_coalesces_back_to_one_block():
    a = BuddyAllocator(2048, 64)
    offsets = [a.alloc(n).offset for n in (10, 100, 64, 300, 64, 1)]
    for off in offsets[::2] + offsets[1::2]:
        assert a.free(off) == Ok(off)
        a.check_invariants()
    assert layout_of(a) == [(0, 2048, True)]
    assert a.free_head(a.top) == 0 and a.ledger == {}


def test_the_whole_heap_can_be_one_allocation():
    a = BuddyAllocator(512, 64)
    assert a.alloc(512) == Ok(0)
    assert a.alloc(1) == Err(AllocError.OUT_OF_MEMORY)
    assert a.fragmentation().external == 0.0


def test_external_fragmentation_is_one_minus_largest_over_free():
    a = BuddyAllocator(512, 64)
    offs = [a.alloc(64).offset for _ in range(8)]
    for off in offs[::2]:  # free every other block: 4 free 64 B blocks, none adjacent buddies
        a.free(off)
    frag = a.fragmentation()
    assert frag.free_bytes == 256 and frag.largest_free_bytes == 64
    assert frag.external == pytest.approx(0.75)
    assert a.alloc(128) == Err(AllocError.OUT_OF_MEMORY)


# --- refusals change nothing ---------------------------------------------------------------


def test_each_invalid_operation_is_refused_and_leaves_the_state_unchanged():
    a = BuddyAllocator(1024, 64)
    used = a.alloc(200).offset  # a 256 B block at 0
    freed = a.alloc(64).offset
    a.free(freed)
    a.alloc(512)
    before = a.snapshot()
    cases = [
        (lambda: a.alloc(0), AllocError.ZERO_SIZE),
        (lambda: a.alloc(-5), AllocError.ZERO_SIZE),
        (lambda: a.alloc(1025), AllocError.TOO_LARGE),
        (lambda: a.alloc(512), AllocError.OUT_OF_MEMORY),
        (lambda: a.free(freed), AllocError.DOUBLE_FREE),
        (lambda: a.free(1024), AllocError.FOREIGN_OFFSET),
        (lambda: a.free(-64), AllocError.FOREIGN_OFFSET),
        (lambda: a.free(used + 64), AllocError.FOREIGN_OFFSET),  # inside a live block
        (lambda: a.free(used + 8), AllocError.MISALIGNED),
    ]
    for op, error in cases:
        assert op() == Err(error)
        assert a.snapshot() == before
        a.check_invariants()


# --- the checker catches corruption, deep ones included -----------------------------------


def fresh() -> BuddyAllocator:
    """A 1 KiB heap (16 leaves, 31 nodes) with a few live and free blocks."""
    a = BuddyAllocator(1024, 64)
    a.alloc(64)  # 0: leaf USED, right halves free at every order
    a.alloc(256)  # 256
    a.alloc(16)  # 64
    a.check_invariants()
    return a


def node_at(a: BuddyAllocator, offset: int, order: int) -> int:
    return a._node(offset // a.min_block, order)


def test_checker_catches_a_leaf_under_a_used_block():
    a = fresh()
    leaf = node_at(a, 256 + 192, 0)  # a leaf deep inside the USED 256 B block
    assert a.node_state(leaf) == NODE_NONE
    a.set_node_state(leaf, NODE_FREE)
    with pytest.raises(InvariantError, match="under a NONE parent"):
        a.check_invariants()


def test_checker_catches_the_deepest_node_of_a_large_heap():
    a = BuddyAllocator(1 << 16, 64)  # 1024 leaves; the last node is far from anything reachable
    a.alloc(64)
    a.set_node_state(a.nodes - 1, NODE_USED)
    with pytest.raises(InvariantError, match=f"node {a.nodes - 1} "):
        a.check_invariants()


def test_checker_catches_a_live_leaf_flipped_to_free():
    a = fresh()
    a.set_node_state(node_at(a, 64, 0), NODE_FREE)
    with pytest.raises(InvariantError):
        a.check_invariants()


def test_checker_catches_a_split_bit_cleared_on_an_interior_node():
    a = fresh()
    interior = node_at(a, 0, 2)  # order 2 (256 B) node over [0, 256): SPLIT
    assert a.node_state(interior) == NODE_SPLIT
    a.set_node_state(interior, NODE_USED)
    with pytest.raises(InvariantError, match="under a USED parent"):
        a.check_invariants()


def test_checker_catches_a_split_bit_set_on_a_free_block():
    a = fresh()
    free_block = node_at(a, 512, 3)  # the free 512 B right half
    assert a.node_state(free_block) == NODE_FREE
    a.set_node_state(free_block, NODE_SPLIT)
    with pytest.raises(InvariantError, match="NONE under a SPLIT parent"):
        a.check_invariants()


def test_checker_catches_a_leaf_marked_split():
    a = BuddyAllocator(128, 64)
    a.alloc(64)
    a.set_node_state(node_at(a, 0, 0), NODE_SPLIT)
    with pytest.raises(InvariantError, match="leaf marked SPLIT"):
        a.check_invariants()


def test_checker_catches_two_free_buddies_left_uncoalesced():
    a = BuddyAllocator(128, 64)
    a.alloc(64)  # root SPLIT, leaf 0 USED, leaf 1 FREE on list 0
    # Make leaf 0 FREE and list it consistently, as a free() that forgot to coalesce would.
    a.set_node_state(node_at(a, 0, 0), NODE_FREE)
    a._push(0, 0)
    a.ledger.clear()
    with pytest.raises(InvariantError, match="not coalesced"):
        a.check_invariants()


def test_checker_catches_a_free_list_link_to_a_used_block():
    a = fresh()
    head = a.free_head(1)  # the free 128 B block
    a.link(head).set("next", 0)  # block 0 is USED
    with pytest.raises(InvariantError, match="not a FREE node"):
        a.check_invariants()


def _two_blocks_in_list_0() -> BuddyAllocator:
    """Six 64 B blocks allocated, the second and fourth freed: free list 0 holds two blocks."""
    a = BuddyAllocator(1024, 64)
    offs = [a.alloc(64).offset for _ in range(6)]
    a.free(offs[1])
    a.free(offs[3])
    return a


def test_checker_catches_a_broken_back_link():
    a = _two_blocks_in_list_0()
    second = a.link(a.free_head(0)).get("next")
    assert second != NIL
    a.link(second).set("prev", NIL)
    with pytest.raises(InvariantError, match="prev"):
        a.check_invariants()


def test_checker_catches_a_free_list_cycle():
    a = _two_blocks_in_list_0()
    head = a.free_head(0)
    second = a.link(head).get("next")
    a.link(second).set("next", head)
    with pytest.raises(InvariantError, match="cycle"):
        a.check_invariants()


def test_checker_catches_a_free_block_missing_from_its_list():
    a = fresh()
    a.meta.set("free_head", NIL, 3)  # drops the free 512 B block from list 3
    with pytest.raises(InvariantError, match="free list 3 holds 0 blocks"):
        a.check_invariants()


def test_checker_catches_a_free_head_out_of_range():
    a = fresh()
    a.meta.set("free_head", 999, 0)
    with pytest.raises(InvariantError, match="not a block"):
        a.check_invariants()


def test_checker_catches_a_corrupt_header():
    a = fresh()
    a.meta.set("heap_bytes", 2048)
    with pytest.raises(InvariantError, match="heap_bytes"):
        a.check_invariants()


def test_checker_catches_set_bits_past_the_last_node():
    a = fresh()  # 31 nodes in 8 tree bytes: slot 31 is padding
    a.set_node_state(31, NODE_USED)
    with pytest.raises(InvariantError, match="unused tree bits"):
        a.check_invariants()


def test_checker_catches_a_ledger_that_disagrees_with_the_tree():
    a = fresh()
    a.ledger[0] = 65  # a 65 B request cannot live in a 64 B block
    with pytest.raises(InvariantError, match="holds a request"):
        a.check_invariants()
    a = fresh()
    a.ledger[128] = 8  # no USED block at 128
    with pytest.raises(InvariantError, match="ledger"):
        a.check_invariants()


# --- the state machine --------------------------------------------------------------------


class BuddyMachine(RuleBasedStateMachine):
    """Random alloc/free sequences, valid and invalid, against an independent model."""

    @initialize(min_shift=st.integers(2, 6), top=st.integers(0, 6), align_shift=st.integers(0, 2))
    def setup(self, min_shift, top, align_shift):
        self.min_block = 1 << min_shift
        self.heap = self.min_block << top
        alignment = min(1 << align_shift, self.min_block)
        self.a = BuddyAllocator(self.heap, self.min_block, alignment)
        self.live: dict[int, tuple[int, int]] = {}  # offset -> (requested, block)
        self.freed: list[int] = []

    def _owner(self, offset: int) -> int | None:
        return next((o for o, (_, b) in self.live.items() if o <= offset < o + b), None)

    @rule(data=st.data())
    def alloc(self, data):
        n = data.draw(st.integers(-1, self.heap + self.min_block))
        before = self.a.snapshot()
        r = self.a.alloc(n)
        if n < 1:
            assert r == Err(AllocError.ZERO_SIZE)
        elif n > self.heap:
            assert r == Err(AllocError.TOO_LARGE)
        if not r.ok:
            assert self.a.snapshot() == before
            if r.error is AllocError.OUT_OF_MEMORY:  # really no free block that big
                assert all(size < self.a.block_bytes(n) for _, size, free in self.a.blocks() if free)
            return
        block = self.a.block_bytes(n)
        assert block >= n and (block == self.min_block or block < 2 * n)
        assert r.offset % block == 0 and r.offset % self.a.alignment == 0
        assert r.offset + block <= self.heap
        for o, (_, b) in self.live.items():
            assert r.offset + block <= o or o + b <= r.offset, "overlapping live blocks"
        self.live[r.offset] = (n, block)

    @precondition(lambda self: self.live)
    @rule(data=st.data())
    def free_live(self, data):
        off = data.draw(st.sampled_from(sorted(self.live)))
        assert self.a.free(off) == Ok(off)
        del self.live[off]
        self.freed.append(off)

    @rule(data=st.data())
    def free_invalid(self, data):
        candidates = st.integers(-self.min_block, self.heap + self.min_block)
        if self.freed:
            candidates = st.sampled_from(self.freed) | candidates
        off = data.draw(candidates)
        owner = self._owner(off)
        if owner == off:
            return  # a valid free; free_live covers it
        if not 0 <= off < self.heap or owner is not None and off % self.min_block == 0:
            expected = AllocError.FOREIGN_OFFSET
        elif off % self.min_block:
            expected = AllocError.MISALIGNED
        else:
            expected = AllocError.DOUBLE_FREE
        before = self.a.snapshot()
        assert self.a.free(off) == Err(expected)
        assert self.a.snapshot() == before

    @invariant()
    def consistent(self):
        if not hasattr(self, "a"):
            return
        self.a.check_invariants()
        blocks = list(self.a.blocks())
        assert sum(size for _, size, _ in blocks) == self.heap  # every byte free or used, once
        assert {o: s for o, s, free in blocks if not free} == {o: b for o, (_, b) in self.live.items()}
        assert self.a.ledger == {o: n for o, (n, _) in self.live.items()}

    def teardown(self):
        if not hasattr(self, "a"):
            return
        for off in list(self.live):
            assert self.a.free(off).ok
        self.a.check_invariants()
        assert list(self.a.blocks()) == [(0, self.heap, True)]


TestBuddyMachine = BuddyMachine.TestCase
