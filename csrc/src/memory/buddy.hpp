// Binary buddy allocator on the image's heap: the paper's MM, Sec. V-D
// (tinydsm/model/memory/buddy.py).
//
// The heap is min_block << top_order bytes; a block of order k is min_block << k bytes and
// starts at a multiple of its size. The whole state is in the image: the header (layout
// BuddyAllocator: heap, heap_bytes, min_shift, top_order, free_head[top_order + 1],
// tree[ceil((2N - 1) / 4)], 2 bits per tree node, breadth first) in the MM region, and the
// doubly linked free lists (BuddyFreeLink: next, prev, block indices, 0xFFFF = none) in the
// first 4 bytes of each free block. The Python ledger (requested sizes) is a diagnostic and
// has no C++ counterpart.
#ifndef TINYDSM_BUDDY_HPP
#define TINYDSM_BUDDY_HPP

#include <stdint.h>

#include "image.hpp"
#include "result.hpp"

namespace tinydsm {

/// Node states, 2 bits each in `tree`.
constexpr uint8_t NODE_NONE = 0;
constexpr uint8_t NODE_FREE = 1;
constexpr uint8_t NODE_USED = 2;
constexpr uint8_t NODE_SPLIT = 3;
/// "No block" in a free-list link or head.
constexpr uint16_t NIL = 0xFFFF;
/// Block indices are uint16 and NIL is reserved: at most 2^15 leaves.
constexpr uint32_t MAX_LEAVES = 1u << 15;

/// Header field offsets (the fixed part of layout BuddyAllocator).
constexpr uint32_t BUDDY_HEAP = 0;
constexpr uint32_t BUDDY_HEAP_BYTES = 4;
constexpr uint32_t BUDDY_MIN_SHIFT = 8;
constexpr uint32_t BUDDY_TOP_ORDER = 9;
constexpr uint32_t BUDDY_FREE_HEAD = 10;
/// Free-list link field offsets inside a free block (layout BuddyFreeLink).
constexpr uint32_t FREE_LINK_NEXT = 0;
constexpr uint32_t FREE_LINK_PREV = 2;
constexpr uint32_t FREE_LINK_BYTES = 4;

/// Offset of `tree` in the header of a heap of 2^top_order leaves. O(1).
constexpr uint32_t buddy_tree_offset(uint32_t top_order) { return BUDDY_FREE_HEAD + 2u * (top_order + 1u); }

/// Bytes of `tree` for `leaves` leaves: 2 bits for each of the 2N - 1 nodes. O(1).
constexpr uint32_t buddy_tree_bytes(uint32_t leaves) { return (2u * leaves - 1u + 3u) / 4u; }

/// Bytes of the header for a heap of 2^top_order leaves (the struct is 4-aligned). O(1).
constexpr uint32_t buddy_meta_bytes(uint32_t top_order) {
    return (buddy_tree_offset(top_order) + buddy_tree_bytes(1u << top_order) + 3u) & ~3u;
}

/// A buddy heap's settings and placement (a row of the region plan).
struct BuddySpec {
    uint32_t meta;        ///< image offset of the header (4-aligned)
    uint32_t heap;        ///< image offset of the heap (alignment-aligned); the header's `heap`
    uint32_t heap_bytes;  ///< min_block << top_order
    uint32_t min_block;   ///< the smallest block, a power of two >= max(alignment, 4)
    uint32_t alignment;   ///< a power of two
};

class BuddyAllocator {
public:
    /// Validate the settings alone, in layout_for's order: ALIGNMENT (not a power of two),
    /// MIN_BLOCK (not a power of two, or below max(alignment, 4)), HEAP_BYTES (not a power
    /// of two, below min_block, or over 2^15 blocks). O(1). Returns SpecError::OK when valid.
    static constexpr SpecError check_settings(uint32_t heap_bytes, uint32_t min_block, uint32_t alignment) {
        if (!is_pow2(alignment)) {
            return SpecError::ALIGNMENT;
        }
        if (!is_pow2(min_block) || min_block < alignment || min_block < FREE_LINK_BYTES) {
            return SpecError::MIN_BLOCK;
        }
        if (!is_pow2(heap_bytes) || heap_bytes < min_block || heap_bytes / min_block > MAX_LEAVES) {
            return SpecError::HEAP_BYTES;
        }
        return SpecError::OK;
    }

    /// `check_settings`, then the placement in an image of `image_bytes`: PLACEMENT when the
    /// header or heap leaves the image, the header is not 4-aligned, the heap not
    /// alignment-aligned, or the two overlap. O(log heap_bytes).
    static constexpr SpecError check_spec(uint32_t image_bytes, const BuddySpec& spec) {
        TINYDSM_TRY(check_settings(spec.heap_bytes, spec.min_block, spec.alignment));
        const uint32_t meta_bytes = buddy_meta_bytes(log2_pow2(spec.heap_bytes / spec.min_block));
        const bool disjoint = static_cast<uint64_t>(spec.meta) + meta_bytes <= spec.heap ||
                              static_cast<uint64_t>(spec.heap) + spec.heap_bytes <= spec.meta;
        if (spec.meta % 4u != 0 || spec.heap % spec.alignment != 0 || !disjoint ||
            !image_holds(image_bytes, spec.meta, meta_bytes) || !image_holds(image_bytes, spec.heap, spec.heap_bytes)) {
            return SpecError::PLACEMENT;
        }
        return SpecError::OK;
    }

    /// Validate `spec` against `image` (`check_spec`) and bind to it, leaving the image as it
    /// is. O(log heap_bytes). On failure returns the SpecError, `out` unchanged.
    static SpecError attach(Image image, const BuddySpec& spec, BuddyAllocator& out);

    /// `attach`, then format the header: one FREE block of the top order (the Python
    /// constructor; the heap bytes other than that block's link are left as they are).
    /// O(heap_bytes / min_block) for zeroing the tree. Fails as `attach`, writing nothing.
    static SpecError init(Image image, const BuddySpec& spec, BuddyAllocator& out);

    /// Allocate a block of at least `nbytes`; its offset from the heap is a multiple of its
    /// size, hence of min_block and the alignment. Takes the first block of the smallest
    /// non-empty free list of a large enough order and splits it down, pushing the right
    /// halves. O(log N). Fails, changing nothing, with ZERO_SIZE (nbytes = 0), TOO_LARGE
    /// (nbytes > heap_bytes) or OUT_OF_MEMORY; with CORRUPT (possibly after some changes)
    /// when a free-list index read from the image is out of range.
    AllocResult alloc(uint32_t nbytes);

    /// Free the live block starting at `offset` and coalesce it with free buddies. O(log N).
    /// Fails, changing nothing, with FOREIGN_OFFSET (outside the heap, or not the start of a
    /// live block), MISALIGNED (not a multiple of min_block) or DOUBLE_FREE (inside a free
    /// block); CORRUPT as for alloc.
    AllocResult free(uint32_t offset);

    /// The block size a request of nbytes (1..heap_bytes) occupies; heap_bytes for a larger
    /// one. O(log N).
    uint32_t block_bytes(uint32_t nbytes) const { return spec_.min_block << order_for(nbytes); }

    /// The 2-bit state of tree node `node` (< 4 * tree bytes). O(1).
    uint8_t node_state(uint32_t node) const;

    /// Write a node's 2 bits, unchecked: the allocator's own hook, and the tests'. O(1).
    void set_node_state(uint32_t node, uint8_t state);

    /// The first block index on the free list of `order` (<= top_order), or NIL. O(1).
    uint16_t free_head(uint32_t order) const;

    /// Validate the whole state, as the Python checker does, in the same order, without
    /// memory of its own: the header against the spec (HEADER); unused tree bits zero
    /// (UNUSED_TREE_BITS); every node against its parent (NONE_UNDER_SPLIT,
    /// BLOCK_UNDER_BLOCK), no SPLIT leaf (LEAF_SPLIT), no two FREE buddies (UNCOALESCED);
    /// then each free list: blocks of its order (LIST_INDEX), FREE (LIST_NOT_FREE), no more
    /// than the tree's FREE blocks of the order (LIST_CYCLE), back links (LIST_PREV), all of
    /// them (LIST_COUNT). The blocks then tile the heap, which the Python checker also
    /// checks directly. O(N); reads only. Returns Invariant::OK when all hold.
    Invariant check_invariants() const;

    uint32_t leaves() const { return leaves_; }
    uint8_t top_order() const { return top_; }

private:
    uint8_t order_for(uint32_t nbytes) const;
    uint32_t node_of(uint32_t index, uint32_t order) const;
    uint8_t* link(uint32_t index) const { return heap_ + (index << min_shift_); }
    void set_free_head(uint32_t order, uint16_t index);
    bool push(uint32_t order, uint32_t index);
    bool unlink(uint32_t order, uint32_t index);

    uint8_t* meta_ = nullptr;
    uint8_t* heap_ = nullptr;
    BuddySpec spec_{};
    uint32_t leaves_ = 0;
    uint32_t nodes_ = 0;
    uint32_t tree_off_ = 0;
    uint8_t min_shift_ = 0;
    uint8_t top_ = 0;
};

}  // namespace tinydsm

#endif
