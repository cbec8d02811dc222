"""The C++ buddy heap (csrc/src/memory/buddy.cpp) against tinydsm/model/memory/buddy.py: the same
operations give the same offsets and codes and leave the same image (header, tree and the
free-list links inside the heap), and the C++ checker names the same broken rule as the
Python one on the same corrupted image, deep corruption included."""

from __future__ import annotations

from typing import Callable

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, precondition, rule

from tinydsm.model.errors import BudgetError
from tinydsm.model.layout import align_up
from tests.csrc.codes import code_of, py_check
from tinydsm.model.memory import AllocError, BuddyAllocator, Invariant
from tinydsm.model.memory.buddy import NIL, NODE_FREE, NODE_SPLIT, NODE_USED

GUARD = 8  #: bytes after the heap that nothing may touch
#: tinydsm::AllocError::CORRUPT: C++ only, an index read from a corrupt image is out of range.
CORRUPT = 8
#: Codes only the Python checker has (it also checks the tiling and its ledger directly).
PYTHON_ONLY = {Invariant.TILING, Invariant.LEDGER}




class Pair:
    """One buddy heap on each side: header at 0, heap after it, a guard after the heap."""

    def __init__(self, native, heap_bytes: int, min_block: int = 64, alignment: int = 8) -> None:
        self.ffi, self.lib = native.ffi, native.lib
        meta_bytes = BuddyAllocator.layout_for(heap_bytes, min_block, alignment).size
        self.heap = align_up(meta_bytes, max(alignment, 8))
        self.size = self.heap + heap_bytes + GUARD
        self.py_image = bytearray(self.size)
        self.c_image = bytearray(self.size)
        view = memoryview(self.py_image)
        self.py = BuddyAllocator(heap_bytes, min_block, alignment, meta=view[:meta_bytes],
                                 heap=view[self.heap:self.heap + heap_bytes], base_address=self.heap)
        self.spec = self.ffi.new("dsm_buddy_spec *", dict(meta=0, heap=self.heap, heap_bytes=heap_bytes,
                                                          min_block=min_block, alignment=alignment))
        self.buf = self.ffi.from_buffer("uint8_t[]", self.c_image)
        assert self.lib.dsm_buddy_init(self.buf, self.size, self.spec) == 0

    def alloc(self, n: int) -> int:
        out = self.ffi.new("uint32_t *", 0xDEAD)
        c = self.lib.dsm_buddy_alloc(self.buf, self.size, self.spec, n, out)
        py = self.py.alloc(n)
        assert c == code_of(py), (n, c, py)
        assert out[0] == (py.offset if py.ok else 0xDEAD)
        return c

    def free(self, off: int) -> int:
        c = self.lib.dsm_buddy_free(self.buf, self.size, self.spec, off)
        assert c == code_of(self.py.free(off)), off
        return c

    def c_check(self, image: bytearray | None = None) -> int:
        buf = self.buf if image is None else self.ffi.from_buffer("uint8_t[]", image)
        return self.lib.dsm_buddy_check(buf, self.size, self.spec)

    def same(self) -> None:
        assert self.c_image == self.py_image
        assert self.c_image[-GUARD:] == bytes(GUARD)


class BuddyEquality(RuleBasedStateMachine):
    """Drawn sizes, frees of live, freed, foreign and misaligned offsets, on drawn geometries."""

    native = None  # set by the autouse fixture

    @initialize(min_shift=st.integers(2, 6), top=st.integers(0, 6), align_shift=st.integers(0, 3))
    def setup(self, min_shift, top, align_shift):
        self.min_block = 1 << min_shift
        self.heap_bytes = self.min_block << top
        self.pair = Pair(self.native, self.heap_bytes, self.min_block, min(1 << align_shift, self.min_block))
        self.live: list[int] = []
        self.freed: list[int] = []

    @rule(data=st.data())
    def alloc(self, data):
        n = data.draw(st.integers(0, self.heap_bytes + self.min_block))
        before = len(self.pair.py.ledger)
        self.pair.alloc(n)
        if len(self.pair.py.ledger) > before:
            self.live = sorted(self.pair.py.ledger)

    @precondition(lambda self: self.live)
    @rule(data=st.data())
    def free_live(self, data):
        off = data.draw(st.sampled_from(self.live))
        assert self.pair.free(off) == 0
        self.live.remove(off)
        self.freed.append(off)

    @rule(data=st.data())
    def free_any(self, data):
        offsets = st.integers(0, self.heap_bytes + self.min_block)
        if self.freed:
            offsets = offsets | st.sampled_from(self.freed)
        off = data.draw(offsets)
        if self.pair.free(off) == 0:
            self.live.remove(off)
            self.freed.append(off)

    @invariant()
    def same_image_and_both_consistent(self):
        if not hasattr(self, "pair"):
            return
        self.pair.same()
        self.pair.py.check_invariants()
        assert self.pair.c_check() == 0


TestBuddyEquality = BuddyEquality.TestCase
TestBuddyEquality.settings = settings(stateful_step_count=30)


@pytest.fixture(autouse=True)
def _bind_native(native):
    BuddyEquality.native = native


# --- settings ---------------------------------------------------------------------------------

KEYS = {16: "memory.alignment", 17: "memory.buddy_min_block", 18: "memory.buddy_heap_bytes"}


@given(st.integers(0, 1 << 24) | st.sampled_from([1 << 21, 1 << 22, 1 << 31]),
       st.sampled_from([0, 1, 2, 3, 4, 8, 12, 48, 64, 128]), st.sampled_from([0, 1, 2, 4, 8, 12, 16, 64]))
def test_settings_are_refused_for_the_key_python_names(native, heap, block, align):
    try:
        size = BuddyAllocator.layout_for(heap, block, align).size
        key = None
    except BudgetError as exc:
        size, key = 0, exc.key
    assert native.lib.dsm_buddy_meta_bytes(heap, block, align) == size
    spec = native.ffi.new("dsm_buddy_spec *", dict(meta=0, heap=1 << 24, heap_bytes=heap, min_block=block,
                                                   alignment=align))
    code = native.lib.dsm_buddy_validate(0xFFFFFFFF, spec)
    assert KEYS.get(code) == key and (code == 0) == (key is None)


@pytest.mark.parametrize("meta, heap", [(2, 64), (0, 4), (0, 16), (0, 1 << 20), (64, 32), (0xFFFFFFFC, 64)])
def test_a_bad_placement_is_refused_and_writes_nothing(native, meta, heap):
    # A 1 KiB heap of 64 B blocks has a 28 B header; the image holds 2 KiB.
    image = bytearray(2048)
    spec = native.ffi.new("dsm_buddy_spec *", dict(meta=meta, heap=heap, heap_bytes=1024, min_block=64,
                                                   alignment=8))
    buf = native.ffi.from_buffer("uint8_t[]", image)
    assert native.lib.dsm_buddy_init(buf, len(image), spec) == 19
    assert native.lib.dsm_buddy_alloc(buf, len(image), spec, 8, native.ffi.new("uint32_t *")) == 19
    assert image == bytearray(2048)


# --- the checkers agree on corruption ---------------------------------------------------------


def node_at(a: BuddyAllocator, offset: int, order: int) -> int:
    return a._node(offset // a.min_block, order)


def fresh(native) -> Pair:
    """A 1 KiB heap (16 leaves, 31 nodes) with a few live and free blocks."""
    p = Pair(native, 1024)
    for n in (64, 256, 16):
        assert p.alloc(n) == 0
    return p


def six_blocks_two_freed(native) -> Pair:
    """Six 64 B blocks allocated, the second and fourth freed: free list 0 holds two."""
    p = Pair(native, 1024)
    for _ in range(6):
        p.alloc(64)
    p.free(64)
    p.free(192)
    return p


def tiny(native) -> Pair:
    """A 128 B heap with its first 64 B block live: root SPLIT, leaf 1 FREE on list 0."""
    p = Pair(native, 128)
    p.alloc(64)
    return p


def large(native) -> Pair:
    """A 64 KiB heap (1,024 leaves) with one live block: the deepest nodes are far from it."""
    p = Pair(native, 1 << 16)
    p.alloc(64)
    return p


def uncoalesced(p: Pair) -> None:
    """Leaf 0 FREE and listed, as a free() that forgot to coalesce would leave it."""
    p.py.set_node_state(node_at(p.py, 0, 0), NODE_FREE)
    p.py._push(0, 0)


def cycle(p: Pair) -> None:
    head = p.py.free_head(0)
    p.py.link(p.py.link(head).get("next")).set("next", head)


def broken_back_link(p: Pair) -> None:
    p.py.link(p.py.link(p.py.free_head(0)).get("next")).set("prev", NIL)


def set_node(offset: int, order: int, state: int) -> Callable[[Pair], None]:
    return lambda p: p.py.set_node_state(node_at(p.py, offset, order), state)


CORRUPTIONS: dict[str, tuple[Callable[..., Pair], Callable[[Pair], None], Invariant]] = {
    "leaf under a used block": (fresh, set_node(256 + 192, 0, NODE_FREE), Invariant.BLOCK_UNDER_BLOCK),
    "split cleared on an interior node": (fresh, set_node(0, 2, NODE_USED), Invariant.BLOCK_UNDER_BLOCK),
    "split set on a free block": (fresh, set_node(512, 3, NODE_SPLIT), Invariant.NONE_UNDER_SPLIT),
    "leaf marked split": (tiny, set_node(0, 0, NODE_SPLIT), Invariant.LEAF_SPLIT),
    "uncoalesced buddies": (tiny, uncoalesced, Invariant.UNCOALESCED),
    "link to a used block": (fresh, lambda p: p.py.link(p.py.free_head(1)).set("next", 0), Invariant.LIST_NOT_FREE),
    "broken back link": (six_blocks_two_freed, broken_back_link, Invariant.LIST_PREV),
    "free-list cycle": (six_blocks_two_freed, cycle, Invariant.LIST_CYCLE),
    "free block missing from its list": (fresh, lambda p: p.py.meta.set("free_head", NIL, 3), Invariant.LIST_COUNT),
    "free head out of range": (fresh, lambda p: p.py.meta.set("free_head", 999, 0), Invariant.LIST_INDEX),
    "misaligned free head": (fresh, lambda p: p.py.meta.set("free_head", 5, 3), Invariant.LIST_INDEX),
    "corrupt header": (fresh, lambda p: p.py.meta.set("heap_bytes", 2048), Invariant.HEADER),
    "bits past the last node": (fresh, lambda p: p.py.set_node_state(31, NODE_USED), Invariant.UNUSED_TREE_BITS),
    "the deepest node of a large heap": (large, lambda p: p.py.set_node_state(p.py.nodes - 1, NODE_USED),
                                         Invariant.BLOCK_UNDER_BLOCK),
}


@pytest.mark.parametrize("name", CORRUPTIONS)
def test_the_cpp_checker_catches_what_the_python_checker_catches(native, name):
    make, corrupt, code = CORRUPTIONS[name]
    p = make(native)
    p.same()
    assert p.c_check() == 0
    corrupt(p)
    assert py_check(p.py) == code
    assert p.c_check(p.py_image) == code


@st.composite
def corrupted(draw):
    """A reachable state, then a few bits of its header, tree, free heads or links flipped."""
    sizes = draw(st.lists(st.integers(1, 300), max_size=8))
    frees = draw(st.lists(st.integers(0, 7), max_size=4))
    meta_bytes = BuddyAllocator.layout_for(1024, 64, 8).size
    links = st.builds(lambda block, byte: 32 + 64 * block + byte, st.integers(0, 15), st.integers(0, 3))
    spots = st.one_of(st.integers(10, meta_bytes - 1), links, st.integers(0, 9))  # heads+tree | links | header
    flips = draw(st.lists(st.tuples(spots, st.integers(0, 7)), min_size=1, max_size=3))
    return sizes, frees, flips


@given(corrupted())
def test_the_checkers_agree_on_drawn_corruptions(native, case):
    sizes, frees, flips = case
    p = Pair(native, 1024)
    assert p.heap == 32
    for n in sizes:
        p.alloc(n)
    live = sorted(p.py.ledger)
    for i in frees:
        if live:
            p.free(live[i % len(live)])
    for spot, bit in flips:
        p.py_image[spot] ^= 1 << bit
    py_code = py_check(p.py)
    if py_code in PYTHON_ONLY:  # the tree is consistent but no longer what the ledger says
        assert p.c_check(p.py_image) == 0
        return
    assert p.c_check(p.py_image) == py_code
    # The runtime works on the corrupt image with return codes only: no fault, no overrun
    # (the sanitizer build runs this too), and the guard after the heap is never touched.
    p.c_image[:] = p.py_image
    codes = {0, CORRUPT, *map(int, AllocError)}
    out = p.ffi.new("uint32_t *")
    for n in (64, 1, 300, 1024):
        assert p.lib.dsm_buddy_alloc(p.buf, p.size, p.spec, n, out) in codes
    for off in range(0, 1024, 64):
        assert p.lib.dsm_buddy_free(p.buf, p.size, p.spec, off) in codes
    assert p.c_image[-GUARD:] == bytes(GUARD)
