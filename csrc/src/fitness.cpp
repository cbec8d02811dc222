#include "fitness.hpp"

namespace tinydsm {

namespace {

constexpr int64_t E_CLAMP_INT = E_CLAMP >> Q16_SHIFT;

}  // namespace

int32_t error(int32_t t, int32_t r, int32_t o) {
    if (r < 0) {
        return E_CLAMP;  // outside the domain (the model raises)
    }
    const int64_t diff = static_cast<int64_t>(o) - t;
    const int64_t d = diff < 0 ? -diff : diff;  // up to 2^32 - 1
    if (d == 0) {
        return 0;
    }
    if (d >= E_CLAMP_INT * r) {  // the quotient is at least 16.0 (r = 0 included)
        return E_CLAMP;
    }
    // d < 16 r < 2^35: the dividend is below 2^51, the quotient below 2^20. div_round_away
    // for a non-negative dividend and a positive divisor below 2^32: the quotient, plus one
    // when the remainder is at least half the divisor (without its sign handling).
    const uint32_t ur = static_cast<uint32_t>(r);
    uint32_t rem = 0;
    const uint64_t q = udivmod64_32(static_cast<uint64_t>(d) * Q16_ONE, ur, &rem);
    return static_cast<int32_t>(q) + (rem >= ur - rem ? 1 : 0);
}

void error_vector(const int32_t* t, const int32_t* r, const int32_t* o, uint32_t n, int32_t* out) {
    for (uint32_t i = 0; i < n; ++i) {
        out[i] = error(t[i], r[i], o[i]);
    }
}

int32_t fitness(const int32_t* t, const int32_t* r, const int32_t* o, uint32_t n) {
    if (n == 0) {
        return 0;
    }
    uint64_t sum_sq = 0;  // Q32.32: each square is below 2^40
    for (uint32_t i = 0; i < n; ++i) {
        const uint32_t e = static_cast<uint32_t>(error(t[i], r[i], o[i]));  // in [0, 2^20]
        sum_sq += umul32_wide(e, e);
    }
    // norm = isqrt(sum_sq / n) (||e|| / sqrt(n), Q16.16) reaches 1.0 exactly when the quotient
    // reaches 2^32, i.e. when sum_sq >= n * 2^32: f is then the model's max(0, 1 - norm) = 0,
    // and neither the division nor the root is needed. Otherwise the quotient is below 2^32
    // (32/32 divisions, then isqrt64's uint32 loop).
    if ((sum_sq >> 32) >= n) {
        return 0;
    }
    uint32_t rem = 0;
    const uint64_t norm = isqrt64(udivmod64_32(sum_sq, n, &rem));  // < 2^16
    return Q16_ONE - static_cast<int32_t>(norm);
}

}  // namespace tinydsm
