#include "rng.hpp"

#include "image.hpp"

namespace tinydsm {

uint64_t splitmix64(uint64_t& state) {
    state += 0x9E3779B97F4A7C15ull;
    uint64_t z = state;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

namespace {

inline uint32_t rotl(uint32_t x, unsigned k) { return (x << k) | (x >> (32u - k)); }

}  // namespace

Rng Rng::seeded(uint64_t seed, uint32_t stream) {
    uint64_t sm = seed ^ (static_cast<uint64_t>(stream) * 0xD1B54A32D192ED03ull);
    const uint64_t a = splitmix64(sm);
    const uint64_t b = splitmix64(sm);
    return from_splitmix(a, b);
}

Rng Rng::from_splitmix(uint64_t a, uint64_t b) {
    Rng r{{static_cast<uint32_t>(a & 0xFFFFFFFFu), static_cast<uint32_t>(a >> 32),
           static_cast<uint32_t>(b & 0xFFFFFFFFu), static_cast<uint32_t>(b >> 32)}};
    if ((r.s[0] | r.s[1] | r.s[2] | r.s[3]) == 0) {
        r.s[0] = 1;
    }
    return r;
}

uint32_t Rng::next_u32() {
    const uint32_t result = rotl(s[1] * 5u, 7) * 9u;
    const uint32_t t = s[1] << 9;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 11);
    return result;
}

uint32_t Rng::below(uint32_t n) {
    if (n == 0) {
        return 0;
    }
    const uint32_t threshold = (0u - n) % n;  // (2^32 - n) mod n: the short tail of the range
    for (;;) {
        const uint32_t r = next_u32();
        if (r >= threshold) {
            return r % n;
        }
    }
}

int32_t Rng::q16_unit() { return static_cast<int32_t>(next_u32() >> 16); }

int32_t Rng::q16_range(int32_t lo, int32_t hi) {
    if (hi < lo) {
        return lo;
    }
    const uint32_t width = bits_from_i32(hi) - bits_from_i32(lo);  // hi - lo, exact mod 2^32
    if (width == 0xFFFFFFFFu) {
        return lo;
    }
    return i32_from_bits(bits_from_i32(lo) + below(width + 1u));
}

}  // namespace tinydsm
