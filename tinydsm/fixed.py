"""Fixed-point arithmetic of the DSM decision path (docs/fixed-point.md has the table).

Every quantity the agent decides on is an integer. Most are Q16.16 in an
int32 (``q16_*``); the motivation product is Q16.16 in an int64 (``q48_*``)
because n * p * d reaches about 60,000 for the default graph.

Defined behaviour, identical in Python and C++ (csrc/tinydsm/fixed.hpp):
- overflow saturates to the type's range, never wraps;
- products round half up: (a*b + 2^15) >> 16 with an arithmetic shift;
- quotients round half away from zero; division by zero saturates by sign;
- sqrt, log2, exp2/exp, the angle wrap and the rotation are integer
  algorithms with the error bounds stated on each function (tested).

Floats appear only in the named conversions used for configs, metrics and
plots (``q16_from_float``, ``q16_to_float``), never in a decision.
"""

from __future__ import annotations

import math

__all__ = [
    "Q16_SHIFT", "Q16_ONE", "Q16_HALF", "Q16_MAX", "Q16_MIN", "Q48_MAX", "Q48_MIN",
    "q16_sat", "q48_sat", "q16_from_int", "q16_from_float", "q16_to_float",
    "q16_add", "q16_sub", "q16_mul", "q16_div", "q16_muldiv", "q16_abs",
    "q48_mul", "isqrt64", "q16_sqrt", "q16_log2", "q16_exp2", "q16_exp",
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


def q48_sat(x: int) -> int:
    """Clamp an integer to the int64 range."""
    return Q48_MAX if x > Q48_MAX else Q48_MIN if x < Q48_MIN else x


def q16_from_int(n: int) -> int:
    return q16_sat(n << Q16_SHIFT)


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


def q16_add(a: int, b: int) -> int:
    return q16_sat(a + b)


def q16_sub(a: int, b: int) -> int:
    return q16_sat(a - b)


def q16_abs(a: int) -> int:
    return q16_sat(abs(a))


def _shift_round_half_up(p: int) -> int:
    # floor((p + 2^15) / 2^16): Python's >> floors, as an arithmetic shift does in C++.
    return (p + Q16_HALF) >> Q16_SHIFT


def q16_mul(a: int, b: int) -> int:
    """Q16.16 product, rounded half up, saturated. Exact to 0.5 ulp."""
    return q16_sat(_shift_round_half_up(a * b))


def q48_mul(a: int, b: int) -> int:
    """Product of two Q16.16 values of any width into int64 Q48.16, rounded half up.

    In C++ the 128-bit intermediate is avoided by the callers' ranges: both
    operands are below 2^47 in magnitude in every use (motivation).
    """
    return q48_sat(_shift_round_half_up(a * b))


def _div_round_away(num: int, den: int) -> int:
    """round(num / den) with halves away from zero; den != 0."""
    q, r = divmod(abs(num), abs(den))
    if 2 * r >= abs(den):
        q += 1
    return q if (num >= 0) == (den > 0) else -q


def q16_div(a: int, b: int) -> int:
    """Q16.16 quotient a / b, rounded half away from zero, saturated.

    Division by zero saturates to the sign of ``a`` (0 / 0 is 0).
    """
    if b == 0:
        return 0 if a == 0 else (Q16_MAX if a > 0 else Q16_MIN)
    return q16_sat(_div_round_away(a << Q16_SHIFT, b))


def q16_muldiv(a: int, b: int, c: int) -> int:
    """a * b / c with one rounding (half away from zero), saturated; c != 0."""
    if c == 0:
        n = a * b
        return 0 if n == 0 else (Q16_MAX if n > 0 else Q16_MIN)
    return q16_sat(_div_round_away(a * b, c))


def isqrt64(n: int) -> int:
    """floor(sqrt(n)) for 0 <= n < 2^64. Exact (bit-by-bit method in C++)."""
    if not 0 <= n < 1 << 64:
        raise ValueError(f"isqrt64 argument {n} outside [0, 2^64)")
    return math.isqrt(n)


def q16_sqrt(a: int) -> int:
    """Square root of a non-negative Q16.16 value, floored. Error < 1 ulp."""
    if a <= 0:
        return 0
    return isqrt64(a << Q16_SHIFT)


def q16_log2(a: int) -> int:
    """log2 of a positive Q16.16 value, in Q16.16. Error <= 2 ulp; a <= 0 gives Q16_MIN.

    Integer part from the most significant bit, then 16 fractional bits by
    repeated squaring of the mantissa held in Q1.30.
    """
    if a <= 0:
        return Q16_MIN
    msb = a.bit_length() - 1
    result = (msb - Q16_SHIFT) << Q16_SHIFT
    # mantissa y in [1, 2) as Q1.30
    y = a << (30 - msb) if msb <= 30 else a >> (msb - 30)
    for bit in range(Q16_SHIFT - 1, -1, -1):
        y = (y * y) >> 30
        if y >= 1 << 31:
            y >>= 1
            result += 1 << bit
    return result


#: 2^(2^-j) in Q2.30 for j = 1..16: the factors of 2^f, one per fraction bit.
EXP2_TABLE_Q30 = tuple(round(2.0 ** (2.0 ** -j) * (1 << 30)) for j in range(1, 17))
#: log2(e) in Q2.30, for exp(x) = 2^(x log2 e).
LOG2E_Q30 = round(math.log2(math.e) * (1 << 30))


def q16_exp2(x: int) -> int:
    """2^x for Q16.16 x, in Q16.16, saturated. Relative error <= 2^-26 + 1 ulp.

    2^x = 2^i * prod over set fraction bits j of 2^(2^-j) (table EXP2_TABLE_Q30).
    """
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
    """e^x for Q16.16 x, in Q16.16. Error <= 2 ulp + 2^-16 relative for |x| <= 16.

    The relative term comes from rounding x * log2(e) to Q16.16 before exp2; for
    x <= 0 (the SA acceptance test) the result is below 1 and the error below 1 ulp.
    """
    # x * log2(e) in Q16.16, rounded half up from Q16.46
    return q16_exp2((x * LOG2E_Q30 + (1 << 29)) >> 30)


DEG_180 = 180 << Q16_SHIFT
DEG_360 = 360 << Q16_SHIFT


def q16_wrap_deg(a: int) -> int:
    """Wrap a Q16.16 angle in degrees to [-180, 180). Exact.

    Uses the floor modulo (Python's %); C++ corrects the sign of its remainder.
    """
    return (a + DEG_180) % DEG_360 - DEG_180


# CORDIC tables: atan(2^-i) in degrees, Q8.24, and the gain 1/prod sqrt(1 + 2^-2i) in Q2.30.
_CORDIC_N = 24
CORDIC_ATAN_Q24 = tuple(round(math.degrees(math.atan(2.0 ** -i)) * (1 << 24)) for i in range(_CORDIC_N))
CORDIC_GAIN_Q30 = round((1 << 30) / math.prod(math.sqrt(1 + 2.0 ** (-2 * i)) for i in range(_CORDIC_N)))
_CORDIC_GUARD = 6  # extra fraction bits carried through the iterations


def q16_rotate_deg(x: int, y: int, angle: int) -> tuple[int, int]:
    """Rotate the Q16.16 vector (x, y) by ``angle`` degrees (Q16.16, counter-clockwise).

    CORDIC in rotation mode with 24 iterations and 6 guard bits in int64.
    Error per component <= 3 ulp + |v| * 2^-21. |x|, |y| must be below 2^30
    (16,384 mm): the model's poses are far inside that.
    """
    a = q16_wrap_deg(angle)
    # CORDIC converges for |angle| <= ~99.9 deg: rotate by 180 first when outside +-90
    if a > (90 << Q16_SHIFT) or a < -(90 << Q16_SHIFT):
        x, y = -x, -y
        a = q16_wrap_deg(a + DEG_180)
    z = a << 8  # Q8.24
    xs, ys = x << _CORDIC_GUARD, y << _CORDIC_GUARD
    for i in range(_CORDIC_N):
        dx, dy = ys >> i, xs >> i
        if z >= 0:
            xs, ys, z = xs - dx, ys + dy, z - CORDIC_ATAN_Q24[i]
        else:
            xs, ys, z = xs + dx, ys - dy, z + CORDIC_ATAN_Q24[i]
    half = 1 << (30 + _CORDIC_GUARD - 1)
    return (
        q16_sat((xs * CORDIC_GAIN_Q30 + half) >> (30 + _CORDIC_GUARD)),
        q16_sat((ys * CORDIC_GAIN_Q30 + half) >> (30 + _CORDIC_GUARD)),
    )
