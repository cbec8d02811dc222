"""Binary buddy allocator on a simulated byte heap (the paper's MM, Sec. V-D).

The heap is ``heap_bytes = min_block << top`` bytes. A block of order ``k`` is
``min_block << k`` bytes and starts at a multiple of its own size; its buddy is
the other half of its parent. A request takes the smallest order that holds it,
so a 16 B record occupies a whole 64 B block: the paper's ~4x learner inflation.

Metadata, exactly as the C++ ``tinydsm::BuddyAllocator`` stores it
(``BuddyAllocator.meta_layout``)::

    struct BuddyAllocator {
        uint32_t heap;                  /* base address of the heap       */
        uint32_t heap_bytes;            /* min_block << top_order         */
        uint8_t  min_shift;             /* log2(min_block)                */
        uint8_t  top_order;             /* log2(heap_bytes / min_block)   */
        uint16_t free_head[top_order + 1];  /* first free block of each order,
                                               a block index, 0xFFFF = none */
        uint8_t  tree[ceil((2N - 1) / 4)];  /* 2-bit state per tree node   */
    };

Tree nodes are numbered breadth first (root 0, children ``2i+1``, ``2i+2``),
node ``i`` at bits ``2*(i%4)`` of ``tree[i/4]``. A node is a NONE (inside a
larger block), a FREE block, a USED block or SPLIT into its two children.
Free blocks are chained per order in doubly linked lists whose links live in
the first 4 bytes of the free block itself (``FREE_LINK``: block indices in
min-block units), so the links cost no metadata. The cost is therefore, with
``N = heap_bytes / min_block`` leaves and ``L = log2 N``::

    metadata_bytes = align4(10 + 2 (L + 1) + ceil((2N - 1) / 4))

The requested size of each live block is kept in ``ledger`` (a diagnostic of the model's;
the C++ allocator has none) so that ``fragmentation()`` can report internal fragmentation;
it is not part of the metadata count.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator

from ..errors import BudgetError
from ..layout import PTR, UINT8, UINT16, UINT32, Layout, Record
from .result import AllocError, AllocResult, Err, Invariant, InvariantError, Ok

__all__ = [
    "BuddyAllocator", "Fragmentation", "FREE_LINK", "NIL",
    "NODE_NONE", "NODE_FREE", "NODE_USED", "NODE_SPLIT", "MAX_LEAVES",
]

#: Node states (2 bits each in ``tree``).
NODE_NONE, NODE_FREE, NODE_USED, NODE_SPLIT = 0, 1, 2, 3
_STATE_NAMES = ("NONE", "FREE", "USED", "SPLIT")
#: "No block" in a free-list link or head.
NIL = 0xFFFF
#: Block indices are uint16 and NIL is reserved, so at most 2**15 leaves.
MAX_LEAVES = 1 << 15
#: The free-list link stored in the first bytes of every free block.
FREE_LINK = Layout("BuddyFreeLink", [("next", UINT16), ("prev", UINT16)])


def _is_pow2(n: object) -> bool:
    return isinstance(n, int) and not isinstance(n, bool) and n > 0 and n & (n - 1) == 0


@dataclass(frozen=True, kw_only=True)
class Fragmentation:
    """How much of the heap is lost, and why."""

    requested_bytes: int  #: sum of the live requests as asked
    used_bytes: int  #: sum of the live blocks (power-of-two rounded)
    internal_bytes: int  #: used - requested: rounding inside live blocks
    free_bytes: int  #: sum of the free blocks
    largest_free_bytes: int  #: the biggest request that would still succeed
    external: float  #: 1 - largest_free / free (0.0 when nothing is free)


class BuddyAllocator:
    """A buddy heap of ``heap_bytes`` with blocks of ``min_block`` .. ``heap_bytes``.

    ``heap`` and ``meta`` are the byte buffers (e.g. memoryviews of the
    simulated SRAM) holding the heap and the metadata; by default each is a
    fresh bytearray. ``base_address`` is where the heap sits in SRAM, stored in
    the header as the C pointer would be. Invalid settings raise BudgetError
    naming ``memory.buddy_heap_bytes``, ``memory.buddy_min_block`` or
    ``memory.alignment``.
    """

    def __init__(self, heap_bytes: int, min_block: int = 64, alignment: int = 8, *,
                 heap: bytearray | memoryview | None = None,
                 meta: bytearray | memoryview | None = None,
                 base_address: int = 0) -> None:
        self.meta_layout = self.layout_for(heap_bytes, min_block, alignment)
        self.heap_bytes = heap_bytes
        self.min_block = min_block
        self.alignment = alignment
        self.min_shift = min_block.bit_length() - 1
        self.top = (heap_bytes // min_block).bit_length() - 1
        self.leaves = heap_bytes // min_block
        self.nodes = 2 * self.leaves - 1
        if base_address < 0 or base_address % alignment:
            raise ValueError(f"heap base {base_address:#x} is not {alignment}-aligned")
        self.base_address = base_address
        self.heap = bytearray(heap_bytes) if heap is None else heap
        self.meta_buf = bytearray(self.meta_layout.size) if meta is None else meta
        if len(self.heap) != heap_bytes or len(self.meta_buf) != self.meta_layout.size:
            raise ValueError("heap/meta buffers do not match heap_bytes/metadata_bytes()")
        self.meta = Record(self.meta_buf, 0, self.meta_layout)  # type: ignore[arg-type]
        self._tree_off = self.meta_layout.offset("tree")
        #: requested bytes of each live block, by offset (diagnostic, see module doc)
        self.ledger: dict[int, int] = {}
        self.meta.zero()
        self.meta.set("heap", base_address)
        self.meta.set("heap_bytes", heap_bytes)
        self.meta.set("min_shift", self.min_shift)
        self.meta.set("top_order", self.top)
        for k in range(self.top + 1):
            self.meta.set("free_head", NIL, k)
        self.set_node_state(0, NODE_FREE)
        self._push(self.top, 0)

    # -- sizes -----------------------------------------------------------------

    @staticmethod
    def layout_for(heap_bytes: int, min_block: int = 64, alignment: int = 8) -> Layout:
        """The C metadata struct for these settings, after validating them.

        O(1). Raises BudgetError (key ``memory.alignment``,
        ``memory.buddy_min_block`` or ``memory.buddy_heap_bytes``) unless all
        three are powers of two with alignment <= min_block <= heap_bytes,
        min_block >= 4 (a free block holds its link) and at most 2**15 leaves.
        """
        if not _is_pow2(alignment):
            raise BudgetError("memory.alignment", alignment, "must be a power of two")
        if not _is_pow2(min_block):
            raise BudgetError("memory.buddy_min_block", min_block, "must be a power of two")
        if min_block < max(alignment, FREE_LINK.size):
            raise BudgetError("memory.buddy_min_block", min_block,
                              f"must be >= the alignment ({alignment}) and >= "
                              f"{FREE_LINK.size} (a free block holds its list link)")
        if not _is_pow2(heap_bytes):
            raise BudgetError("memory.buddy_heap_bytes", heap_bytes, "must be a power of two")
        if heap_bytes < min_block:
            raise BudgetError("memory.buddy_heap_bytes", heap_bytes,
                              f"must be >= the minimum block ({min_block})")
        leaves = heap_bytes // min_block
        if leaves > MAX_LEAVES:
            raise BudgetError("memory.buddy_heap_bytes", heap_bytes,
                              f"holds {leaves} minimum blocks; at most {MAX_LEAVES} "
                              f"(block indices are uint16)")
        orders = leaves.bit_length()
        return Layout("BuddyAllocator", [
            ("heap", PTR), ("heap_bytes", UINT32), ("min_shift", UINT8), ("top_order", UINT8),
            ("free_head", UINT16, orders), ("tree", UINT8, (2 * leaves - 1 + 3) // 4),
        ])

    def metadata_bytes(self) -> int:
        """Bytes of C metadata (header, free-list heads, node tree). O(1)."""
        return self.meta_layout.size

    def block_bytes(self, nbytes: int) -> int:
        """The block size a request of ``nbytes`` (1..heap_bytes) occupies. O(1)."""
        return self.min_block << self._order_for(nbytes)

    def _order_for(self, nbytes: int) -> int:
        return max(0, (nbytes - 1).bit_length() - self.min_shift)

    # -- raw state access (also the test hooks for corruption) -----------------

    def node_state(self, node: int) -> int:
        """The 2-bit state of tree node ``node``. O(1)."""
        byte = self.meta_buf[self._tree_off + (node >> 2)]
        return (byte >> ((node & 3) * 2)) & 3

    def set_node_state(self, node: int, state: int) -> None:
        """Write a node's 2 bits, unchecked (the allocator's and tests' hook). O(1)."""
        i = self._tree_off + (node >> 2)
        shift = (node & 3) * 2
        self.meta_buf[i] = (self.meta_buf[i] & ~(3 << shift) & 0xFF) | (state << shift)

    def free_head(self, order: int) -> int:
        """First block index on the free list of ``order``, or NIL. O(1)."""
        return self.meta.get("free_head", order)

    def link(self, index: int) -> Record:
        """The free-list link stored in the block at block index ``index``."""
        return Record(self.heap, index << self.min_shift, FREE_LINK)  # type: ignore[arg-type]

    def _node(self, index: int, order: int) -> int:
        depth = self.top - order
        return (1 << depth) - 1 + (index >> order)

    def _push(self, order: int, index: int) -> None:
        head = self.free_head(order)
        lk = self.link(index)
        lk.set("next", head)
        lk.set("prev", NIL)
        if head != NIL:
            self.link(head).set("prev", index)
        self.meta.set("free_head", index, order)

    def _unlink(self, order: int, index: int) -> None:
        lk = self.link(index)
        prev, nxt = lk.get("prev"), lk.get("next")
        if prev == NIL:
            self.meta.set("free_head", nxt, order)
        else:
            self.link(prev).set("next", nxt)
        if nxt != NIL:
            self.link(nxt).set("prev", prev)

    # -- operations --------------------------------------------------------------

    def alloc(self, nbytes: int) -> AllocResult:
        """Allocate a block of at least ``nbytes``; return its offset.

        Takes the first block of the smallest non-empty free list whose order
        is large enough and splits it down, pushing the right halves onto their
        free lists. O(log N). The offset is a multiple of the block size, hence
        of ``min_block`` and ``alignment``. Fails, changing nothing, with
        ZERO_SIZE (nbytes < 1), TOO_LARGE (nbytes > heap_bytes) or
        OUT_OF_MEMORY (no free block of that order or larger).
        """
        if nbytes < 1:
            return Err(AllocError.ZERO_SIZE)
        if nbytes > self.heap_bytes:
            return Err(AllocError.TOO_LARGE)
        want = self._order_for(nbytes)
        order = next((k for k in range(want, self.top + 1) if self.free_head(k) != NIL), None)
        if order is None:
            return Err(AllocError.OUT_OF_MEMORY)
        index = self.free_head(order)
        self._unlink(order, index)
        while order > want:
            self.set_node_state(self._node(index, order), NODE_SPLIT)
            order -= 1
            buddy = index + (1 << order)
            self.set_node_state(self._node(buddy, order), NODE_FREE)
            self._push(order, buddy)
        self.set_node_state(self._node(index, order), NODE_USED)
        offset = index << self.min_shift
        self.ledger[offset] = nbytes
        return Ok(offset)

    def free(self, offset: int) -> AllocResult:
        """Free the live block starting at ``offset`` and coalesce it with free buddies.

        O(log N). Fails, changing nothing, with FOREIGN_OFFSET (outside the
        heap, or inside a live block but not its start), MISALIGNED (not a
        multiple of min_block) or DOUBLE_FREE (the offset lies in a free block).
        """
        if not 0 <= offset < self.heap_bytes:
            return Err(AllocError.FOREIGN_OFFSET)
        if offset % self.min_block:
            return Err(AllocError.MISALIGNED)
        index = offset >> self.min_shift
        node, order = 0, self.top
        while (state := self.node_state(node)) == NODE_SPLIT and order > 0:
            order -= 1
            node = 2 * node + 1 + ((index >> order) & 1)
        start = ((node + 1 - (1 << (self.top - order))) << order)
        if state == NODE_FREE:
            return Err(AllocError.DOUBLE_FREE)
        if state != NODE_USED or start != index:
            return Err(AllocError.FOREIGN_OFFSET)
        del self.ledger[offset]
        self.set_node_state(node, NODE_FREE)
        while order < self.top:
            buddy = index ^ (1 << order)
            buddy_node = self._node(buddy, order)
            if self.node_state(buddy_node) != NODE_FREE:
                break
            self._unlink(order, buddy)
            self.set_node_state(buddy_node, NODE_NONE)
            self.set_node_state(node, NODE_NONE)
            index = min(index, buddy)
            order += 1
            node = (node - 1) >> 1
            self.set_node_state(node, NODE_FREE)
        self._push(order, index)
        return Ok(offset)

    # -- inspection --------------------------------------------------------------

    def blocks(self) -> Iterator[tuple[int, int, bool]]:
        """(offset, size, is_free) of every block in address order. O(N)."""
        stack = [(0, self.top)]
        while stack:
            node, order = stack.pop()
            state = self.node_state(node)
            if state == NODE_SPLIT and order > 0:
                stack.append((2 * node + 2, order - 1))
                stack.append((2 * node + 1, order - 1))
            elif state in (NODE_FREE, NODE_USED):
                index = (node + 1 - (1 << (self.top - order))) << order
                yield index << self.min_shift, self.min_block << order, state == NODE_FREE

    def fragmentation(self) -> Fragmentation:
        """Internal (rounding) and external (free space split up) fragmentation. O(N)."""
        used = free = largest = 0
        for _, size, is_free in self.blocks():
            if is_free:
                free += size
                largest = max(largest, size)
            else:
                used += size
        requested = sum(self.ledger.values())
        return Fragmentation(requested_bytes=requested, used_bytes=used,
                             internal_bytes=used - requested, free_bytes=free,
                             largest_free_bytes=largest,
                             external=1.0 - largest / free if free else 0.0)

    def snapshot(self) -> tuple[bytes, bytes, tuple[tuple[int, int], ...]]:
        """The complete state (metadata, heap bytes, ledger): equal snapshots, equal state."""
        return bytes(self.meta_buf), bytes(self.heap), tuple(sorted(self.ledger.items()))

    def check_invariants(self, *, ledger: bool = True) -> None:
        """Validate the whole state; raise InvariantError at the first inconsistency.

        O(N). Checks the header against the settings; every node of the tree
        (deep ones too) against its parent: children of a SPLIT node are
        blocks or SPLIT, everything below a block is NONE, leaves never SPLIT,
        no two free buddies left uncoalesced, unused tree bits zero; that the
        blocks tile the heap exactly once; that each free list is acyclic,
        doubly linked, holds only FREE blocks of its order and all of them; and
        that the ledger names exactly the USED blocks with a fitting request (unless
        ``ledger`` is False: an image check matches the blocks to the image's records).
        """
        def fail(code: Invariant, msg: str) -> None:
            raise InvariantError(code, f"BuddyAllocator: {msg}")

        m = self.meta
        for field, want in (("heap", self.base_address), ("heap_bytes", self.heap_bytes),
                            ("min_shift", self.min_shift), ("top_order", self.top)):
            if m.get(field) != want:
                fail(Invariant.HEADER, f"header {field} = {m.get(field)}, expected {want}")
        tree_bytes = self.meta_layout.field("tree").count
        for node in range(self.nodes, tree_bytes * 4):
            if self.node_state(node):
                fail(Invariant.UNUSED_TREE_BITS, f"unused tree bits of node slot {node} are set")
        counts = [0] * (self.top + 1)  # FREE nodes per order
        for node in range(self.nodes):
            depth = (node + 1).bit_length() - 1
            order = self.top - depth
            state = self.node_state(node)
            where = f"node {node} (order {order})"
            parent = self.node_state((node - 1) >> 1) if node else NODE_SPLIT
            if parent == NODE_SPLIT and state == NODE_NONE:
                fail(Invariant.NONE_UNDER_SPLIT,
                     f"{where} is NONE under a SPLIT parent" if node else "the root is NONE")
            if parent != NODE_SPLIT and state != NODE_NONE:
                fail(Invariant.BLOCK_UNDER_BLOCK, f"{where} is {_STATE_NAMES[state]} under a "
                     f"{_STATE_NAMES[parent]} parent (must be NONE)")
            if state == NODE_SPLIT:
                if order == 0:
                    fail(Invariant.LEAF_SPLIT, f"{where} is a leaf marked SPLIT")
                if self.node_state(2 * node + 1) == self.node_state(2 * node + 2) == NODE_FREE:
                    fail(Invariant.UNCOALESCED, f"{where} has two FREE children: buddies not coalesced")
            if state == NODE_FREE:
                counts[order] += 1
        covered = [0] * self.leaves
        used_offsets: dict[int, int] = {}
        for offset, size, is_free in self.blocks():
            first = offset >> self.min_shift
            for leaf in range(first, first + (size >> self.min_shift)):
                covered[leaf] += 1
            if not is_free:
                used_offsets[offset] = size
        bad = next((i for i, c in enumerate(covered) if c != 1), None)
        if bad is not None:
            fail(Invariant.TILING, f"min block {bad} is covered {covered[bad]} times, expected once")
        # Each entry is checked in this order: a block of the order, FREE, within the
        # count of FREE blocks, back link. A revisit fails the back link (its first
        # visit had another predecessor) or, after all FREE blocks, the count: so the
        # walk needs no visited set, which the C++ checker cannot allocate.
        for order in range(self.top + 1):
            walked, prev, index = 0, NIL, self.free_head(order)
            while index != NIL:
                if index >= self.leaves or index % (1 << order):
                    fail(Invariant.LIST_INDEX,
                         f"free list {order} holds block index {index}: not a block of order {order}")
                if self.node_state(self._node(index, order)) != NODE_FREE:
                    fail(Invariant.LIST_NOT_FREE,
                         f"free list {order} holds block index {index}, which is not a FREE node")
                if walked == counts[order]:
                    fail(Invariant.LIST_CYCLE, f"free list {order} has a cycle at block index "
                         f"{index}: more entries than the {counts[order]} FREE blocks")
                lk = self.link(index)
                if lk.get("prev") != prev:
                    fail(Invariant.LIST_PREV,
                         f"free list {order}: block {index} prev = {lk.get('prev')}, expected {prev}")
                walked += 1
                prev, index = index, lk.get("next")
            if walked != counts[order]:
                fail(Invariant.LIST_COUNT,
                     f"free list {order} holds {walked} blocks, the tree has {counts[order]} FREE")
        if not ledger:
            return
        if set(self.ledger) != set(used_offsets):
            fail(Invariant.LEDGER, f"ledger offsets {sorted(self.ledger)} != USED blocks {sorted(used_offsets)}")
        for offset, requested in self.ledger.items():
            size = used_offsets[offset]
            if not 1 <= requested <= size or (size > self.min_block and requested <= size // 2):
                fail(Invariant.LEDGER, f"block at {offset:#x} of {size} B holds a request of {requested} B")
