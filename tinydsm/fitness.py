"""Fitness F = (t, r, o, f(.), f_threshold) (Sec. III-A-2, Eq. Fitness).

    e_i = |o_i - t_i| / r_i,    f = 1 - ||e|| / sqrt(n),   clamped to [0, 1]

In fixed point: each e_i is a Q16.16 quotient (rounded half away from zero)
clamped to 16.0, which leaves f unchanged (any e_i >= sqrt(n) already gives
f = 0 for n <= 16); sum e_i^2 is exact in Q32.32 (int64); and
||e|| / sqrt(n) = isqrt(sum / n), computed as one integer square root.
The result is within 2 ulp of the exact f of the quantised e.
"""

from __future__ import annotations

from typing import Sequence

from .fixed import Q16_ONE, isqrt64, q16_div

__all__ = ["fitness", "error_vector", "E_CLAMP"]

#: e_i is clamped here: 16.0, so that 16 squares stay below 2^45 in int64.
E_CLAMP = 16 * Q16_ONE


def error_vector(t: Sequence[int], r: Sequence[int], o: Sequence[int]) -> list[int]:
    """e_i = |o_i - t_i| / r_i in Q16.16, clamped to E_CLAMP. r_i > 0 (validated in config)."""
    return [min(q16_div(abs(oi - ti), ri), E_CLAMP) for ti, ri, oi in zip(t, r, o, strict=True)]


def fitness(t: Sequence[int], r: Sequence[int], o: Sequence[int]) -> int:
    """Scalar fitness f in Q16.16, in [0, Q16_ONE]. O(n), n = len(t) in 1..16."""
    e = error_vector(t, r, o)
    n = len(e)
    sum_sq = sum(ei * ei for ei in e)  # Q32.32
    norm = isqrt64(sum_sq // n)  # ||e|| / sqrt(n) in Q16.16
    return max(0, Q16_ONE - norm)
