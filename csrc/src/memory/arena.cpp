#include "memory/arena.hpp"

namespace tinydsm {

SpecError ArenaAllocator::attach(Image image, const ArenaSpec& spec, ArenaAllocator& out) {
    TINYDSM_TRY(check_spec(image.bytes, spec));
    out.meta_ = image.data + spec.meta;
    out.spec_ = spec;
    return SpecError::OK;
}

SpecError ArenaAllocator::init(Image image, const ArenaSpec& spec, ArenaAllocator& out) {
    const SpecError e = attach(image, spec, out);
    if (e == SpecError::OK) {
        store_u32(out.meta_ + ARENA_BASE, spec.base);
        store_u32(out.meta_ + ARENA_SIZE, spec.size);
        store_u32(out.meta_ + ARENA_TOP, 0);
        store_u32(out.meta_ + ARENA_HIGH_WATER, 0);
    }
    return e;
}

uint32_t ArenaAllocator::top() const { return load_u32(meta_ + ARENA_TOP); }

uint32_t ArenaAllocator::high_water() const { return load_u32(meta_ + ARENA_HIGH_WATER); }

AllocResult ArenaAllocator::alloc(uint32_t nbytes) {
    if (nbytes < 1) {
        return AllocResult::failure(AllocError::ZERO_SIZE);
    }
    if (nbytes > spec_.size) {
        return AllocResult::failure(AllocError::TOO_LARGE);
    }
    const uint32_t t = top();
    const uint64_t end = static_cast<uint64_t>(t) + align_up(nbytes, spec_.alignment);
    if (end > spec_.size) {
        return AllocResult::failure(AllocError::OUT_OF_MEMORY);
    }
    const uint32_t end32 = static_cast<uint32_t>(end);  // <= size, so it fits
    store_u32(meta_ + ARENA_TOP, end32);
    if (end32 > high_water()) {
        store_u32(meta_ + ARENA_HIGH_WATER, end32);
    }
    return AllocResult::success(t);
}

AllocResult ArenaAllocator::free(uint32_t offset) const {
    if (offset >= top()) {
        return AllocResult::failure(AllocError::FOREIGN_OFFSET);
    }
    if (offset % spec_.alignment != 0) {
        return AllocResult::failure(AllocError::MISALIGNED);
    }
    return AllocResult::failure(AllocError::NOT_SUPPORTED);
}

void ArenaAllocator::reset() { store_u32(meta_ + ARENA_TOP, 0); }

Invariant ArenaAllocator::check_invariants() const {
    if (load_u32(meta_ + ARENA_BASE) != spec_.base || load_u32(meta_ + ARENA_SIZE) != spec_.size) {
        return Invariant::HEADER;
    }
    const uint32_t t = top();
    const uint32_t hw = high_water();
    if (t % spec_.alignment != 0 || hw % spec_.alignment != 0) {
        return Invariant::ARENA_ALIGN;
    }
    if (!(t <= hw && hw <= spec_.size)) {
        return Invariant::ARENA_ORDER;
    }
    return Invariant::OK;
}

}  // namespace tinydsm
