"""C-width ports of the fixed-point model, for the tests (docs/fixed-point.md, "C++ formulation").

Each ``c_*`` function is the model function written as csrc/ writes it for a
Cortex-M0+ (int32 and int64 only, no __int128), with every intermediate passed
through a width check: ``i32``, ``i64``, ``u32`` and ``u64`` raise CWidthError
when a C value of that type could not hold the number. A port that runs to its
end is therefore one whose C twin neither overflows nor hits undefined
behaviour, and the tests compare its result with the model's.

Only what C defines (with GCC, as C++20 mandates) is used:
- ``/`` and ``%`` truncate toward zero (``tdiv``, ``trem``), never Python's floor;
- ``>>`` of a negative value is arithmetic (``sar``);
- a left shift is of a non-negative value whose result fits (``shl``); a
  negative value is multiplied by 2^k instead;
- a conversion to a narrower or signed type wraps modulo 2^N only where the C
  writes a cast (``cast_i32``, ``cast_u32``); everywhere else a value that does
  not fit is an error, not a wrap.
"""

from __future__ import annotations

from typing import Callable

from tinydsm.model.fixed import (
    CORDIC_ATAN_Q24,
    CORDIC_GAIN_Q30,
    DEG_180,
    DEG_360,
    EXP2_TABLE_Q30,
    LOG2E_Q30,
    Q16_HALF,
    Q16_ONE,
)

INT32_MIN, INT32_MAX = -(1 << 31), (1 << 31) - 1
INT64_MIN, INT64_MAX = -(1 << 63), (1 << 63) - 1
UINT32_MAX, UINT64_MAX = (1 << 32) - 1, (1 << 64) - 1


class CWidthError(ArithmeticError):
    """A value that the named C type cannot hold: the C twin would overflow (UB) here."""


def _fit(x: int, lo: int, hi: int, name: str) -> int:
    if not lo <= x <= hi:
        raise CWidthError(f"{x} does not fit {name}")
    return x


def i32(x: int) -> int:
    return _fit(x, INT32_MIN, INT32_MAX, "int32_t")


def i64(x: int) -> int:
    return _fit(x, INT64_MIN, INT64_MAX, "int64_t")


def u32(x: int) -> int:
    return _fit(x, 0, UINT32_MAX, "uint32_t")


def u64(x: int) -> int:
    return _fit(x, 0, UINT64_MAX, "uint64_t")


def cast_u32(x: int) -> int:
    """(uint32_t)x of an int32 or int64: modulo 2^32, defined in C."""
    return x & UINT32_MAX


def cast_i32(x: int) -> int:
    """(int32_t)x of a uint32: modulo 2^32 (GCC; C++20)."""
    x = u32(x)
    return x - (1 << 32) if x > INT32_MAX else x


def sar(x: int, k: int, bits: int = 64) -> int:
    """x >> k of a signed value: arithmetic (floor), 0 <= k < bits."""
    assert 0 <= k < bits
    return x >> k


def shl(x: int, k: int, bits: int = 64) -> int:
    """x << k of a signed value: only x >= 0 and a result that fits (else UB before C++20)."""
    assert 0 <= k < bits
    if x < 0:
        raise CWidthError(f"left shift of the negative value {x}")
    return _fit(x << k, 0, (1 << (bits - 1)) - 1, f"int{bits}_t")


def tdiv(a: int, b: int) -> int:
    """C's a / b: truncates toward zero. b = 0 and INT64_MIN / -1 are UB."""
    if b == 0:
        raise CWidthError("division by zero")
    q = abs(a) // abs(b)
    return i64(q if (a >= 0) == (b > 0) else -q)


def trem(a: int, b: int) -> int:
    """C's a % b: the sign of a, a == (a / b) * b + a % b."""
    return a - b * tdiv(a, b)


def sat32(x: int) -> int:
    """Saturate an int64 to int32: the one sanctioned narrowing."""
    x = i64(x)
    return INT32_MAX if x > INT32_MAX else INT32_MIN if x < INT32_MIN else x


# --- basic Q16.16 operations ------------------------------------------------------------------


def c_q16_add(a: int, b: int) -> int:
    return sat32(i64(i32(a) + i32(b)))


def c_q16_sub(a: int, b: int) -> int:
    return sat32(i64(i32(a) - i32(b)))


def c_q16_mul(a: int, b: int) -> int:
    p = i64(i32(a) * i32(b))
    return sat32(sar(i64(p + Q16_HALF), 16))


def c_q48_mul(a: int, b: int) -> int:
    p = i64(i64(a) * i64(b))
    return sar(i64(p + Q16_HALF), 16)


def c_div_round_away(num: int, den: int) -> int:
    """int64 quotient, halves away from zero, from C's truncating / and %."""
    num, den = i64(num), i64(den)
    q, r = tdiv(num, den), trem(num, den)
    ar, ad = i64(abs(r)), i64(abs(den))  # den != INT64_MIN; |r| < |den|
    if r != 0 and ar >= i64(ad - ar):
        q = i64(q + (1 if (num < 0) == (den < 0) else -1))
    return q


def c_q16_div(a: int, b: int) -> int:
    a, b = i32(a), i32(b)
    if b == 0:
        return 0 if a == 0 else INT32_MAX if a > 0 else INT32_MIN
    return sat32(c_div_round_away(i64(a * Q16_ONE), b))


def c_q16_muldiv(a: int, b: int, c: int) -> int:
    n = i64(i32(a) * i32(b))
    if i32(c) == 0:
        return 0 if n == 0 else INT32_MAX if n > 0 else INT32_MIN
    return sat32(c_div_round_away(n, c))


# --- sqrt, log2, exp2, exp --------------------------------------------------------------------


def c_isqrt64(n: int) -> int:
    """Bit-by-bit integer square root of a uint64 (the csrc/ algorithm)."""
    n = u64(n)
    res, bit = 0, 1 << 62
    while bit > n:
        bit >>= 2
    while bit:
        if n >= res + bit:
            n = u64(n - (res + bit))
            res = u64((res >> 1) + bit)
        else:
            res >>= 1
        bit >>= 2
    return res


def c_q16_sqrt(a: int) -> int:
    if i32(a) <= 0:
        return 0
    return c_isqrt64(shl(a, 16))


def c_q16_log2(a: int) -> int:
    if i32(a) <= 0:
        return INT32_MIN
    msb = 0
    while (a >> (msb + 1)) != 0:  # no CLZ on ARMv6-M
        msb += 1
    result = i32((msb - 16) * Q16_ONE)
    y = shl(a, 30 - msb) if msb <= 30 else sar(a, msb - 30)
    for bit in range(15, -1, -1):
        y = sar(i64(y * y), 30)
        if y >= 1 << 31:
            y >>= 1
            result = i32(result + shl(1, bit, 32))
    return result


def c_q16_exp2(x: int) -> int:
    x = i32(x)
    i = sar(x, 16, 32)
    frac = cast_u32(x) & 0xFFFF
    if i >= 15:
        return INT32_MAX
    if i < -17:
        return 0
    m = 1 << 30
    for j in range(16):
        if frac & (1 << (15 - j)):
            m = sar(i64(i64(m * EXP2_TABLE_Q30[j]) + (1 << 29)), 30)
    shift = 14 - i
    if shift <= 0:
        return sat32(shl(m, -shift))
    return sat32(sar(i64(m + shl(1, shift - 1)), shift))


def c_q16_exp(x: int) -> int:
    """exp with an int64 argument: clamp to int32, product in int64, clamp the exp2 argument."""
    xc = sat32(i64(x))
    y = sar(i64(i64(xc * LOG2E_Q30) + (1 << 29)), 30)
    return c_q16_exp2(sat32(y))


def naive_int32_exp(x: int) -> int:
    """The exp an int32 port of the old text gave: the exp2 argument cast to int32 (wraps)."""
    y = sar(i64(i64(i32(x) * LOG2E_Q30) + (1 << 29)), 30)
    return c_q16_exp2(cast_i32(cast_u32(y)))


# --- angles and the rotation ------------------------------------------------------------------


def c_q16_wrap_deg(a: int) -> int:
    r = trem(i32(a), DEG_360)  # (-360, 360) degrees, the sign of a
    if r >= DEG_180:
        r -= DEG_360
    elif r < -DEG_180:
        r += DEG_360
    return i32(r)


def c_gain(v: int) -> int:
    """The split CORDIC gain product: hi in int32, lo * G as one uint32 x uint32 -> uint64."""
    v = i64(v)
    hi = i32(sar(v, 32))
    lo = cast_u32(v)
    low = u64(u64(lo * CORDIC_GAIN_Q30) + (1 << 35))
    high = i64(hi * CORDIC_GAIN_Q30)
    return sar(i64(high + i64(low >> 32)), 4)  # (int64_t)(low >> 32): below 2^30, exact


def naive_gain(v: int) -> int:
    """The gain product as one int64 multiply: overflows once |v| * G exceeds 2^63."""
    return sar(i64(i64(i64(v) * CORDIC_GAIN_Q30) + (1 << 35)), 36)


def c_q16_rotate_deg(x: int, y: int, angle: int, gain: Callable[[int], int] = c_gain) -> tuple[int, int]:
    a = c_q16_wrap_deg(angle)
    xs, ys = i64(i32(x) * 64), i64(i32(y) * 64)
    if a > 90 * Q16_ONE or a < -90 * Q16_ONE:
        xs, ys = i64(-xs), i64(-ys)
        a = c_q16_wrap_deg(i32(a + DEG_180))
    z = i32(a * 256)
    for i, atan in enumerate(CORDIC_ATAN_Q24):
        dx, dy = sar(ys, i), sar(xs, i)
        if z >= 0:
            xs, ys, z = i64(xs - dx), i64(ys + dy), i32(z - atan)
        else:
            xs, ys, z = i64(xs + dx), i64(ys - dy), i32(z + atan)
    return sat32(gain(xs)), sat32(gain(ys))


def c_observe(sx: int, sy: int, spsi: int, ex: int, ey: int, epsi: int) -> tuple[int, int, int]:
    """The reasoner on two pose packets' int32 fields: (dx, dy, dpsi)."""
    gx, gy = c_q16_sub(ex, sx), c_q16_sub(ey, sy)
    dx, dy = c_q16_rotate_deg(gx, gy, i32(-i32(spsi)))
    return dx, dy, c_q16_wrap_deg(i32(i32(epsi) - i32(spsi)))


# --- fitness ----------------------------------------------------------------------------------

E_CLAMP = 16 * Q16_ONE


def c_error(t: int, r: int, o: int) -> int:
    """e = |o - t| / r in Q16.16, clamped to 16.0: the difference in int64 (up to 2^32 - 1)."""
    assert i32(r) >= 0, "r >= 0 is the caller's precondition"
    d = i64(abs(i64(i32(o) - i32(t))))
    if d == 0:
        return 0
    if d >= i64(16 * r):  # also r = 0
        return E_CLAMP
    return i32(c_div_round_away(shl(d, 16), r))


def c_fitness(t: list[int], r: list[int], o: list[int]) -> int:
    n = len(t)
    assert 1 <= n <= 16 and len(r) == len(o) == n
    sum_sq = 0
    for ti, ri, oi in zip(t, r, o):
        e = c_error(ti, ri, oi)
        sum_sq = u64(sum_sq + u64(e * e))
    norm = c_isqrt64(sum_sq // n)  # unsigned: truncation is the floor
    return max(0, i32(Q16_ONE - norm))


# --- the PRNG's bounded draw ------------------------------------------------------------------


def c_below(n: int, next_u32: Callable[[], int]) -> int:
    """Rejection sampling in uint32 only: threshold = (0u - n) % n, which is 2^32 mod n."""
    n = u32(n)
    if n == 0:
        raise CWidthError("below(0): division by zero")
    threshold = cast_u32(0 - n) % n
    while True:
        r = u32(next_u32())
        if r >= threshold:
            return r % n
