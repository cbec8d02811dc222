#include "tinydsm/fixed.hpp"

namespace tinydsm {

const int32_t EXP2_TABLE_Q30[EXP2_TABLE_LEN] = {
    1518500250, 1276901417, 1170923762, 1121280436, 1097253708, 1085434106, 1079572136, 1076653033,
    1075196443, 1074468888, 1074105294, 1073923544, 1073832680, 1073787251, 1073764537, 1073753181,
};

const int32_t CORDIC_ATAN_Q24[CORDIC_N] = {
    754974720, 445687602, 235489088, 119537938, 60000934, 30029717, 15018523, 7509720,
    3754917,   1877466,   938734,    469367,    234684,   117342,   58671,    29335,
    14668,     7334,      3667,      1833,      917,      458,      229,      115,
};

namespace {

constexpr int32_t DEG_90 = 90 * Q16_ONE;
constexpr uint32_t CORDIC_GUARD = 6;  // extra fraction bits carried through the iterations

// floor((p + 2^15) / 2^16) for an int64 p whose sum with the half fits (each caller's domain).
inline int64_t shift_round_half_up(int64_t p) { return (p + Q16_HALF) >> Q16_SHIFT; }

// |v| as a uint64: defined for INT64_MIN too (2^63).
inline uint64_t magnitude(int64_t v) {
    return v < 0 ? 0u - static_cast<uint64_t>(v) : static_cast<uint64_t>(v);
}

// round_half_up(v * CORDIC_GAIN_Q30 / 2^36) for |v| < 2^39, split at bit 32 so that no
// product exceeds int64 (docs/fixed-point.md, "CORDIC gain product").
int64_t gain(int64_t v) {
    const int32_t hi = static_cast<int32_t>(v >> 32);  // arithmetic: |hi| < 2^7
    const uint32_t lo = static_cast<uint32_t>(v);      // v - hi * 2^32, in [0, 2^32)
    const uint64_t low = static_cast<uint64_t>(lo) * static_cast<uint64_t>(CORDIC_GAIN_Q30) + (1ull << 35);
    return (static_cast<int64_t>(hi) * CORDIC_GAIN_Q30 + static_cast<int64_t>(low >> 32)) >> 4;
}

// a * b for 32-bit magnitudes, exactly, from four 16x16 products: ARMv6-M's MULS gives only
// the low 32 bits, and a widening int64 product is a call to libgcc's __aeabi_lmul.
inline uint64_t umul32_wide(uint32_t a, uint32_t b) {
    const uint32_t al = a & 0xFFFFu, ah = a >> 16, bl = b & 0xFFFFu, bh = b >> 16;
    const uint32_t ll = al * bl, lh = al * bh, hl = ah * bl, hh = ah * bh;  // each < 2^32
    const uint32_t mid = (ll >> 16) + (lh & 0xFFFFu) + (hl & 0xFFFFu);    // < 3 * 2^16
    const uint32_t lo = (ll & 0xFFFFu) | (mid << 16);
    const uint32_t hi = hh + (lh >> 16) + (hl >> 16) + (mid >> 16);      // the product < 2^64
    return (static_cast<uint64_t>(hi) << 32) | lo;
}

// |v| of an int32 as a uint32: defined for INT32_MIN too (2^31).
inline uint32_t magnitude32(int32_t v) { return v < 0 ? 0u - static_cast<uint32_t>(v) : static_cast<uint32_t>(v); }

// a * b as an int64, exactly (|a * b| <= 2^62), without __aeabi_lmul.
inline int64_t smul32_wide(int32_t a, int32_t b) {
    const int64_t p = static_cast<int64_t>(umul32_wide(magnitude32(a), magnitude32(b)));  // <= 2^62
    return (a < 0) != (b < 0) ? -p : p;
}

}  // namespace

int32_t q16_sat(int64_t x) {
    return x > Q16_MAX ? Q16_MAX : x < Q16_MIN ? Q16_MIN : static_cast<int32_t>(x);
}

int32_t q16_from_int(int32_t n) { return q16_sat(static_cast<int64_t>(n) * Q16_ONE); }

int32_t q16_add(int32_t a, int32_t b) { return q16_sat(static_cast<int64_t>(a) + b); }

int32_t q16_sub(int32_t a, int32_t b) { return q16_sat(static_cast<int64_t>(a) - b); }

int32_t q16_abs(int32_t a) { return q16_sat(a < 0 ? -static_cast<int64_t>(a) : static_cast<int64_t>(a)); }

int32_t q16_mul(int32_t a, int32_t b) {
    return q16_sat(shift_round_half_up(smul32_wide(a, b)));  // |a*b| <= 2^62
}

int64_t div_round_away(int64_t num, int64_t den) {
    if (den == 0) {
        return 0;  // outside the domain (the model raises ZeroDivisionError)
    }
    if (num == Q48_MIN || den == Q48_MIN) {
        // Outside the domain: the model's divmod on the magnitudes, in uint64, with the one
        // result beyond int64 (INT64_MIN / -1) saturated.
        const uint64_t an = magnitude(num), ad = magnitude(den);
        uint64_t q = an / ad;
        const uint64_t r = an % ad;
        if (r >= ad - r) {
            ++q;
        }
        if ((num >= 0) == (den > 0)) {
            return q > static_cast<uint64_t>(Q48_MAX) ? Q48_MAX : static_cast<int64_t>(q);
        }
        return q > static_cast<uint64_t>(Q48_MAX) ? Q48_MIN : -static_cast<int64_t>(q);
    }
    // On the magnitudes (both below 2^63 here), one division: the remainder from the quotient,
    // and a 32-bit division when both fit (on the device, the SIO divider), as M0+ has none.
    const uint64_t an = magnitude(num), ad = magnitude(den);
    uint64_t q = 0;
    uint64_t r = 0;
    if ((an >> 32) == 0 && (ad >> 32) == 0) {
        const uint32_t n32 = static_cast<uint32_t>(an), d32 = static_cast<uint32_t>(ad);
        const uint32_t q32 = n32 / d32;
        q = q32;
        r = n32 - q32 * d32;
    } else if ((ad >> 16) == 0) {
        // A divisor below 2^16 (a threshold, a tolerance, a temperature below 1.0): schoolbook
        // division by 16-bit digits, each step a 32/32 division, as the running remainder is
        // below ad < 2^16. Exactly an / ad and an % ad, without libgcc's 64-bit division.
        const uint32_t d32 = static_cast<uint32_t>(ad);
        const uint32_t hi = static_cast<uint32_t>(an >> 32), lo = static_cast<uint32_t>(an);
        const uint32_t digits[4] = {hi >> 16, hi & 0xFFFFu, lo >> 16, lo & 0xFFFFu};  // most significant first
        uint32_t rem = 0;
        uint32_t qd[4];  // every digit written below
        for (uint32_t k = 0; k < 4; ++k) {
            const uint32_t cur = (rem << 16) | digits[k];  // rem < d32 < 2^16: fits 32 bits
            qd[k] = cur / d32;                             // < 2^16, as rem < d32
            rem = cur - qd[k] * d32;
        }
        q = (static_cast<uint64_t>((qd[0] << 16) | qd[1]) << 32) | ((qd[2] << 16) | qd[3]);
        r = rem;
    } else {
        q = an / ad;
        r = an - q * ad;
    }
    if (r >= ad - r) {  // |r| >= |den| / 2, without forming 2|r| (r = 0 never: ad > 0)
        ++q;  // q < 2^62 here unless ad = 1, where r = 0
    }
    return ((num < 0) == (den < 0)) ? static_cast<int64_t>(q) : -static_cast<int64_t>(q);
}

int32_t q16_div(int32_t a, int32_t b) {
    if (b == 0) {
        return a == 0 ? 0 : (a > 0 ? Q16_MAX : Q16_MIN);
    }
    return q16_sat(div_round_away(static_cast<int64_t>(a) * Q16_ONE, b));  // |a * 2^16| < 2^48
}

int32_t q16_muldiv(int32_t a, int32_t b, int32_t c) {
    const int64_t n = smul32_wide(a, b);  // |a*b| <= 2^62
    if (c == 0) {
        return n == 0 ? 0 : (n > 0 ? Q16_MAX : Q16_MIN);
    }
    return q16_sat(div_round_away(n, c));
}

int64_t q48_mul(int64_t a, int64_t b) {
    const uint64_t ua = magnitude(a), ub = magnitude(b);
    // Both below 2^31 (every Q16.16 operand, most Q48.16 ones): |a*b| < 2^62, inside the
    // domain, so the check's 64-bit division (a libgcc call on the M0+) is skipped.
    const bool small = ((ua | ub) >> 31) == 0;
    if (!small && ua != 0 && ub != 0 && ua > static_cast<uint64_t>(Q48_MUL_PRODUCT_MAX) / ub) {
        return ((a < 0) == (b < 0)) ? Q48_MAX : Q48_MIN;  // outside the domain: the model raises
    }
    if (small) {  // |a|, |b| < 2^31: both are int32 values
        return shift_round_half_up(smul32_wide(static_cast<int32_t>(a), static_cast<int32_t>(b)));
    }
    return shift_round_half_up(a * b);  // |a*b| <= Q48_MUL_PRODUCT_MAX: no overflow
}

uint64_t isqrt64(uint64_t n) {
    uint64_t root = 0;
    uint64_t bit = 1ull << 62;  // the highest power of four in uint64
    while (bit > n) {
        bit >>= 2;
    }
    while (bit != 0) {
        if (n >= root + bit) {
            n -= root + bit;
            root = (root >> 1) + bit;
        } else {
            root >>= 1;
        }
        bit >>= 2;
    }
    return root;
}

int32_t q16_sqrt(int32_t a) {
    if (a <= 0) {
        return 0;
    }
    // a > 0: the shift is of a non-negative value; the root is below 2^23.5
    return static_cast<int32_t>(isqrt64(static_cast<uint64_t>(a) << Q16_SHIFT));
}

int32_t q16_log2(int32_t a) {
    if (a <= 0) {
        return Q16_MIN;
    }
    int32_t msb = 0;
    for (uint32_t v = static_cast<uint32_t>(a); v > 1u; v >>= 1) {  // ARMv6-M has no CLZ
        ++msb;
    }
    int32_t result = (msb - Q16_SHIFT) * Q16_ONE;  // negative for a < 1.0: multiplied, not shifted
    // the mantissa in [1, 2) as Q1.30; a < 2^31, so msb <= 30 and the shift is a left one
    int64_t y = static_cast<int64_t>(a) << (30 - msb);
    for (int32_t bit = Q16_SHIFT - 1; bit >= 0; --bit) {
        y = static_cast<int64_t>(umul32_wide(static_cast<uint32_t>(y), static_cast<uint32_t>(y)) >> 30);  // y < 2^31: y*y < 2^62
        if (y >= (1LL << 31)) {
            y >>= 1;
            result += 1 << bit;
        }
    }
    return result;
}

int32_t q16_exp2(int32_t x) {
    const int32_t i = x >> Q16_SHIFT;  // floor (arithmetic shift)
    const uint32_t frac = static_cast<uint32_t>(x) & 0xFFFFu;
    if (i >= 15) {
        return Q16_MAX;
    }
    if (i < -17) {
        return 0;
    }
    int64_t m = 1LL << 30;  // 1.0 in Q2.30; stays in [2^30, 2^31)
    for (uint32_t j = 0; j < EXP2_TABLE_LEN; ++j) {
        if ((frac & (1u << (15u - j))) != 0) {
            m = (m * static_cast<int64_t>(EXP2_TABLE_Q30[j]) + (1LL << 29)) >> 30;  // m * table < 2^62
        }
    }
    const int32_t shift = 14 - i;  // in [0, 31]: to Q16.16 and times 2^i, rounding half up
    if (shift == 0) {
        return q16_sat(m);
    }
    return q16_sat((m + (1LL << (shift - 1))) >> shift);
}

int32_t q16_exp(int64_t x) {
    const int32_t xc = q16_sat(x);  // e^x is already 0 below -11.8 and Q16_MAX from 10.4
    const int64_t y = (static_cast<int64_t>(xc) * LOG2E_Q30 + (1LL << 29)) >> 30;  // < 2^62
    return q16_exp2(q16_sat(y));  // without this clamp the argument wraps below x = -22,713
}

int32_t q16_wrap_deg(int32_t a) {
    int32_t r = a % DEG_360;  // (-360, 360), the sign of a
    if (r >= DEG_180) {
        r -= DEG_360;
    } else if (r < -DEG_180) {
        r += DEG_360;
    }
    return r;
}

void q16_rotate_deg(int32_t x, int32_t y, int32_t angle, int32_t* ox, int32_t* oy) {
    int32_t a = q16_wrap_deg(angle);
    int64_t xs = static_cast<int64_t>(x) * (1 << CORDIC_GUARD);  // widened first: x may be INT32_MIN
    int64_t ys = static_cast<int64_t>(y) * (1 << CORDIC_GUARD);
    // CORDIC converges for |angle| <= ~99.9 deg: rotate by 180 first outside +-90
    if (a > DEG_90 || a < -DEG_90) {
        xs = -xs;
        ys = -ys;
        a = q16_wrap_deg(a + DEG_180);  // a in [-180, 180): the sum fits int32
    }
    int32_t z = a * 256;  // Q8.24; |z| <= 90 deg < 2^31, and every step keeps |z| <= 90 deg
    for (uint32_t i = 0; i < CORDIC_N; ++i) {
        const int64_t dx = ys >> i, dy = xs >> i;
        if (z >= 0) {
            xs -= dx;
            ys += dy;
            z -= CORDIC_ATAN_Q24[i];
        } else {
            xs += dx;
            ys -= dy;
            z += CORDIC_ATAN_Q24[i];
        }
    }
    *ox = q16_sat(gain(xs));
    *oy = q16_sat(gain(ys));
}

}  // namespace tinydsm
