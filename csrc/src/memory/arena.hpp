// Bump (arena) allocator: the paper's Skills allocator, and every region of `compact`
// (tinydsm/model/memory/arena.py).
//
// Its whole state is the 16-byte header in the image, at the offset the memory model's MM
// region gives it (layout ArenaAllocator: base, size, top, high_water, all uint32). The
// object itself holds only the image and the settings, so it can be bound afresh to an
// image at any time (`attach`) and the image alone is the state.
#ifndef TINYDSM_ARENA_HPP
#define TINYDSM_ARENA_HPP

#include <stdint.h>

#include "image.hpp"
#include "result.hpp"

namespace tinydsm {

/// Bytes of the arena header, and its field offsets (pinned to the Python layout by the
/// generated dsm_layouts.hpp and by the equality tests).
constexpr uint32_t ARENA_HEADER_BYTES = 16;
constexpr uint32_t ARENA_BASE = 0;
constexpr uint32_t ARENA_SIZE = 4;
constexpr uint32_t ARENA_TOP = 8;
constexpr uint32_t ARENA_HIGH_WATER = 12;

/// An arena's settings and placement (a row of the region plan).
struct ArenaSpec {
    uint32_t meta;       ///< image offset of the 16-byte header (4-aligned)
    uint32_t base;       ///< address of the region (alignment-aligned); stored, never touched
    uint32_t size;       ///< bytes in the region
    uint32_t alignment;  ///< block granularity, a power of two
};

class ArenaAllocator {
public:
    /// Validate `spec` in an image of `image_bytes`: ALIGNMENT (alignment not a power of
    /// two) or PLACEMENT (header outside the image or not 4-aligned, base not
    /// alignment-aligned). O(1). Returns SpecError::OK when valid.
    static constexpr SpecError check_spec(uint32_t image_bytes, const ArenaSpec& spec) {
        if (!is_pow2(spec.alignment)) {
            return SpecError::ALIGNMENT;
        }
        if (spec.meta % 4u != 0 || !image_holds(image_bytes, spec.meta, ARENA_HEADER_BYTES) ||
            spec.base % spec.alignment != 0) {
            return SpecError::PLACEMENT;
        }
        return SpecError::OK;
    }

    /// Validate `spec` against `image` and bind to it, leaving the header as it is.
    /// O(1). Returns SpecError::ALIGNMENT (alignment not a power of two) or PLACEMENT
    /// (header outside the image or not 4-aligned, base not alignment-aligned); `out` is
    /// then unchanged.
    static SpecError attach(Image image, const ArenaSpec& spec, ArenaAllocator& out);

    /// `attach`, then write a fresh header: base, size, top = high_water = 0
    /// (the Python constructor). O(1). Fails as `attach`, writing nothing.
    static SpecError init(Image image, const ArenaSpec& spec, ArenaAllocator& out);

    /// Take align_up(nbytes, alignment) bytes at the top; their offset from the region
    /// base is a multiple of the alignment. O(1). Fails, changing nothing, with ZERO_SIZE
    /// (nbytes = 0), TOO_LARGE (nbytes > size) or OUT_OF_MEMORY (not enough above top).
    AllocResult alloc(uint32_t nbytes);

    /// Refuse to free a single block: arenas only reset. O(1); never changes anything.
    /// Returns FOREIGN_OFFSET (offset >= top), MISALIGNED or NOT_SUPPORTED.
    AllocResult free(uint32_t offset) const;

    /// Release every block at once: top = 0, high_water kept. O(1). Never fails.
    void reset();

    /// The next free offset (bytes in use, padding included). O(1).
    uint32_t top() const;

    /// The largest top ever reached (survives reset). O(1).
    uint32_t high_water() const;

    /// Validate the header: base and size as the spec says (HEADER), top and high_water
    /// aligned (ARENA_ALIGN), 0 <= top <= high_water <= size (ARENA_ORDER).
    /// O(1). Returns Invariant::OK when all hold; reads only.
    Invariant check_invariants() const;

private:
    uint8_t* meta_ = nullptr;
    ArenaSpec spec_{};
};

}  // namespace tinydsm

#endif
