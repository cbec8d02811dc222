// The C API (dsm_api.h): thin, total wrappers binding the runtime's units to the image.
#include "dsm_api.hpp"

#include "tinydsm/abi.hpp"
#include "tinydsm/arena.hpp"
#include "tinydsm/buddy.hpp"
#include "tinydsm/result.hpp"
#include "tinydsm/rng.hpp"

using tinydsm::AllocResult;
using tinydsm::ArenaAllocator;
using tinydsm::ArenaSpec;
using tinydsm::BuddyAllocator;
using tinydsm::BuddySpec;
using tinydsm::Image;
using tinydsm::Rng;
using tinydsm::SpecError;

namespace {

Rng rng_from(const dsm_rng* r) { return Rng{{r->s[0], r->s[1], r->s[2], r->s[3]}}; }

void rng_to(const Rng& g, dsm_rng* r) {
    for (uint32_t i = 0; i < 4; ++i) {
        r->s[i] = g.s[i];
    }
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

uint32_t dsm_runtime_abi(void) { return TDSM_RUNTIME_ABI; }

// -- the PRNG -------------------------------------------------------------------------------

uint64_t dsm_splitmix64(uint64_t* state) { return tinydsm::splitmix64(*state); }

void dsm_rng_seed(dsm_rng* rng, uint64_t seed, uint32_t stream) { rng_to(Rng::seeded(seed, stream), rng); }

void dsm_rng_from_splitmix(dsm_rng* rng, uint64_t a, uint64_t b) { rng_to(Rng::from_splitmix(a, b), rng); }

uint32_t dsm_rng_next_u32(dsm_rng* rng) {
    Rng g = rng_from(rng);
    const uint32_t v = g.next_u32();
    rng_to(g, rng);
    return v;
}

void dsm_rng_fill_u32(dsm_rng* rng, uint32_t* out, uint32_t count) {
    Rng g = rng_from(rng);
    for (uint32_t i = 0; i < count; ++i) {
        out[i] = g.next_u32();
    }
    rng_to(g, rng);
}

uint32_t dsm_rng_below(dsm_rng* rng, uint32_t n) {
    Rng g = rng_from(rng);
    const uint32_t v = g.below(n);
    rng_to(g, rng);
    return v;
}

void dsm_rng_fill_below(dsm_rng* rng, uint32_t n, uint32_t* out, uint32_t count) {
    Rng g = rng_from(rng);
    for (uint32_t i = 0; i < count; ++i) {
        out[i] = g.below(n);
    }
    rng_to(g, rng);
}

int32_t dsm_rng_q16_unit(dsm_rng* rng) {
    Rng g = rng_from(rng);
    const int32_t v = g.q16_unit();
    rng_to(g, rng);
    return v;
}

int32_t dsm_rng_q16_range(dsm_rng* rng, int32_t lo, int32_t hi) {
    Rng g = rng_from(rng);
    const int32_t v = g.q16_range(lo, hi);
    rng_to(g, rng);
    return v;
}

// -- the arena ------------------------------------------------------------------------------

uint8_t dsm_arena_init(uint8_t* image, uint32_t image_bytes, const dsm_arena_spec* spec) {
    ArenaAllocator a;
    return code(ArenaAllocator::init(Image{image, image_bytes}, arena_spec(spec), a));
}

uint8_t dsm_arena_alloc(uint8_t* image, uint32_t image_bytes, const dsm_arena_spec* spec, uint32_t nbytes,
                        uint32_t* offset) {
    ArenaAllocator a;
    const SpecError e = ArenaAllocator::attach(Image{image, image_bytes}, arena_spec(spec), a);
    return e != SpecError::OK ? code(e) : result_code(a.alloc(nbytes), offset);
}

uint8_t dsm_arena_free(uint8_t* image, uint32_t image_bytes, const dsm_arena_spec* spec, uint32_t offset) {
    ArenaAllocator a;
    const SpecError e = ArenaAllocator::attach(Image{image, image_bytes}, arena_spec(spec), a);
    return e != SpecError::OK ? code(e) : code(a.free(offset).error);
}

uint8_t dsm_arena_reset(uint8_t* image, uint32_t image_bytes, const dsm_arena_spec* spec) {
    ArenaAllocator a;
    const SpecError e = ArenaAllocator::attach(Image{image, image_bytes}, arena_spec(spec), a);
    if (e == SpecError::OK) {
        a.reset();
    }
    return code(e);
}

uint8_t dsm_arena_check(uint8_t* image, uint32_t image_bytes, const dsm_arena_spec* spec) {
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
    return code(BuddyAllocator::check_spec(image_bytes, buddy_spec(spec)));
}

uint8_t dsm_buddy_init(uint8_t* image, uint32_t image_bytes, const dsm_buddy_spec* spec) {
    BuddyAllocator b;
    return code(BuddyAllocator::init(Image{image, image_bytes}, buddy_spec(spec), b));
}

uint8_t dsm_buddy_alloc(uint8_t* image, uint32_t image_bytes, const dsm_buddy_spec* spec, uint32_t nbytes,
                        uint32_t* offset) {
    BuddyAllocator b;
    const SpecError e = BuddyAllocator::attach(Image{image, image_bytes}, buddy_spec(spec), b);
    return e != SpecError::OK ? code(e) : result_code(b.alloc(nbytes), offset);
}

uint8_t dsm_buddy_free(uint8_t* image, uint32_t image_bytes, const dsm_buddy_spec* spec, uint32_t offset) {
    BuddyAllocator b;
    const SpecError e = BuddyAllocator::attach(Image{image, image_bytes}, buddy_spec(spec), b);
    return e != SpecError::OK ? code(e) : code(b.free(offset).error);
}

uint8_t dsm_buddy_check(uint8_t* image, uint32_t image_bytes, const dsm_buddy_spec* spec) {
    BuddyAllocator b;
    const SpecError e = BuddyAllocator::attach(Image{image, image_bytes}, buddy_spec(spec), b);
    return e != SpecError::OK ? code(e) : code(b.check_invariants());
}

}  // extern "C"
