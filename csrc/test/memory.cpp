// The allocators' units of tinydsm_test.h: thin wrappers binding the arena and the buddy heap
// to the caller's image, for the equality tests (host and bare test image only).
#include "tinydsm_test.h"

#include "memory/arena.hpp"
#include "memory/buddy.hpp"
#include "result.hpp"

using tinydsm::AllocResult;
using tinydsm::ArenaAllocator;
using tinydsm::ArenaSpec;
using tinydsm::BuddyAllocator;
using tinydsm::BuddySpec;
using tinydsm::Image;
using tinydsm::SpecError;

namespace {

// A pointer the call needs is null: DSM_E_ARGUMENT (tinydsm.h, the contract).
template <typename... P>
bool null(P... p) {
    return ((p == nullptr) || ...);
}

ArenaSpec arena_spec(const dsm_arena_spec* s) { return ArenaSpec{s->meta, s->base, s->size, s->alignment}; }

BuddySpec buddy_spec(const dsm_buddy_spec* s) {
    return BuddySpec{s->meta, s->heap, s->heap_bytes, s->min_block, s->alignment};
}

template <typename E>
uint8_t code(E e) {
    return static_cast<uint8_t>(e);
}

uint8_t result_code(const AllocResult& r, uint32_t* offset) {
    if (r.ok()) {
        *offset = r.offset;
    }
    return code(r.error);
}

}  // namespace

extern "C" {

// -- the arena ------------------------------------------------------------------------------

uint8_t dsm_arena_init(uint8_t* image, uint32_t image_bytes, const dsm_arena_spec* spec) {
    if (null(image, spec)) {
        return DSM_E_ARGUMENT;
    }
    ArenaAllocator a;
    return code(ArenaAllocator::init(Image{image, image_bytes}, arena_spec(spec), a));
}

uint8_t dsm_arena_alloc(uint8_t* image, uint32_t image_bytes, const dsm_arena_spec* spec, uint32_t nbytes,
                        uint32_t* offset) {
    if (null(image, spec, offset)) {
        return DSM_E_ARGUMENT;
    }
    ArenaAllocator a;
    const SpecError e = ArenaAllocator::attach(Image{image, image_bytes}, arena_spec(spec), a);
    return e != SpecError::OK ? code(e) : result_code(a.alloc(nbytes), offset);
}

uint8_t dsm_arena_free(uint8_t* image, uint32_t image_bytes, const dsm_arena_spec* spec, uint32_t offset) {
    if (null(image, spec)) {
        return DSM_E_ARGUMENT;
    }
    ArenaAllocator a;
    const SpecError e = ArenaAllocator::attach(Image{image, image_bytes}, arena_spec(spec), a);
    return e != SpecError::OK ? code(e) : code(a.free(offset).error);
}

uint8_t dsm_arena_reset(uint8_t* image, uint32_t image_bytes, const dsm_arena_spec* spec) {
    if (null(image, spec)) {
        return DSM_E_ARGUMENT;
    }
    ArenaAllocator a;
    const SpecError e = ArenaAllocator::attach(Image{image, image_bytes}, arena_spec(spec), a);
    if (e == SpecError::OK) {
        a.reset();
    }
    return code(e);
}

uint8_t dsm_arena_check(uint8_t* image, uint32_t image_bytes, const dsm_arena_spec* spec) {
    if (null(image, spec)) {
        return DSM_E_ARGUMENT;
    }
    ArenaAllocator a;
    const SpecError e = ArenaAllocator::attach(Image{image, image_bytes}, arena_spec(spec), a);
    return e != SpecError::OK ? code(e) : code(a.check_invariants());
}

// -- the buddy heap -------------------------------------------------------------------------

uint32_t dsm_buddy_meta_bytes(uint32_t heap_bytes, uint32_t min_block, uint32_t alignment) {
    if (BuddyAllocator::check_settings(heap_bytes, min_block, alignment) != SpecError::OK) {
        return 0;
    }
    return tinydsm::buddy_meta_bytes(tinydsm::log2_pow2(heap_bytes / min_block));
}

uint8_t dsm_buddy_validate(uint32_t image_bytes, const dsm_buddy_spec* spec) {
    if (spec == nullptr) {
        return DSM_E_ARGUMENT;
    }
    return code(BuddyAllocator::check_spec(image_bytes, buddy_spec(spec)));
}

uint8_t dsm_buddy_init(uint8_t* image, uint32_t image_bytes, const dsm_buddy_spec* spec) {
    if (null(image, spec)) {
        return DSM_E_ARGUMENT;
    }
    BuddyAllocator b;
    return code(BuddyAllocator::init(Image{image, image_bytes}, buddy_spec(spec), b));
}

uint8_t dsm_buddy_alloc(uint8_t* image, uint32_t image_bytes, const dsm_buddy_spec* spec, uint32_t nbytes,
                        uint32_t* offset) {
    if (null(image, spec, offset)) {
        return DSM_E_ARGUMENT;
    }
    BuddyAllocator b;
    const SpecError e = BuddyAllocator::attach(Image{image, image_bytes}, buddy_spec(spec), b);
    return e != SpecError::OK ? code(e) : result_code(b.alloc(nbytes), offset);
}

uint8_t dsm_buddy_free(uint8_t* image, uint32_t image_bytes, const dsm_buddy_spec* spec, uint32_t offset) {
    if (null(image, spec)) {
        return DSM_E_ARGUMENT;
    }
    BuddyAllocator b;
    const SpecError e = BuddyAllocator::attach(Image{image, image_bytes}, buddy_spec(spec), b);
    return e != SpecError::OK ? code(e) : code(b.free(offset).error);
}

uint8_t dsm_buddy_check(uint8_t* image, uint32_t image_bytes, const dsm_buddy_spec* spec) {
    if (null(image, spec)) {
        return DSM_E_ARGUMENT;
    }
    BuddyAllocator b;
    const SpecError e = BuddyAllocator::attach(Image{image, image_bytes}, buddy_spec(spec), b);
    return e != SpecError::OK ? code(e) : code(b.check_invariants());
}

}  // extern "C"
