#include "memory/regions.hpp"

namespace tinydsm {

StepError MemoryMap::init() {
    for (uint32_t a = 0; a < plan_->n_arenas; ++a) {
        ArenaAllocator arena;
        if (ArenaAllocator::init(image_, plan_->arenas[a], arena) != SpecError::OK) {
            return StepError::CORRUPT;
        }
    }
    if (plan_->has_buddy != 0u) {
        BuddyAllocator b;
        if (BuddyAllocator::init(image_, plan_->buddy, b) != SpecError::OK) {
            return StepError::CORRUPT;
        }
    }
    store_u32(image_.data + plan_->stats + STATS_IN_USE, plan_->mm_bytes);
    store_u32(image_.data + plan_->stats + STATS_PEAK, plan_->mm_bytes);
    return StepError::OK;
}

// MemoryMap._set_slot: compact keeps a live bit per learner slot; paper has none.
void MemoryMap::set_slot(const PlannedRecord& r, bool live) {
    if (plan_->slots == NO_PLAN || r.slot == NO_SLOT || r.slot >= plan_->n_slots) {
        return;
    }
    uint8_t* word = image_.data + plan_->slots + 4u * (r.slot / 32u);
    const uint32_t bit = 1u << (r.slot % 32u);
    store_u32(word, live ? (load_u32(word) | bit) : (load_u32(word) & ~bit));
}

uint32_t MemoryMap::used_bytes(const PlannedRecord& r) const {
    const uint8_t a = plan_->arena_of[static_cast<uint8_t>(r.module)];
    if (a == NO_ARENA) {
        BuddyAllocator b;
        (void)BuddyAllocator::attach(image_, plan_->buddy, b);  // checked by attach
        return b.block_bytes(r.size);
    }
    return static_cast<uint32_t>(align_up(r.size, plan_->arenas[a].alignment));
}

// MemoryMap._take: the heap modules of `paper` go to the buddy heap, the rest to their arena.
StepError MemoryMap::take(const PlannedRecord& r, uint32_t* addr, uint32_t* used) {
    const uint8_t a = plan_->arena_of[static_cast<uint8_t>(r.module)];
    AllocResult res = AllocResult::failure(AllocError::CORRUPT);
    uint32_t base = 0;
    if (a == NO_ARENA) {
        BuddyAllocator b;
        if (plan_->has_buddy == 0u || BuddyAllocator::attach(image_, plan_->buddy, b) != SpecError::OK) {
            return StepError::CORRUPT;
        }
        res = b.alloc(r.size);
        base = plan_->buddy.heap;
    } else {
        ArenaAllocator arena;
        if (a >= plan_->n_arenas || ArenaAllocator::attach(image_, plan_->arenas[a], arena) != SpecError::OK) {
            return StepError::CORRUPT;
        }
        res = arena.alloc(r.size);
        base = plan_->arenas[a].base;
    }
    // a refusal cannot happen for the plan the map was sized from: the image's headers lie
    const uint64_t end = static_cast<uint64_t>(base) + res.offset + r.size;
    if (!res.ok() || end > image_.bytes) {
        return StepError::CORRUPT;
    }
    *addr = base + res.offset;
    *used = used_bytes(r);
    return StepError::OK;
}

// MemoryMap._hold: the record is zeroed, its bytes as allocated counted, the peak kept.
void MemoryMap::hold(uint32_t addr, uint32_t size, uint32_t used) {
    for (uint32_t k = 0; k < size; ++k) {
        image_.data[addr + k] = 0;
    }
    uint8_t* stats = image_.data + plan_->stats;
    const uint32_t in_use = load_u32(stats + STATS_IN_USE) + used;  // uint32 as the record is
    store_u32(stats + STATS_IN_USE, in_use);
    if (in_use > load_u32(stats + STATS_PEAK)) {
        store_u32(stats + STATS_PEAK, in_use);
    }
}

StepError MemoryMap::alloc(uint32_t r, uint32_t* addr) {
    if (r >= plan_->n_records) {
        return StepError::CORRUPT;
    }
    const PlannedRecord& rec = plan_->records[r];
    uint32_t used = 0;
    TINYDSM_TRY(take(rec, addr, &used));
    set_slot(rec, true);
    hold(*addr, rec.size, used);
    return StepError::OK;
}

StepError MemoryMap::release(uint32_t r, uint32_t addr) {
    if (r >= plan_->n_records || plan_->records[r].releasable == 0u || plan_->resource_balancing == 0u) {
        return StepError::CORRUPT;
    }
    const PlannedRecord& rec = plan_->records[r];
    if (plan_->has_buddy != 0u) {
        BuddyAllocator b;
        if (BuddyAllocator::attach(image_, plan_->buddy, b) != SpecError::OK || addr < plan_->buddy.heap ||
            !b.free(addr - plan_->buddy.heap).ok()) {
            return StepError::CORRUPT;
        }
    }
    set_slot(rec, false);
    uint8_t* stats = image_.data + plan_->stats;
    store_u32(stats + STATS_IN_USE, load_u32(stats + STATS_IN_USE) - used_bytes(rec));
    return StepError::OK;
}

StepError MemoryMap::reacquire(uint32_t r, uint32_t slot_addr, uint32_t* addr) {
    if (r >= plan_->n_records || plan_->records[r].releasable == 0u || plan_->resource_balancing == 0u) {
        return StepError::CORRUPT;
    }
    const PlannedRecord& rec = plan_->records[r];
    uint32_t used = 0;
    if (plan_->has_buddy != 0u) {
        TINYDSM_TRY(take(rec, addr, &used));
    } else {
        if (!image_holds(image_.bytes, slot_addr, rec.size)) {
            return StepError::CORRUPT;
        }
        *addr = slot_addr;
        used = used_bytes(rec);
    }
    set_slot(rec, true);
    hold(*addr, rec.size, used);
    return StepError::OK;
}

bool MemoryMap::slot_live(uint32_t r) const {
    if (r >= plan_->n_records) {
        return false;
    }
    const PlannedRecord& rec = plan_->records[r];
    if (plan_->slots == NO_PLAN || rec.slot == NO_SLOT || rec.slot >= plan_->n_slots) {
        return true;
    }
    return ((load_u32(image_.data + plan_->slots + 4u * (rec.slot / 32u)) >> (rec.slot % 32u)) & 1u) != 0u;
}

uint32_t MemoryMap::in_use_bytes() const { return load_u32(image_.data + plan_->stats + STATS_IN_USE); }

uint32_t MemoryMap::peak_bytes() const { return load_u32(image_.data + plan_->stats + STATS_PEAK); }

uint64_t MemoryMap::worst_in_use() const {
    uint64_t total = plan_->mm_bytes;
    for (uint32_t r = 0; r < plan_->n_records; ++r) {
        total += block_bytes(r);
    }
    return total;
}

uint8_t MemoryMap::arena_of(uint32_t r) const {
    return r < plan_->n_records ? plan_->arena_of[static_cast<uint8_t>(plan_->records[r].module)] : NO_ARENA;
}

uint32_t MemoryMap::arena_top(uint32_t a) const {
    ArenaAllocator arena;
    if (a >= plan_->n_arenas || ArenaAllocator::attach(image_, plan_->arenas[a], arena) != SpecError::OK) {
        return 0;
    }
    return arena.top();
}

bool MemoryMap::block_placed(uint32_t r, uint32_t addr) const {
    if (r >= plan_->n_records) {
        return false;
    }
    const uint32_t size = plan_->records[r].size;
    const uint8_t a = arena_of(r);
    if (a != NO_ARENA) {  // inside [base, base + top) at the arena's grain
        if (a >= plan_->n_arenas || addr < plan_->arenas[a].base) {
            return false;
        }
        const ArenaSpec& spec = plan_->arenas[a];
        const uint32_t rel = addr - spec.base;
        return rel % spec.alignment == 0 &&
               static_cast<uint64_t>(rel) + align_up(size, spec.alignment) <= arena_top(a);
    }
    BuddyAllocator b;
    if (plan_->has_buddy == 0u || BuddyAllocator::attach(image_, plan_->buddy, b) != SpecError::OK ||
        addr < plan_->buddy.heap || addr - plan_->buddy.heap >= plan_->buddy.heap_bytes) {
        return false;
    }
    const uint32_t rel = addr - plan_->buddy.heap;
    if (rel % plan_->buddy.min_block != 0) {
        return false;
    }
    // the block holding min block `index`: down from the root while SPLIT (BuddyAllocator::free)
    const uint32_t index = rel / plan_->buddy.min_block;
    uint32_t node = 0;
    uint32_t order = b.top_order();
    uint8_t state = b.node_state(node);
    while (state == NODE_SPLIT && order > 0) {
        --order;
        node = 2u * node + 1u + ((index >> order) & 1u);
        state = b.node_state(node);
    }
    const uint32_t start = (node + 1u - (1u << (b.top_order() - order))) << order;
    return state == NODE_USED && start == index && (plan_->buddy.min_block << order) == b.block_bytes(size);
}

uint32_t MemoryMap::used_blocks() const {
    BuddyAllocator b;
    if (plan_->has_buddy == 0u || BuddyAllocator::attach(image_, plan_->buddy, b) != SpecError::OK) {
        return 0;
    }
    uint32_t n = 0;
    for (uint32_t node = 0; node < 2u * b.leaves() - 1u; ++node) {  // below a block all is NONE
        n += b.node_state(node) == NODE_USED ? 1u : 0u;
    }
    return n;
}

uint8_t MemoryMap::check_invariants() const {
    for (uint32_t a = 0; a < plan_->n_arenas; ++a) {
        ArenaAllocator arena;
        if (ArenaAllocator::attach(image_, plan_->arenas[a], arena) != SpecError::OK) {
            return static_cast<uint8_t>(StepError::CORRUPT);
        }
        const Invariant inv = arena.check_invariants();
        if (inv != Invariant::OK) {
            return static_cast<uint8_t>(inv);
        }
    }
    if (plan_->has_buddy != 0u) {
        BuddyAllocator b;
        if (BuddyAllocator::attach(image_, plan_->buddy, b) != SpecError::OK) {
            return static_cast<uint8_t>(StepError::CORRUPT);
        }
        const Invariant inv = b.check_invariants();
        if (inv != Invariant::OK) {
            return static_cast<uint8_t>(inv);
        }
    }
    return 0;
}

}  // namespace tinydsm
