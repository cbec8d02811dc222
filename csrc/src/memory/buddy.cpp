#include "memory/buddy.hpp"

namespace tinydsm {

namespace {

/// True for NIL or an index of one of `leaves` blocks: safe to follow.
inline bool linkable(uint32_t index, uint32_t leaves) { return index == NIL || index < leaves; }

}  // namespace

SpecError BuddyAllocator::attach(Image image, const BuddySpec& spec, BuddyAllocator& out) {
    TINYDSM_TRY(check_spec(image.bytes, spec));
    out.meta_ = image.data + spec.meta;
    out.heap_ = image.data + spec.heap;
    out.spec_ = spec;
    out.min_shift_ = log2_pow2(spec.min_block);
    out.top_ = log2_pow2(spec.heap_bytes / spec.min_block);
    out.leaves_ = 1u << out.top_;
    out.nodes_ = 2u * out.leaves_ - 1u;
    out.tree_off_ = buddy_tree_offset(out.top_);
    return SpecError::OK;
}

SpecError BuddyAllocator::init(Image image, const BuddySpec& spec, BuddyAllocator& out) {
    TINYDSM_TRY(attach(image, spec, out));
    const uint32_t meta_bytes = buddy_meta_bytes(out.top_);
    for (uint32_t i = 0; i < meta_bytes; ++i) {
        out.meta_[i] = 0;
    }
    store_u32(out.meta_ + BUDDY_HEAP, spec.heap);
    store_u32(out.meta_ + BUDDY_HEAP_BYTES, spec.heap_bytes);
    store_u8(out.meta_ + BUDDY_MIN_SHIFT, out.min_shift_);
    store_u8(out.meta_ + BUDDY_TOP_ORDER, out.top_);
    for (uint32_t k = 0; k <= out.top_; ++k) {
        out.set_free_head(k, NIL);
    }
    out.set_node_state(0, NODE_FREE);
    out.push(out.top_, 0);  // the head is NIL: cannot fail
    return SpecError::OK;
}

uint8_t BuddyAllocator::order_for(uint32_t nbytes) const {
    // The smallest k with min_block << k >= nbytes (Python: bit_length(nbytes - 1) - min_shift),
    // capped at top_order so that no request can shift past the heap size.
    uint8_t k = 0;
    while (k < top_ && (spec_.min_block << k) < nbytes) {
        ++k;
    }
    return k;
}

// -- raw state --------------------------------------------------------------------------

uint8_t BuddyAllocator::node_state(uint32_t node) const {
    const uint8_t byte = meta_[tree_off_ + (node >> 2)];
    return static_cast<uint8_t>((byte >> ((node & 3u) * 2u)) & 3u);
}

void BuddyAllocator::set_node_state(uint32_t node, uint8_t state) {
    uint8_t& byte = meta_[tree_off_ + (node >> 2)];
    const uint32_t shift = (node & 3u) * 2u;
    byte = static_cast<uint8_t>((byte & ~(3u << shift)) | ((state & 3u) << shift));
}

uint16_t BuddyAllocator::free_head(uint32_t order) const {
    return load_u16(meta_ + BUDDY_FREE_HEAD + 2u * order);
}

void BuddyAllocator::set_free_head(uint32_t order, uint16_t index) {
    store_u16(meta_ + BUDDY_FREE_HEAD + 2u * order, index);
}

uint32_t BuddyAllocator::node_of(uint32_t index, uint32_t order) const {
    return (1u << (top_ - order)) - 1u + (index >> order);
}

bool BuddyAllocator::push(uint32_t order, uint32_t index) {
    const uint16_t head = free_head(order);
    if (!linkable(head, leaves_)) {
        return false;
    }
    uint8_t* lk = link(index);
    store_u16(lk + FREE_LINK_NEXT, head);
    store_u16(lk + FREE_LINK_PREV, NIL);
    if (head != NIL) {
        store_u16(link(head) + FREE_LINK_PREV, static_cast<uint16_t>(index));
    }
    set_free_head(order, static_cast<uint16_t>(index));
    return true;
}

bool BuddyAllocator::unlink(uint32_t order, uint32_t index) {
    const uint8_t* lk = link(index);
    const uint16_t prev = load_u16(lk + FREE_LINK_PREV);
    const uint16_t next = load_u16(lk + FREE_LINK_NEXT);
    if (!linkable(prev, leaves_) || !linkable(next, leaves_)) {
        return false;
    }
    if (prev == NIL) {
        set_free_head(order, next);
    } else {
        store_u16(link(prev) + FREE_LINK_NEXT, next);
    }
    if (next != NIL) {
        store_u16(link(next) + FREE_LINK_PREV, prev);
    }
    return true;
}

// -- operations -------------------------------------------------------------------------

AllocResult BuddyAllocator::alloc(uint32_t nbytes) {
    if (nbytes < 1) {
        return AllocResult::failure(AllocError::ZERO_SIZE);
    }
    if (nbytes > spec_.heap_bytes) {
        return AllocResult::failure(AllocError::TOO_LARGE);
    }
    const uint8_t want = order_for(nbytes);
    uint32_t order = want;
    while (order <= top_ && free_head(order) == NIL) {
        ++order;
    }
    if (order > top_) {
        return AllocResult::failure(AllocError::OUT_OF_MEMORY);
    }
    const uint32_t index = free_head(order);
    if (index >= leaves_ || index % (1u << order) != 0 || !unlink(order, index)) {
        return AllocResult::failure(AllocError::CORRUPT);
    }
    while (order > want) {
        set_node_state(node_of(index, order), NODE_SPLIT);
        --order;
        const uint32_t buddy = index + (1u << order);
        set_node_state(node_of(buddy, order), NODE_FREE);
        if (!push(order, buddy)) {
            return AllocResult::failure(AllocError::CORRUPT);
        }
    }
    set_node_state(node_of(index, order), NODE_USED);
    return AllocResult::success(index << min_shift_);
}

AllocResult BuddyAllocator::free(uint32_t offset) {
    if (offset >= spec_.heap_bytes) {
        return AllocResult::failure(AllocError::FOREIGN_OFFSET);
    }
    if (offset % spec_.min_block != 0) {
        return AllocResult::failure(AllocError::MISALIGNED);
    }
    uint32_t index = offset >> min_shift_;
    uint32_t node = 0;
    uint32_t order = top_;
    uint8_t state = node_state(node);
    while (state == NODE_SPLIT && order > 0) {
        --order;
        node = 2u * node + 1u + ((index >> order) & 1u);
        state = node_state(node);
    }
    const uint32_t start = (node + 1u - (1u << (top_ - order))) << order;
    if (state == NODE_FREE) {
        return AllocResult::failure(AllocError::DOUBLE_FREE);
    }
    if (state != NODE_USED || start != index) {
        return AllocResult::failure(AllocError::FOREIGN_OFFSET);
    }
    set_node_state(node, NODE_FREE);
    while (order < top_) {
        const uint32_t buddy = index ^ (1u << order);
        const uint32_t buddy_node = node_of(buddy, order);
        if (node_state(buddy_node) != NODE_FREE) {
            break;
        }
        if (!unlink(order, buddy)) {
            return AllocResult::failure(AllocError::CORRUPT);
        }
        set_node_state(buddy_node, NODE_NONE);
        set_node_state(node, NODE_NONE);
        index = index < buddy ? index : buddy;
        ++order;
        node = (node - 1u) >> 1;
        set_node_state(node, NODE_FREE);
    }
    if (!push(order, index)) {
        return AllocResult::failure(AllocError::CORRUPT);
    }
    return AllocResult::success(offset);
}

// -- the checker ------------------------------------------------------------------------

Invariant BuddyAllocator::check_invariants() const {
    if (load_u32(meta_ + BUDDY_HEAP) != spec_.heap || load_u32(meta_ + BUDDY_HEAP_BYTES) != spec_.heap_bytes ||
        load_u8(meta_ + BUDDY_MIN_SHIFT) != min_shift_ || load_u8(meta_ + BUDDY_TOP_ORDER) != top_) {
        return Invariant::HEADER;
    }
    const uint32_t slots = 4u * buddy_tree_bytes(leaves_);
    for (uint32_t node = nodes_; node < slots; ++node) {
        if (node_state(node) != NODE_NONE) {
            return Invariant::UNUSED_TREE_BITS;
        }
    }
    uint32_t counts[16] = {};  // FREE nodes per order; top_order <= 15
    uint32_t order = top_;
    uint32_t next_depth_start = 1;  // first node of the next depth: 2^(depth + 1) - 1
    for (uint32_t node = 0; node < nodes_; ++node) {
        if (node == next_depth_start) {
            --order;
            next_depth_start = 2u * next_depth_start + 1u;
        }
        const uint8_t state = node_state(node);
        const uint8_t parent = node != 0 ? node_state((node - 1u) >> 1) : NODE_SPLIT;
        if (parent == NODE_SPLIT && state == NODE_NONE) {
            return Invariant::NONE_UNDER_SPLIT;
        }
        if (parent != NODE_SPLIT && state != NODE_NONE) {
            return Invariant::BLOCK_UNDER_BLOCK;
        }
        if (state == NODE_SPLIT) {
            if (order == 0) {
                return Invariant::LEAF_SPLIT;
            }
            if (node_state(2u * node + 1u) == NODE_FREE && node_state(2u * node + 2u) == NODE_FREE) {
                return Invariant::UNCOALESCED;
            }
        }
        if (state == NODE_FREE) {
            ++counts[order];
        }
    }
    // A revisit fails the back link (its first visit had another predecessor) or, once every
    // FREE block of the order was seen, the count: no visited set is needed.
    for (uint32_t k = 0; k <= top_; ++k) {
        uint32_t walked = 0;
        uint32_t prev = NIL;
        uint32_t index = free_head(k);
        while (index != NIL) {
            if (index >= leaves_ || index % (1u << k) != 0) {
                return Invariant::LIST_INDEX;
            }
            if (node_state(node_of(index, k)) != NODE_FREE) {
                return Invariant::LIST_NOT_FREE;
            }
            if (walked == counts[k]) {
                return Invariant::LIST_CYCLE;
            }
            const uint8_t* lk = link(index);
            if (load_u16(lk + FREE_LINK_PREV) != prev) {
                return Invariant::LIST_PREV;
            }
            ++walked;
            prev = index;
            index = load_u16(lk + FREE_LINK_NEXT);
        }
        if (walked != counts[k]) {
            return Invariant::LIST_COUNT;
        }
    }
    return Invariant::OK;
}

}  // namespace tinydsm
