/* The C API of the tinydsm runtime: the one extern "C" surface, and the cffi cdef.
 *
 * This file has no preprocessor lines, so cffi reads it verbatim; dsm_api.hpp wraps it
 * with the include guard, <stdint.h> and the extern "C" block. Every function is total:
 * bad arguments give a return code, never a crash or undefined behaviour.
 *
 * Return codes are one byte, from three disjoint spaces (csrc/tinydsm/result.hpp):
 * 0 success; 1..15 tinydsm::AllocError (the values of tinydsm.memory.AllocError);
 * 16..31 tinydsm::SpecError (settings or placement refused); 32..63 tinydsm::Invariant
 * (the values of tinydsm.memory.Invariant).
 *
 * State lives in a caller-owned image (uint8_t *image of image_bytes bytes) at the offsets
 * the memory model gives; an allocator's spec (a row of the region plan) says where. The
 * runtime keeps nothing between calls.
 */

/* -- the runtime ---------------------------------------------------------------------- */

/* The ABI number the runtime was built with (TDSM_RUNTIME_ABI). O(1). */
uint32_t dsm_runtime_abi(void);

/* -- the PRNG (tinydsm/rng.py) ----------------------------------------------------------- */

/* xoshiro128** state: four uint32 words. */
typedef struct dsm_rng {
    uint32_t s[4];
} dsm_rng;

/* One SplitMix64 step on *state; returns the output. O(1). */
uint64_t dsm_splitmix64(uint64_t *state);

/* Seed *rng as Rng(seed, stream). O(1). Never fails. */
void dsm_rng_seed(dsm_rng *rng, uint64_t seed, uint32_t stream);

/* *rng from two SplitMix64 outputs, the all-zero state replaced by (1, 0, 0, 0). O(1). */
void dsm_rng_from_splitmix(dsm_rng *rng, uint64_t a, uint64_t b);

/* The next output. O(1). */
uint32_t dsm_rng_next_u32(dsm_rng *rng);

/* Write the next `count` outputs to out[0..count). O(count). */
void dsm_rng_fill_u32(dsm_rng *rng, uint32_t *out, uint32_t count);

/* Uniform in [0, n) for n in [1, 2^32 - 1], by rejection; n = 0 returns 0 and draws
 * nothing. O(1) expected. */
uint32_t dsm_rng_below(dsm_rng *rng, uint32_t n);

/* Write `count` draws of below(n) to out[0..count). O(count) expected. */
void dsm_rng_fill_below(dsm_rng *rng, uint32_t n, uint32_t *out, uint32_t count);

/* Uniform Q16.16 in [0, 1). O(1). */
int32_t dsm_rng_q16_unit(dsm_rng *rng);

/* Uniform Q16.16 in [lo, hi] for lo <= hi, hi - lo <= 2^32 - 2; else lo, drawing nothing. */
int32_t dsm_rng_q16_range(dsm_rng *rng, int32_t lo, int32_t hi);

/* -- the arena allocator (tinydsm/memory/arena.py) ------------------------------------- */

/* An arena's settings: header at image offset `meta` (16 bytes, 4-aligned); the region's
 * address `base` (alignment-aligned), `size` bytes, blocks rounded to `alignment`. */
typedef struct dsm_arena_spec {
    uint32_t meta;
    uint32_t base;
    uint32_t size;
    uint32_t alignment;
} dsm_arena_spec;

/* Write a fresh header (ArenaAllocator(size, alignment)). O(1). Returns 0 or a SpecError,
 * writing nothing. */
uint8_t dsm_arena_init(uint8_t *image, uint32_t image_bytes, const dsm_arena_spec *spec);

/* alloc(nbytes): 0 and *offset = the block's offset from base, or an AllocError / SpecError
 * with *offset untouched and the image unchanged. O(1). */
uint8_t dsm_arena_alloc(uint8_t *image, uint32_t image_bytes, const dsm_arena_spec *spec,
                        uint32_t nbytes, uint32_t *offset);

/* free(offset): always an error code (FOREIGN_OFFSET, MISALIGNED, NOT_SUPPORTED) or a
 * SpecError; never changes the image. O(1). */
uint8_t dsm_arena_free(uint8_t *image, uint32_t image_bytes, const dsm_arena_spec *spec,
                       uint32_t offset);

/* reset(): top = 0. O(1). Returns 0 or a SpecError. */
uint8_t dsm_arena_reset(uint8_t *image, uint32_t image_bytes, const dsm_arena_spec *spec);

/* check_invariants(): 0, an Invariant or a SpecError. O(1). Reads only. */
uint8_t dsm_arena_check(uint8_t *image, uint32_t image_bytes, const dsm_arena_spec *spec);

/* -- the buddy allocator (tinydsm/memory/buddy.py) ------------------------------------- */

/* A buddy heap's settings: header at image offset `meta` (4-aligned), heap at image offset
 * `heap` (alignment-aligned, also the header's `heap` field) of `heap_bytes` bytes. */
typedef struct dsm_buddy_spec {
    uint32_t meta;
    uint32_t heap;
    uint32_t heap_bytes;
    uint32_t min_block;
    uint32_t alignment;
} dsm_buddy_spec;

/* Bytes of the header for these settings (BuddyAllocator.layout_for(...).size), or 0 when
 * they are invalid. O(log heap_bytes). */
uint32_t dsm_buddy_meta_bytes(uint32_t heap_bytes, uint32_t min_block, uint32_t alignment);

/* Validate the spec against the image only: 0 or a SpecError. O(log heap_bytes). */
uint8_t dsm_buddy_validate(uint32_t image_bytes, const dsm_buddy_spec *spec);

/* Format the header: one free block of the top order. O(N). 0 or a SpecError. */
uint8_t dsm_buddy_init(uint8_t *image, uint32_t image_bytes, const dsm_buddy_spec *spec);

/* alloc(nbytes): 0 and *offset = the block's offset from the heap, or an AllocError /
 * SpecError with *offset untouched. O(log N). */
uint8_t dsm_buddy_alloc(uint8_t *image, uint32_t image_bytes, const dsm_buddy_spec *spec,
                        uint32_t nbytes, uint32_t *offset);

/* free(offset): 0, an AllocError or a SpecError. O(log N). */
uint8_t dsm_buddy_free(uint8_t *image, uint32_t image_bytes, const dsm_buddy_spec *spec,
                       uint32_t offset);

/* check_invariants(): 0, an Invariant or a SpecError. O(N). Reads only. */
uint8_t dsm_buddy_check(uint8_t *image, uint32_t image_bytes, const dsm_buddy_spec *spec);
