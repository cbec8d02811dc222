#include "fixed.hpp"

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

int32_t q16_sat(int64_t x) {
    return x > Q16_MAX ? Q16_MAX : x < Q16_MIN ? Q16_MIN : static_cast<int32_t>(x);
}

int32_t q16_from_int(int32_t n) { return q16_sat(static_cast<int64_t>(n) * Q16_ONE); }

// q16_sat of the int64 sum (difference), in 32 bits: the sum wrapped modulo 2^32 differs
// from the true one exactly when it overflowed, and then its sign differs from both
// operands' (from a's and -b's for the difference); the true value is then beyond the bound
// on a's side.
int32_t q16_add(int32_t a, int32_t b) {
    const int32_t s = static_cast<int32_t>(static_cast<uint32_t>(a) + static_cast<uint32_t>(b));
    if (((a ^ s) & (b ^ s)) < 0) {
        return a < 0 ? Q16_MIN : Q16_MAX;
    }
    return s;
}

int32_t q16_sub(int32_t a, int32_t b) {
    const int32_t s = static_cast<int32_t>(static_cast<uint32_t>(a) - static_cast<uint32_t>(b));
    if (((a ^ b) & (a ^ s)) < 0) {  // a, b of different signs and s not of a's
        return a < 0 ? Q16_MIN : Q16_MAX;
    }
    return s;
}

int32_t q16_abs(int32_t a) { return q16_sat(a < 0 ? -static_cast<int64_t>(a) : static_cast<int64_t>(a)); }

namespace {

constexpr int32_t DEG_90 = 90 * Q16_ONE;
constexpr uint32_t CORDIC_GUARD = 6;  // extra fraction bits carried through the iterations
constexpr int32_t LOG2E32 = static_cast<int32_t>(LOG2E_Q30);    // < 2^31
constexpr int32_t GAIN32 = static_cast<int32_t>(CORDIC_GAIN_Q30);  // < 2^30
constexpr uint32_t CORDIC_SMALL = 1u << 23;  // |x|, |y| below it: the iterations fit int32 (128 mm)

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

// The 24 CORDIC rotation-mode iterations on (xs, ys) with the angle z in Q8.24, in the
// width T (int32 or int64: the caller's bound keeps every value inside T).
template <typename T>
void cordic(T* xs, T* ys, int32_t z) {
    for (uint32_t i = 0; i < CORDIC_N; ++i) {
        const T dx = *ys >> i, dy = *xs >> i;
        if (z >= 0) {
            *xs -= dx;
            *ys += dy;
            z -= CORDIC_ATAN_Q24[i];
        } else {
            *xs += dx;
            *ys -= dy;
            z += CORDIC_ATAN_Q24[i];
        }
    }
}

// a * b for 32-bit operands, exactly, from four 16x16 products: ARMv6-M's MULS gives only
// the low 32 bits, and a widening int64 product is a call to libgcc's __aeabi_lmul. Inlined
// into smul32_wide; umul32_wide is the out-of-line form for the other callers.
__attribute__((always_inline)) inline uint64_t umul32_parts(uint32_t a, uint32_t b) {
    const uint32_t al = a & 0xFFFFu, ah = a >> 16, bl = b & 0xFFFFu, bh = b >> 16;
    const uint32_t ll = al * bl;
    const uint32_t t = ah * bl + (ll >> 16);      // <= (2^16 - 1) * 2^16: no carry out
    const uint32_t w = al * bh + (t & 0xFFFFu);   // likewise
    const uint32_t hi = ah * bh + (t >> 16) + (w >> 16);  // the product < 2^64
    return (static_cast<uint64_t>(hi) << 32) | ((w << 16) | (ll & 0xFFFFu));
}

// |v| of an int32 as a uint32: defined for INT32_MIN too (2^31).
inline uint32_t magnitude32(int32_t v) { return v < 0 ? 0u - static_cast<uint32_t>(v) : static_cast<uint32_t>(v); }

// a * b as an int64, exactly (|a * b| <= 2^62), without __aeabi_lmul: the product of the bit
// patterns ua = a + 2^32 [a < 0] (likewise ub), corrected in the high word, as
// a * b = ua * ub - 2^32 ([a < 0] ub + [b < 0] ua) modulo 2^64.
inline int64_t smul32_wide(int32_t a, int32_t b) {
    const uint32_t ua = static_cast<uint32_t>(a), ub = static_cast<uint32_t>(b);
    const uint64_t p = umul32_parts(ua, ub);
    uint32_t hi = static_cast<uint32_t>(p >> 32);
    if (a < 0) {
        hi -= ub;
    }
    if (b < 0) {
        hi -= ua;
    }
    return static_cast<int64_t>((static_cast<uint64_t>(hi) << 32) | static_cast<uint32_t>(p));
}

// The leading zero bits of v != 0, in [0, 31]: a binary search, as ARMv6-M has no CLZ.
__attribute__((always_inline)) inline uint32_t leading_zeros(uint32_t v) {
    uint32_t s = 0;
    if ((v >> 16) == 0) {
        v <<= 16;
        s += 16;
    }
    if ((v >> 24) == 0) {
        v <<= 8;
        s += 8;
    }
    if ((v >> 28) == 0) {
        v <<= 4;
        s += 4;
    }
    if ((v >> 30) == 0) {
        v <<= 2;
        s += 2;
    }
    return (v >> 31) == 0 ? s + 1 : s;
}

// (y * y) >> 30 for y < 2^31, exactly, from three 16x16 products: with y = h * 2^16 + l
// (h < 2^15), y*y = h*h * 2^32 + h*l * 2^17 + l*l, and floor(floor(X / m) / n) = floor(X / mn)
// gives (y*y) >> 30 = 4 h*h + ((h*l + (l*l >> 17)) >> 13). Each term is below 2^32 (the
// result too, as y*y < 2^62), so uint32 holds them.
inline uint32_t square_shr30(uint32_t y) {
    const uint32_t h = y >> 16, l = y & 0xFFFFu;
    return ((h * h) << 2) + ((h * l + ((l * l) >> 17)) >> 13);
}

// (u1 * 2^32 + u0) / v and its remainder, for u1 < v (so the quotient fits 32 bits), from
// 32/32 divisions alone: Knuth's algorithm D with 16-bit digits and the divisor normalised
// to bit 31 (Hacker's Delight, 2nd ed., Fig. 9-3, divlu). Each digit estimate q = un / vn1
// is at most 2 too large and the loop corrects it; every product and sum below fits 32 bits,
// and the multiply-and-subtract steps wrap modulo 2^32 to a true value below v.
uint32_t divlu(uint32_t u1, uint32_t u0, uint32_t v, uint32_t* rem) {
    constexpr uint32_t B = 1u << 16;
    const uint32_t s = leading_zeros(v);
    v <<= s;  // normalised: bit 31 set
    const uint32_t vn1 = v >> 16, vn0 = v & 0xFFFFu;  // vn1 >= 2^15
    const uint32_t un32 = s == 0 ? u1 : (u1 << s) | (u0 >> (32u - s));  // < v: u1 < v before the shift
    const uint32_t un10 = u0 << s;
    const uint32_t un1 = un10 >> 16, un0 = un10 & 0xFFFFu;
    uint32_t q1 = un32 / vn1;
    uint32_t rhat = un32 - q1 * vn1;
    while (q1 >= B || q1 * vn0 > ((rhat << 16) | un1)) {  // q1 < B before the product: < 2^32
        --q1;
        rhat += vn1;
        if (rhat >= B) {
            break;
        }
    }
    const uint32_t un21 = (un32 << 16) + un1 - q1 * v;  // the remainder of (un32, un1) / v
    uint32_t q0 = un21 / vn1;
    rhat = un21 - q0 * vn1;
    while (q0 >= B || q0 * vn0 > ((rhat << 16) | un0)) {
        --q0;
        rhat += vn1;
        if (rhat >= B) {
            break;
        }
    }
    *rem = ((un21 << 16) + un0 - q0 * v) >> s;
    return (q1 << 16) + q0;
}

}  // namespace

uint64_t umul32_wide(uint32_t a, uint32_t b) { return umul32_parts(a, b); }

int32_t q16_mul(int32_t a, int32_t b) {
    return q16_sat(shift_round_half_up(smul32_wide(a, b)));  // |a*b| <= 2^62
}

int64_t q48_mul(int64_t a, int64_t b) {
    // Both int32 values (every Q16.16 operand, most Q48.16 ones): |a*b| <= 2^62, inside the
    // domain, so the check's 64-bit division (a libgcc call on the M0+) is skipped.
    if (a == static_cast<int32_t>(a) && b == static_cast<int32_t>(b)) {
        return shift_round_half_up(smul32_wide(static_cast<int32_t>(a), static_cast<int32_t>(b)));
    }
    const uint64_t ua = magnitude(a), ub = magnitude(b);
    if (ua != 0 && ub != 0 && ua > static_cast<uint64_t>(Q48_MUL_PRODUCT_MAX) / ub) {
        return ((a < 0) == (b < 0)) ? Q48_MAX : Q48_MIN;  // outside the domain: the model raises
    }
    return shift_round_half_up(a * b);  // |a*b| <= Q48_MUL_PRODUCT_MAX: no overflow
}

uint64_t udivmod64_32(uint64_t n, uint32_t d, uint32_t* rem) {
    if (d == 0) {
        *rem = 0;
        return 0;  // outside the domain
    }
    uint32_t hi = static_cast<uint32_t>(n >> 32);
    const uint32_t lo = static_cast<uint32_t>(n);
    if (hi == 0) {  // one 32/32 division
        const uint32_t q = lo / d;
        *rem = lo - q * d;
        return q;
    }
    uint32_t qhi = 0;
    if (hi >= d) {  // the high word's quotient first, leaving hi < d for divlu
        qhi = hi / d;
        hi -= qhi * d;
    }
    return (static_cast<uint64_t>(qhi) << 32) | divlu(hi, lo, d, rem);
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
    // On the magnitudes (both below 2^63 here), one division: the remainder comes with the
    // quotient. A divisor below 2^32 (every int32 caller's) takes 32/32 divisions (on the
    // device, the SIO divider), as M0+ has none; only a wider one calls libgcc's.
    const uint64_t an = magnitude(num), ad = magnitude(den);
    uint64_t q = 0;
    if ((ad >> 32) == 0) {
        const uint32_t d32 = static_cast<uint32_t>(ad);
        uint32_t r = 0;
        q = udivmod64_32(an, d32, &r);
        if (r >= d32 - r) {  // |r| >= |den| / 2, without forming 2|r| (r = 0 never: ad > 0)
            ++q;  // q < 2^62 here unless ad = 1, where r = 0
        }
    } else {
        q = an / ad;
        const uint64_t r = an - q * ad;
        if (r >= ad - r) {
            ++q;
        }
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

uint64_t isqrt64(uint64_t n) {
    if ((n >> 32) == 0) {
        // The same digit-by-digit loop in uint32 (16 iterations): for n < 2^32 every value
        // it forms (root + bit, root, n) stays below 2^32, so the 64-bit one gives the same root.
        uint32_t n32 = static_cast<uint32_t>(n);
        uint32_t root = 0;
        uint32_t bit = 1u << 30;
        while (bit > n32) {
            bit >>= 2;
        }
        while (bit != 0) {
            if (n32 >= root + bit) {
                n32 -= root + bit;
                root = (root >> 1) + bit;
            } else {
                root >>= 1;
            }
            bit >>= 2;
        }
        return root;
    }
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
    const uint32_t v = static_cast<uint32_t>(a);
    const int32_t msb = 31 - static_cast<int32_t>(leading_zeros(v));
    int32_t result = (msb - Q16_SHIFT) * Q16_ONE;  // negative for a < 1.0: multiplied, not shifted
    // the mantissa in [1, 2) as Q1.30; a < 2^31, so msb <= 30 and the shift is a left one
    uint32_t y = v << (30 - msb);
    // A power of two (2.0: the difficulty of a skill without prerequisites) has y = 1.0,
    // which squares to itself: no fraction bit is set, and the loop would change nothing.
    if (y == (1u << 30)) {
        return result;
    }
    for (int32_t bit = Q16_SHIFT - 1; bit >= 0; --bit) {
        y = square_shr30(y);  // y in [2^30, 2^31): y*y >> 30 in [2^30, 2^32)
        if (y >= (1u << 31)) {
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
            // m * table < 2^62, both factors non-negative: the product without __aeabi_lmul
            const uint32_t factor = static_cast<uint32_t>(EXP2_TABLE_Q30[j]);
            const uint64_t p = umul32_wide(static_cast<uint32_t>(m), factor);
            m = static_cast<int64_t>((p + (1ull << 29)) >> 30);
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
    const int64_t y = (smul32_wide(xc, LOG2E32) + (1LL << 29)) >> 30;  // |xc * log2(e)| < 2^62
    return q16_exp2(q16_sat(y));  // without this clamp the argument wraps below x = -22,713
}

int32_t q16_wrap_deg(int32_t a) {
    if (a >= -DEG_180 && a < DEG_180) {
        return a;  // already the one value of [-180, 180) congruent to a: no division
    }
    // a % DEG_360 as C truncates it ((-360, 360), the sign of a), from |a| by unsigned division:
    // the core's only signed division would link libgcc's __divsi3 (460 B of flash) for it alone
    const int32_t m = static_cast<int32_t>(magnitude32(a) % static_cast<uint32_t>(DEG_360));
    int32_t r = a < 0 ? -m : m;
    if (r >= DEG_180) {
        r -= DEG_360;
    } else if (r < -DEG_180) {
        r += DEG_360;
    }
    return r;
}

void q16_rotate_deg(int32_t x, int32_t y, int32_t angle, int32_t* ox, int32_t* oy) {
    int32_t a = q16_wrap_deg(angle);
    // CORDIC converges for |angle| <= ~99.9 deg: rotate by 180 first outside +-90
    const bool flip = a > DEG_90 || a < -DEG_90;
    if (flip) {
        a = q16_wrap_deg(a + DEG_180);  // a in [-180, 180): the sum fits int32
    }
    const int32_t z = a * 256;  // Q8.24; |z| <= 90 deg < 2^31, and every step keeps |z| <= 90 deg
    if (magnitude32(x) < CORDIC_SMALL && magnitude32(y) < CORDIC_SMALL) {
        // The iterations in int32 (no __ashrdi3, no 64-bit add): |x|, |y| < 2^23 gives
        // |(xs, ys)| < 2^29.5, the gain 1.65 and each step's floor error (< sqrt 2 per step)
        // keep every intermediate below 2^30.3, so each value is the int64 path's exactly.
        int32_t xs = x * (1 << CORDIC_GUARD);
        int32_t ys = y * (1 << CORDIC_GUARD);
        if (flip) {
            xs = -xs;
            ys = -ys;
        }
        cordic(&xs, &ys, z);
        // gain(): floor((v*G + 2^35) / 2^36) with |v| < 2^31, so v*G < 2^61 is one product;
        // the result is below 2^25 and needs no saturation.
        *ox = static_cast<int32_t>((smul32_wide(xs, GAIN32) + (1LL << 35)) >> 36);
        *oy = static_cast<int32_t>((smul32_wide(ys, GAIN32) + (1LL << 35)) >> 36);
        return;
    }
    int64_t xs = static_cast<int64_t>(x) * (1 << CORDIC_GUARD);  // widened first: x may be INT32_MIN
    int64_t ys = static_cast<int64_t>(y) * (1 << CORDIC_GUARD);
    if (flip) {
        xs = -xs;
        ys = -ys;
    }
    cordic(&xs, &ys, z);
    *ox = q16_sat(gain(xs));
    *oy = q16_sat(gain(ys));
}

}  // namespace tinydsm
