// Skill sets as bitsets of uint32 words in the image, sized by the config: ceil(n / 32) words
// (tinydsm/model/bitset.py).
//
// The model computes with a Python int and stores it little-endian word by word; here a set is
// the address of its first word in the image, read and written in place (an agent never holds
// a copy: for 65,535 skills a set is 8 KiB).
#ifndef TINYDSM_BITSET_HPP
#define TINYDSM_BITSET_HPP

#include <stdint.h>

#include "image.hpp"

namespace tinydsm::bitset {

constexpr uint32_t WORD_BITS = 32;

/// Words of a set of `n` skills (at least one, as C has no empty arrays). O(1).
constexpr uint32_t words(uint32_t n) { return n == 0 ? 1u : (n + WORD_BITS - 1u) / WORD_BITS; }

/// Word `j` of the set at `set`. O(1).
TINYDSM_INLINE uint32_t load(const uint8_t* set, uint32_t j) { return load_u32a(set + 4u * j); }

/// Write word `j` of the set at `set`. O(1).
TINYDSM_INLINE void store(uint8_t* set, uint32_t j, uint32_t word) { store_u32a(set + 4u * j, word); }

/// True when skill `i` is a member. O(1); `i` below the set's words * 32.
TINYDSM_INLINE bool test(const uint8_t* set, uint32_t i) { return ((load(set, i >> 5) >> (i & 31u)) & 1u) != 0; }

/// Add skill `i`. O(1).
TINYDSM_INLINE void set(uint8_t* set, uint32_t i) { store(set, i >> 5, load(set, i >> 5) | (1u << (i & 31u))); }

/// Remove skill `i`. O(1).
TINYDSM_INLINE void clear(uint8_t* set, uint32_t i) { store(set, i >> 5, load(set, i >> 5) & ~(1u << (i & 31u))); }

/// The empty set in `w` words. O(w).
inline void zero(uint8_t* set, uint32_t w) {
    for (uint32_t j = 0; j < w; ++j) {
        store(set, j, 0);
    }
}

}  // namespace tinydsm::bitset

#endif
