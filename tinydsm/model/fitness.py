"""Fitness F = (t, r, o, f(.), f_threshold) (Sec. III-A-2, Eq. Fitness).

    e_i = |o_i - t_i| / r_i,    f = 1 - ||e|| / sqrt(n),   clamped to [0, 1]

In fixed point: each e_i is a Q16.16 quotient (rounded half away from zero)
clamped to 16.0, which leaves f unchanged (any e_i >= sqrt(n) already gives
f = 0 for n <= 16); sum e_i^2 is exact in Q32.32 (int64); and
||e|| / sqrt(n) = isqrt(sum / n), computed as one integer square root.
The result is within 2 ulp of the exact f of the quantised e.

C widths: t_i, o_i are any int32 and r_i any non-negative int32. |o_i - t_i|
reaches 2^32 - 1, so it is formed in int64; a quotient that would reach the
clamp is never divided out (|o - t| >= 16 r gives E_CLAMP at once), so the
division that remains has a dividend below 2^51 and a quotient below 2^20.
"""

from __future__ import annotations

from typing import Sequence

from .fixed import Q16_ONE, Q16_SHIFT, div_round_away, isqrt64

__all__ = ["fitness", "error_vector", "error", "E_CLAMP"]

#: e_i is clamped here: 16.0, so that 16 squares stay below 2^45 in int64.
E_CLAMP = 16 * Q16_ONE
_E_CLAMP_INT = E_CLAMP >> Q16_SHIFT


def error(t: int, r: int, o: int) -> int:
    """e = |o - t| / r in Q16.16, rounded half away from zero, clamped to E_CLAMP. O(1).

    t, o int32, r int32 >= 0 (r < 0 raises ValueError). r = 0 gives 0 for o = t
    and E_CLAMP otherwise, as a quotient saturating by sign would.
    """
    if r < 0:
        raise ValueError(f"fitness range r = {r} is negative")
    d = abs(o - t)  # int64: up to 2^32 - 1
    if d == 0:
        return 0
    if d >= _E_CLAMP_INT * r:  # the quotient is at least 16.0 (r = 0 included)
        return E_CLAMP
    return div_round_away(d * Q16_ONE, r)  # d < 16 r < 2^35: the dividend is below 2^51


def error_vector(t: Sequence[int], r: Sequence[int], o: Sequence[int]) -> list[int]:
    """e_i for each observation (``error``); the vectors have one length."""
    return [error(ti, ri, oi) for ti, ri, oi in zip(t, r, o, strict=True)]


def fitness(t: Sequence[int], r: Sequence[int], o: Sequence[int]) -> int:
    """Scalar fitness f in Q16.16, in [0, Q16_ONE]. O(n), n = len(t) in 1..16."""
    e = error_vector(t, r, o)
    n = len(e)
    sum_sq = sum(ei * ei for ei in e)  # Q32.32, below 16 * 2^40
    norm = isqrt64(sum_sq // n)  # ||e|| / sqrt(n) in Q16.16
    return max(0, Q16_ONE - norm)
