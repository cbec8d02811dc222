"""Fixed-point arithmetic of the DSM decision path (docs/fixed-point.md has the table).

Every quantity the agent decides on is an integer. Most are Q16.16 in an
int32 (``q16_*``); the motivation product is Q16.16 in an int64 (``q48_*``)
because n * p * d reaches about 38,800 for the default graph (motivation.py).

Every contract here is one that C on a Cortex-M0+ meets with int32 and int64
alone (no __int128): each docstring names the C argument types and the domain,
and every intermediate of that domain fits int64 (tests/model/c_ints.py ports
each function with checked C widths and the tests compare them).

Defined behaviour, identical in Python and C++ (csrc/src/fixed.hpp):
- overflow saturates to the type's range, never wraps;
- a domain narrower than the argument types is a precondition: the model
  raises ValueError outside it (the C++ returns the value its header states,
  saturated, never undefined behaviour), and the callers' bounds,
  from the config caps, keep every use inside it;
- products round half up: (a*b + 2^15) >> 16 with an arithmetic shift;
- quotients round half away from zero; division by zero saturates by sign;
- right shifts of negative values are arithmetic (floor), as GCC defines them;
  a negative value is never shifted left: it is multiplied by 2^k instead;
- sqrt, log2, exp2/exp, the angle wrap and the rotation are integer
  algorithms with the error bounds stated on each function (tested).

Floats appear only in the named conversions used for configs, metrics and
plots (``q16_from_float``, ``q16_to_float``), never in a decision.
"""

from __future__ import annotations

import math

__all__ = [
    "Q16_SHIFT", "Q16_ONE", "Q16_HALF", "Q16_MAX", "Q16_MIN", "Q48_MAX", "Q48_MIN",
    "q16_sat", "q16_from_int", "q16_from_float", "q16_to_float",
    "q16_add", "q16_sub", "q16_mul", "q16_div", "q16_muldiv", "q16_abs",
    "q48_mul", "Q48_MUL_PRODUCT_MAX", "div_round_away",
    "isqrt64", "q16_sqrt", "q16_log2", "q16_exp2", "q16_exp",
    "DEG_180", "DEG_360", "q16_wrap_deg", "q16_rotate_deg",
    "EXP2_TABLE_Q30", "CORDIC_ATAN_Q24", "CORDIC_GAIN_Q30", "LOG2E_Q30",
]

Q16_SHIFT = 16
Q16_ONE = 1 << Q16_SHIFT
Q16_HALF = 1 << (Q16_SHIFT - 1)
Q16_MAX = (1 << 31) - 1
Q16_MIN = -(1 << 31)
Q48_MAX = (1 << 63) - 1
Q48_MIN = -(1 << 63)


def q16_sat(x: int) -> int:
    """Clamp an integer to the int32 range."""
    return Q16_MAX if x > Q16_MAX else Q16_MIN if x < Q16_MIN else x


def q16_from_int(n: int) -> int:
    """n * 2^16 saturated; n int32 (C: the product in int64, never a shift of a negative n)."""
    return q16_sat(n * Q16_ONE)


def q16_from_float(x: float) -> int:
    """Config-time conversion, round half away from zero, saturating.

    Exact for every float: x * 2^16 is an exact double scaling.
    """
    if math.isnan(x):
        raise ValueError("NaN has no fixed-point value")
    if math.isinf(x) or abs(x) >= 1 << 16:  # beyond the int32 range: saturate before scaling
        return Q16_MAX if x > 0 else Q16_MIN
    scaled = abs(x) * Q16_ONE
    mag = math.floor(scaled)
    if scaled - mag >= 0.5:
        mag += 1
    return q16_sat(mag if x >= 0 else -mag)


def q16_to_float(q: int) -> float:
    """Lossless for int32 Q16.16 (and for int64 Q48.16 below 2^53)."""
    return q / Q16_ONE


# add, sub, abs: int32 arguments; C forms the sum, difference or |a| in int64, then saturates.


def q16_add(a: int, b: int) -> int:
    return q16_sat(a + b)


def q16_sub(a: int, b: int) -> int:
    return q16_sat(a - b)


def q16_abs(a: int) -> int:
    return q16_sat(abs(a))  # |INT32_MIN| saturates to Q16_MAX


def _shift_round_half_up(p: int) -> int:
    # floor((p + 2^15) / 2^16): Python's >> floors, as an arithmetic shift does in C++.
    return (p + Q16_HALF) >> Q16_SHIFT


def _gain(v: int) -> int:
    """round_half_up(v * CORDIC_GAIN_Q30 / 2^36) for |v| < 2^39, every intermediate in int64.

    v * G itself would need 69 bits, so v is split as hi * 2^32 + lo with
    hi = v >> 32 (arithmetic, |hi| < 2^7) and lo = v & (2^32 - 1) (a uint32):
    lo * G + 2^35 < 2^62 (one 32x32->64 multiply), hi * G < 2^37, and
    floor((v*G + 2^35) / 2^36) = (hi*G + ((lo*G + 2^35) >> 32)) >> 4 exactly.
    """
    hi, lo = v >> 32, v & 0xFFFF_FFFF
    low = lo * CORDIC_GAIN_Q30 + (1 << (_GAIN_SHIFT - 1))
    return (hi * CORDIC_GAIN_Q30 + (low >> 32)) >> (_GAIN_SHIFT - 32)


def q16_mul(a: int, b: int) -> int:
    """Q16.16 product of int32 a, b, rounded half up, saturated. Exact to 0.5 ulp.

    C: |a*b| <= 2^62 in int64, so a*b + 2^15 cannot overflow.
    """
    return q16_sat(_shift_round_half_up(a * b))


#: The largest |a * b| that ``q48_mul`` takes: a*b + 2^15 must fit int64 for both signs.
Q48_MUL_PRODUCT_MAX = Q48_MAX - Q16_HALF


def q48_mul(a: int, b: int) -> int:
    """Product of two int64 Q16.16 values into int64 Q48.16, rounded half up. Exact to 0.5 ulp.

    Precondition: |a * b| <= Q48_MUL_PRODUCT_MAX (|a*b| + 2^15 < 2^63), so C forms
    a*b in int64 (__aeabi_lmul) without overflow and the result needs no saturation.
    The motivation's operands meet it by the config caps (docs/fixed-point.md);
    outside it the model raises ValueError, where C would overflow.
    """
    p = a * b
    if not -Q48_MUL_PRODUCT_MAX <= p <= Q48_MUL_PRODUCT_MAX:
        raise ValueError(f"q48_mul({a}, {b}): the product does not fit int64")
    return _shift_round_half_up(p)


def div_round_away(num: int, den: int) -> int:
    """round(num / den) with halves away from zero, for int64 num, den; den != 0.

    C: q = num / den and r = num % den (both truncate toward zero), then one step
    away from zero when |r| >= |den| - |r|, which never forms 2|r| (no overflow).
    Domain: den != 0, den != INT64_MIN and num != INT64_MIN (|num|, |den| fit int64).
    """
    q, r = divmod(abs(num), abs(den))  # for non-negative operands floor is truncation
    if r >= abs(den) - r:
        q += 1
    return q if (num >= 0) == (den > 0) else -q


def q16_div(a: int, b: int) -> int:
    """Q16.16 quotient a / b of int32 a, b, rounded half away from zero, saturated.

    Division by zero saturates to the sign of ``a`` (0 / 0 is 0). C: a * 2^16 in int64.
    """
    if b == 0:
        return 0 if a == 0 else (Q16_MAX if a > 0 else Q16_MIN)
    return q16_sat(div_round_away(a * Q16_ONE, b))


def q16_muldiv(a: int, b: int, c: int) -> int:
    """a * b / c of int32 a, b, c with one rounding (half away from zero), saturated.

    c = 0 saturates to the sign of a * b (0 when it is 0). C: |a*b| <= 2^62 in int64.
    """
    if c == 0:
        n = a * b
        return 0 if n == 0 else (Q16_MAX if n > 0 else Q16_MIN)
    return q16_sat(div_round_away(a * b, c))


def isqrt64(n: int) -> int:
    """floor(sqrt(n)) for uint64 n, 0 <= n < 2^64. Exact (bit-by-bit method in C++)."""
    if not 0 <= n < 1 << 64:
        raise ValueError(f"isqrt64 argument {n} outside [0, 2^64)")
    return math.isqrt(n)


def q16_sqrt(a: int) -> int:
    """Square root of an int32 Q16.16 value, floored; a <= 0 gives 0. Error < 1 ulp.

    C: isqrt64 of (uint64)a << 16 (a > 0, so the shift is of a non-negative value).
    """
    if a <= 0:
        return 0
    return isqrt64(a << Q16_SHIFT)


def q16_log2(a: int) -> int:
    """log2 of an int32 Q16.16 value, in Q16.16. Error <= 2 ulp; a <= 0 gives Q16_MIN.

    Integer part from the most significant bit, then 16 fractional bits by
    repeated squaring of the mantissa held in Q1.30 (y < 2^31, so y*y < 2^62 in int64).
    """
    if a <= 0:
        return Q16_MIN
    msb = a.bit_length() - 1  # C: a binary search for the leading zeros (ARMv6-M has no CLZ)
    result = (msb - Q16_SHIFT) * Q16_ONE  # negative for a < 1.0: multiplied, not shifted
    # mantissa y in [1, 2) as Q1.30
    y = a << (30 - msb) if msb <= 30 else a >> (msb - 30)
    for bit in range(Q16_SHIFT - 1, -1, -1):
        y = (y * y) >> 30
        if y >= 1 << 31:
            y >>= 1
            result += 1 << bit
    return result


# The tables are specified by these literals; tests/model/test_fixed.py checks each against
# its float derivation (shown in the comment), which is not itself part of the specification.

#: 2^(2^-j) in Q2.30 for j = 1..16: the factors of 2^f, one per fraction bit.
#: round(2.0 ** (2.0 ** -j) * 2**30)
EXP2_TABLE_Q30 = (
    1518500250, 1276901417, 1170923762, 1121280436, 1097253708, 1085434106, 1079572136, 1076653033,
    1075196443, 1074468888, 1074105294, 1073923544, 1073832680, 1073787251, 1073764537, 1073753181,
)
#: log2(e) in Q2.30, for exp(x) = 2^(x log2 e): round(math.log2(math.e) * 2**30).
LOG2E_Q30 = 1549082005


def q16_exp2(x: int) -> int:
    """2^x for int32 Q16.16 x, in Q16.16, saturated. Relative error <= 2^-26 + 1 ulp.

    2^x = 2^i * prod over set fraction bits j of 2^(2^-j) (table EXP2_TABLE_Q30).
    C: i = x >> 16 (arithmetic), frac = (uint32)x & 0xFFFF; the mantissa m stays
    in [2^30, 2^31), so m * table < 2^62 in int64. x outside int32 raises ValueError.
    """
    if not Q16_MIN <= x <= Q16_MAX:
        raise ValueError(f"q16_exp2 argument {x} outside int32")
    i = x >> Q16_SHIFT  # floor
    frac = x & (Q16_ONE - 1)
    if i >= 15:
        return Q16_MAX
    if i < -17:
        return 0
    m = 1 << 30  # 1.0 in Q2.30
    for j in range(16):
        if frac & (1 << (15 - j)):
            m = (m * EXP2_TABLE_Q30[j] + (1 << 29)) >> 30
    # m in [2^30, 2^31): shift to Q16.16 and apply 2^i, rounding half up
    shift = 14 - i
    if shift <= 0:
        return q16_sat(m << -shift)
    return q16_sat((m + (1 << (shift - 1))) >> shift)


def q16_exp(x: int) -> int:
    """e^x for int64 Q16.16 x (any value), in Q16.16. Error <= 2 ulp + 2^-16 relative for |x| <= 16.

    The relative term comes from rounding x * log2(e) to Q16.16 before exp2; for
    x <= 0 (the SA acceptance test) the result is below 1 and the error below 1 ulp.
    Both saturations leave the value unchanged and keep C inside int64: x is clamped
    to int32 first (e^x is already 0 below -11.8 and Q16_MAX from 10.4), so
    |x * LOG2E_Q30| < 2^62; the exp2 argument is clamped to int32, where exp2 is
    already 0 (below -17) or Q16_MAX (from 15).
    """
    x = q16_sat(x)
    # x * log2(e) in Q16.16, rounded half up from Q16.46
    return q16_exp2(q16_sat((x * LOG2E_Q30 + (1 << 29)) >> 30))


DEG_180 = 180 << Q16_SHIFT
DEG_360 = 360 << Q16_SHIFT
_DEG_90 = 90 << Q16_SHIFT


def q16_wrap_deg(a: int) -> int:
    """Wrap an int32 Q16.16 angle in degrees to [-180, 180). Exact, total on int32.

    The floor modulo here gives the one value of [-180, 180) congruent to ``a``
    mod 360; C reaches the same value with its truncating % and a sign fix
    (r = a % DEG_360, then r -= DEG_360 if r >= DEG_180, r += DEG_360 if
    r < -DEG_180), which never forms a + 180 (that would overflow near INT32_MAX).
    """
    return (a + DEG_180) % DEG_360 - DEG_180


#: CORDIC tables: atan(2^-i) in degrees, Q8.24, i = 0..23:
#: round(math.degrees(math.atan(2.0 ** -i)) * 2**24)
CORDIC_ATAN_Q24 = (
    754974720, 445687602, 235489088, 119537938, 60000934, 30029717, 15018523, 7509720,
    3754917, 1877466, 938734, 469367, 234684, 117342, 58671, 29335,
    14668, 7334, 3667, 1833, 917, 458, 229, 115,
)
#: ... and the gain 1 / prod sqrt(1 + 2^-2i) over the 24 iterations in Q2.30:
#: round(2**30 / math.prod(math.sqrt(1 + 2.0 ** (-2 * i)) for i in range(24)))
CORDIC_GAIN_Q30 = 652032874
_CORDIC_N = len(CORDIC_ATAN_Q24)
_CORDIC_GUARD = 6  # extra fraction bits carried through the iterations
_GAIN_SHIFT = 30 + _CORDIC_GUARD


def q16_rotate_deg(x: int, y: int, angle: int) -> tuple[int, int]:
    """Rotate the Q16.16 vector (x, y) by ``angle`` degrees (Q16.16, counter-clockwise).

    CORDIC in rotation mode with 24 iterations and 6 guard bits in int64. Total on
    int32 x, y, angle: every intermediate fits int64 (|x * 2^6| < 2^37, grown by the
    CORDIC gain 1.65 and sqrt 2 to < 2^39), the gain product is split (``_gain``) and
    each component saturates to int32. Error per component <= 3 ulp + |v| * 2^-21
    for |x|, |y| < 2^30 (16,384 mm), where no component saturates.
    """
    a = q16_wrap_deg(angle)
    xs, ys = x * (1 << _CORDIC_GUARD), y * (1 << _CORDIC_GUARD)  # int64; multiplied: x may be negative
    # CORDIC converges for |angle| <= ~99.9 deg: rotate by 180 first when outside +-90
    if a > _DEG_90 or a < -_DEG_90:
        xs, ys = -xs, -ys  # in int64: -INT32_MIN does not fit int32
        a = q16_wrap_deg(a + DEG_180)
    z = a * (1 << 8)  # Q8.24; |z| <= 90 * 2^24 < 2^31
    for i in range(_CORDIC_N):
        dx, dy = ys >> i, xs >> i
        if z >= 0:
            xs, ys, z = xs - dx, ys + dy, z - CORDIC_ATAN_Q24[i]
        else:
            xs, ys, z = xs + dx, ys - dy, z + CORDIC_ATAN_Q24[i]
    return q16_sat(_gain(xs)), q16_sat(_gain(ys))
