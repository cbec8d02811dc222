// Fixed-point arithmetic of the DSM decision path (tinydsm/model/fixed.py; docs/fixed-point.md).
//
// Bit for bit the model's functions, in int32_t and int64_t alone (no __int128): every
// product that can leave int32 is formed in int64 (from 16x16 MULS, umul32_wide, on the step
// path; ARMv6-M's MULS keeps only the low word and __aeabi_lmul is a call), overflow
// saturates, quotients round half away from zero, products half up. A negative value is
// never shifted left (it is multiplied by 2^k); right shifts of negative values are
// arithmetic and unsigned-to-signed conversions modular (compiler.hpp checks both). Where the model raises ValueError (outside a domain
// narrower than the argument types) the runtime returns the value stated on the function;
// the callers' bounds keep every use inside the domain.
#ifndef TINYDSM_FIXED_HPP
#define TINYDSM_FIXED_HPP

#include <stdint.h>

#include "compiler.hpp"

namespace tinydsm {

constexpr int32_t Q16_SHIFT = 16;
constexpr int32_t Q16_ONE = 65536;
constexpr int32_t Q16_HALF = 32768;
constexpr int32_t Q16_MAX = 2147483647;
constexpr int32_t Q16_MIN = -Q16_MAX - 1;
constexpr int64_t Q48_MAX = 9223372036854775807LL;
constexpr int64_t Q48_MIN = -Q48_MAX - 1;
/// The largest |a * b| that q48_mul takes: a*b + 2^15 fits int64 for both signs.
constexpr int64_t Q48_MUL_PRODUCT_MAX = Q48_MAX - Q16_HALF;
constexpr int32_t DEG_180 = 180 * Q16_ONE;
constexpr int32_t DEG_360 = 360 * Q16_ONE;

// The pinned tables: the integer literals of tinydsm/model/fixed.py (tests/csrc/test_fixed_equality.py
// reads them back through the C API and compares them with the model's).
constexpr uint32_t EXP2_TABLE_LEN = 16;
/// 2^(2^-j) in Q2.30 for j = 1..16.
extern const int32_t EXP2_TABLE_Q30[EXP2_TABLE_LEN];  // each < 2^31
/// log2(e) in Q2.30.
constexpr int64_t LOG2E_Q30 = 1549082005;
constexpr uint32_t CORDIC_N = 24;
/// atan(2^-i) in degrees, Q8.24, i = 0..23.
extern const int32_t CORDIC_ATAN_Q24[CORDIC_N];
/// 1 / prod sqrt(1 + 2^-2i) over the 24 iterations, Q2.30.
constexpr int64_t CORDIC_GAIN_Q30 = 652032874;

/// a * b, exactly, from four 16x16 products (MULS gives only the low 32 bits; a 64-bit
/// product would call __aeabi_lmul). O(1). Total. C-only.
uint64_t umul32_wide(uint32_t a, uint32_t b);

/// x clamped to the int32 range. O(1). Total.
int32_t q16_sat(int64_t x);

/// n * 2^16, saturated (the product in int64, never a shift of a negative n). O(1). Total.
int32_t q16_from_int(int32_t n);

/// a + b, a - b, |a| formed in int64 and saturated (|INT32_MIN| gives Q16_MAX). O(1). Total.
int32_t q16_add(int32_t a, int32_t b);
int32_t q16_sub(int32_t a, int32_t b);
int32_t q16_abs(int32_t a);

/// Q16.16 product, rounded half up ((a*b + 2^15) >> 16 in int64), saturated. O(1). Total.
int32_t q16_mul(int32_t a, int32_t b);

/// n / d, and n % d into *rem, for a uint64 n and a uint32 d, from 32/32 divisions alone (on
/// the device the SIO divider; ARMv6-M has no UDIV), never libgcc's 64-bit division: one when
/// n < 2^32, else at most three (Knuth's algorithm D, 16-bit digits). O(1). Domain: d != 0;
/// d = 0 gives 0 and *rem = 0. C-only (the model's // and %).
uint64_t udivmod64_32(uint64_t n, uint32_t d, uint32_t* rem);

/// round(num / den), halves away from zero, from C's truncating / and % (never forms 2|r|).
/// O(1). Domain: den != 0, num and den != INT64_MIN. Outside it: den = 0 gives 0; an
/// INT64_MIN operand gives the truncated quotient of the operands saturated to +-INT64_MAX
/// (the model raises or is unbounded there; no caller reaches it).
int64_t div_round_away(int64_t num, int64_t den);

/// Q16.16 quotient a / b, rounded half away from zero, saturated; b = 0 gives 0 for a = 0,
/// else the saturated sign of a. O(1) (one 64-bit division). Total.
int32_t q16_div(int32_t a, int32_t b);

/// a * b / c with one rounding (half away from zero), saturated; c = 0 gives the saturated
/// sign of a * b (0 when it is 0). O(1). Total.
int32_t q16_muldiv(int32_t a, int32_t b, int32_t c);

/// Q16.16 x Q16.16 into Q48.16 (int64), rounded half up. O(1) (one 64-bit product, formed
/// only after the operands' magnitudes are checked). Domain: |a * b| <= Q48_MUL_PRODUCT_MAX;
/// outside it (the model raises) the result saturates to Q48_MAX or Q48_MIN by the
/// product's sign, with no overflow.
int64_t q48_mul(int64_t a, int64_t b);

/// floor(sqrt(n)), bit by bit (32 iterations, no multiply; in uint32 with 16 for n < 2^32).
/// O(1). Total.
uint64_t isqrt64(uint64_t n);

/// Square root of a Q16.16 value, floored; a <= 0 gives 0. O(1). Total.
int32_t q16_sqrt(int32_t a);

/// log2 of a Q16.16 value in Q16.16 (<= 2 ulp): msb by a binary search (ARMv6-M has no CLZ),
/// then 16 squarings of the Q1.30 mantissa (y*y >> 30 from three 16x16 products), none for
/// a power of two. a <= 0 gives Q16_MIN. O(1). Total.
int32_t q16_log2(int32_t a);

/// 2^x in Q16.16 for Q16.16 x, saturated: 2^i times one table factor per set fraction bit.
/// x >= 15.0 gives Q16_MAX, x < -17.0 gives 0. O(1). Total on int32.
int32_t q16_exp2(int32_t x);

/// e^x in Q16.16 for int64 Q16.16 x: x clamped to int32, x * log2(e) rounded to Q16.16 in
/// int64, that clamped to int32, then q16_exp2 (docs/fixed-point.md, "exp"). O(1). Total.
int32_t q16_exp(int64_t x);

/// The angle a (Q16.16 degrees) wrapped to [-180, 180): a itself when already there, else
/// truncating % and a sign fix, never forming a + 180. O(1). Total, exact.
int32_t q16_wrap_deg(int32_t a);

/// Rotate (x, y) by `angle` degrees counter-clockwise: CORDIC in rotation mode, 24
/// iterations, 6 guard bits in int64, the gain product split at bit 32, each component
/// saturated; the same values in int32 when |x|, |y| < 2^23, where nothing can leave it.
/// Writes *ox, *oy. O(24). Total on int32.
void q16_rotate_deg(int32_t x, int32_t y, int32_t angle, int32_t* ox, int32_t* oy);

}  // namespace tinydsm

#endif
