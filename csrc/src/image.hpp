// The SRAM image: little-endian loads and stores at byte offsets (tinydsm/model/layout.py's Record).
//
// Every record lives in a caller-owned byte image at the offset the memory model gives it.
// The runtime never forms a typed pointer into the image: it assembles each value from its
// bytes, which is defined behaviour for any offset (no alignment traps on the Cortex-M0+, no
// strict-aliasing violation) and gives the little-endian bytes the model writes whatever the
// host's byte order. GCC turns these into single loads on little-endian targets where it can.
//
// The `...a` forms are for addresses the caller has proven 4-byte aligned (2-byte for u16):
// every layout aligns its fields naturally (tinydsm/model/layout.py), every plan places records at
// aligned offsets, the agent checks the image base when it binds, and every offset it reads
// from the image is checked before use. On the Cortex-M0+ they are one LDR/STR (an unaligned
// one would fault), where the byte forms take a call or seven instructions. Built with
// TINYDSM_CHECK_ALIGNMENT (the sanitizer variant), a misaligned address traps.
#ifndef TINYDSM_IMAGE_HPP
#define TINYDSM_IMAGE_HPP

#include <stdint.h>
#include <string.h>

#include "compiler.hpp"

/// For the one- or two-instruction accessors of the image, which -Os would otherwise call
/// (a call and its register shuffling cost more than the access, and more flash).
#define TINYDSM_INLINE inline __attribute__((always_inline))

namespace tinydsm {

/// A caller-owned byte image and its size. The runtime checks offsets against `bytes` once,
/// when a unit is bound to the image (see each unit's `attach`), not on every access.
struct Image {
    uint8_t* data;
    uint32_t bytes;
};

/// True when [offset, offset + size) lies inside an image of `bytes` bytes. O(1); no overflow.
constexpr bool image_holds(uint32_t bytes, uint32_t offset, uint32_t size) {
    return offset <= bytes && size <= bytes - offset;
}

/// The byte at `p`. O(1).
TINYDSM_INLINE uint8_t load_u8(const uint8_t* p) { return p[0]; }

/// The little-endian uint16 at `p` (any alignment). O(1).
inline uint16_t load_u16(const uint8_t* p) {
    return static_cast<uint16_t>(static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8));
}

/// The little-endian uint32 at `p` (any alignment). O(1).
inline uint32_t load_u32(const uint8_t* p) {
    return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
           (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}

/// Store `v` at `p`. O(1).
TINYDSM_INLINE void store_u8(uint8_t* p, uint8_t v) { p[0] = v; }

/// Store `v` little-endian at `p` (any alignment). O(1).
inline void store_u16(uint8_t* p, uint16_t v) {
    p[0] = static_cast<uint8_t>(v & 0xFFu);
    p[1] = static_cast<uint8_t>(v >> 8);
}

/// Store `v` little-endian at `p` (any alignment). O(1).
inline void store_u32(uint8_t* p, uint32_t v) {
    p[0] = static_cast<uint8_t>(v & 0xFFu);
    p[1] = static_cast<uint8_t>((v >> 8) & 0xFFu);
    p[2] = static_cast<uint8_t>((v >> 16) & 0xFFu);
    p[3] = static_cast<uint8_t>(v >> 24);
}

namespace detail {

/// `p`, which the caller guarantees is a multiple of `align`; checked (a trap) in the
/// sanitizer variant. O(1).
template <uint32_t align>
TINYDSM_INLINE const uint8_t* aligned(const uint8_t* p) {
#ifdef TINYDSM_CHECK_ALIGNMENT
    if ((reinterpret_cast<uintptr_t>(p) & (align - 1u)) != 0u) {
        __builtin_trap();
    }
#endif
    return static_cast<const uint8_t*>(__builtin_assume_aligned(p, align));
}

/// The same for a writable `p`. O(1).
template <uint32_t align>
TINYDSM_INLINE uint8_t* aligned(uint8_t* p) {
    return const_cast<uint8_t*>(aligned<align>(static_cast<const uint8_t*>(p)));
}

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
constexpr bool LITTLE_ENDIAN_HOST = true;  // a word's bytes are the image's bytes
#else
constexpr bool LITTLE_ENDIAN_HOST = false;
#endif

}  // namespace detail

/// The int32 with the two's-complement bits of `u`: the modular narrowing compiler.hpp
/// states and checks. O(1).
TINYDSM_INLINE int32_t i32_from_bits(uint32_t u) { return static_cast<int32_t>(u); }

/// The int64 with the two's-complement bits of `u` (compiler.hpp). O(1).
TINYDSM_INLINE int64_t i64_from_bits(uint64_t u) { return static_cast<int64_t>(u); }

/// The two's-complement bits of `v`. O(1); defined for every int32.
TINYDSM_INLINE uint32_t bits_from_i32(int32_t v) { return static_cast<uint32_t>(v); }

/// The little-endian uint32 at a 4-byte-aligned `p`: one load. O(1).
TINYDSM_INLINE uint32_t load_u32a(const uint8_t* p) {
    if (!detail::LITTLE_ENDIAN_HOST) {
        return load_u32(p);
    }
    uint32_t v;  // written by memcpy
    memcpy(&v, detail::aligned<4>(p), 4);
    return v;
}

/// Store `v` little-endian at a 4-byte-aligned `p`: one store. O(1).
TINYDSM_INLINE void store_u32a(uint8_t* p, uint32_t v) {
    if (!detail::LITTLE_ENDIAN_HOST) {
        store_u32(p, v);
        return;
    }
    memcpy(detail::aligned<4>(p), &v, 4);
}

/// The little-endian uint16 at a 2-byte-aligned `p`: one load. O(1).
TINYDSM_INLINE uint16_t load_u16a(const uint8_t* p) {
    if (!detail::LITTLE_ENDIAN_HOST) {
        return load_u16(p);
    }
    uint16_t v;  // written by memcpy
    memcpy(&v, detail::aligned<2>(p), 2);
    return v;
}

/// Store `v` little-endian at a 2-byte-aligned `p`: one store. O(1).
TINYDSM_INLINE void store_u16a(uint8_t* p, uint16_t v) {
    if (!detail::LITTLE_ENDIAN_HOST) {
        store_u16(p, v);
        return;
    }
    memcpy(detail::aligned<2>(p), &v, 2);
}

/// The little-endian int32 at a 4-byte-aligned `p` (a record's int32 field): one load. O(1).
TINYDSM_INLINE int32_t load_i32(const uint8_t* p) { return i32_from_bits(load_u32a(p)); }

/// Store `v` little-endian at a 4-byte-aligned `p`: one store. O(1).
TINYDSM_INLINE void store_i32(uint8_t* p, int32_t v) { store_u32a(p, bits_from_i32(v)); }

/// The little-endian int64 at a 4-byte-aligned `p` (two words, low first; the layouts align
/// an int64 field to 8, the image base only to 4). O(1).
TINYDSM_INLINE int64_t load_i64(const uint8_t* p) {
    return i64_from_bits(static_cast<uint64_t>(load_u32a(p)) | (static_cast<uint64_t>(load_u32a(p + 4)) << 32));
}

/// Store `v` little-endian at a 4-byte-aligned `p`, low word first. O(1).
inline void store_i64(uint8_t* p, int64_t v) {
    const uint64_t u = static_cast<uint64_t>(v);
    store_u32a(p, static_cast<uint32_t>(u & 0xFFFFFFFFu));
    store_u32a(p + 4, static_cast<uint32_t>(u >> 32));
}

/// True when `offset` (an image offset or address) is a multiple of 4. O(1).
TINYDSM_INLINE bool aligned4(uint32_t offset) { return (offset & 3u) == 0u; }

/// True when the image base `p` is 4-byte aligned, as the `...a` forms need. O(1).
inline bool base_aligned(const uint8_t* p) { return (reinterpret_cast<uintptr_t>(p) & 3u) == 0u; }


/// True when `n` is a power of two (n > 0). O(1).
constexpr bool is_pow2(uint32_t n) { return n != 0 && (n & (n - 1)) == 0; }

/// log2 of a power of two `n`. O(log n): ARMv6-M has no CLZ.
constexpr uint8_t log2_pow2(uint32_t n) {
    uint8_t k = 0;
    while (n > 1) {
        n >>= 1;
        ++k;
    }
    return k;
}

/// Round `n` up to a multiple of `align` (a power of two); 64-bit so it never wraps. O(1).
inline uint64_t align_up(uint64_t n, uint32_t align) {
    const uint64_t mask = static_cast<uint64_t>(align) - 1u;
    return (n + mask) & ~mask;
}

}  // namespace tinydsm

#endif
