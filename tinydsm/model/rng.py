"""The one PRNG of tinydsm: xoshiro128** seeded through SplitMix64.

Chosen because it needs only 32-bit shifts, xors and one multiply by a small
constant, so the Cortex-M0+ runs it without a 64-bit multiply in the hot path,
and C++ reproduces it bit for bit (csrc/src/rng.hpp mirrors this file).

Every random choice of the agent draws from an ``Rng`` stream; the world draws
from its own stream of the same generator, so agent and world never share draws.

All of it is unsigned: the state words are uint32 and SplitMix64 works in
uint64, where C wraps by definition; each mask (& _M32, & _M64) here is that
wrap. ``below`` returns a uint32; its callers convert it to int32 before any
signed sum (docs/fixed-point.md).
"""

from __future__ import annotations

import math
from typing import Sequence

__all__ = ["Rng", "splitmix64", "argmax", "STREAM_AGENT", "STREAM_WORLD", "BELOW_MAX"]

_M32 = 0xFFFF_FFFF
#: The largest n of ``below(n)``: n is a uint32 in C, so 2^32 itself is not an argument.
BELOW_MAX = _M32
_M64 = 0xFFFF_FFFF_FFFF_FFFF

#: Stream ids: the agent's decisions and the world's noise never share draws.
STREAM_AGENT = 1
STREAM_WORLD = 2


def splitmix64(state: int) -> tuple[int, int]:
    """One SplitMix64 step: returns (new_state, output)."""
    state = (state + 0x9E37_79B9_7F4A_7C15) & _M64
    z = state
    z = ((z ^ (z >> 30)) * 0xBF58_476D_1CE4_E5B9) & _M64
    z = ((z ^ (z >> 27)) * 0x94D0_49BB_1331_11EB) & _M64
    return state, z ^ (z >> 31)


def _rotl(x: int, k: int) -> int:
    return ((x << k) | (x >> (32 - k))) & _M32


class Rng:
    """xoshiro128** generator; state is four uint32 words (16 bytes in C)."""

    __slots__ = ("s",)

    def __init__(self, seed: int, stream: int = STREAM_AGENT) -> None:
        if not 0 <= seed <= _M64:
            raise ValueError(f"seed must be in [0, 2**64), got {seed}")
        sm = (seed ^ ((stream * 0xD1B5_4A32_D192_ED03) & _M64)) & _M64
        sm, a = splitmix64(sm)
        sm, b = splitmix64(sm)
        self.s = [a & _M32, a >> 32, b & _M32, b >> 32]
        if not any(self.s):  # the all-zero state is a fixed point of xoshiro
            self.s[0] = 1

    def next_u32(self) -> int:
        """Next 32-bit output. O(1)."""
        s = self.s
        result = (_rotl((s[1] * 5) & _M32, 7) * 9) & _M32
        t = (s[1] << 9) & _M32
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = _rotl(s[3], 11)
        return result

    def below(self, n: int) -> int:
        """Uniform integer in [0, n), unbiased by rejection. 1 <= n <= BELOW_MAX (2^32 - 1).

        C: uint32_t below(uint32_t n), all in uint32: threshold = (0u - n) % n is
        2^32 mod n. The result is below n <= 2^32 - 1; every caller's n comes from
        config-bounded ranges: at most 2^18 + 1 on the built-in types, at most 2^32 - 1
        for a user's type, whose learned span the config holds to an int32
        (docs/fixed-point.md); the callers mix it with signed values in int64.
        Other n raise ValueError (in C, n = 0 would divide by zero).
        """
        if not 1 <= n <= BELOW_MAX:
            raise ValueError(f"n must be in [1, 2**32 - 1], got {n}")
        threshold = ((1 << 32) - n) % n  # reject the short tail of the u32 range
        while True:
            r = self.next_u32()
            if r >= threshold:
                return r % n

    def q16_unit(self) -> int:
        """Uniform Q16.16 value in [0, 1): the top 16 bits of one draw."""
        return self.next_u32() >> 16

    def q16_range(self, lo: int, hi: int) -> int:
        """Uniform Q16.16 value in [lo, hi] for int32 lo <= hi, hi - lo <= 2^32 - 2.

        C: n = (uint32_t)((int64_t)hi - lo + 1), and lo + below(n) is formed in
        int64 (it lies in [lo, hi], so it fits the int32 result). The whole int32 range, n = 2^32, raises ValueError.
        """
        if hi < lo:
            raise ValueError(f"empty range [{lo}, {hi}]")
        return lo + self.below(hi - lo + 1)

    def unit_float(self) -> float:
        """Uniform float in [0, 1); for the world and metrics only, never the DSM."""
        return self.next_u32() / 4294967296.0

    def gauss(self) -> float:
        """Standard normal float by Box-Muller (two draws each); for the world only, never the DSM."""
        u1 = 1.0 - self.unit_float()  # (0, 1]: log stays finite
        u2 = self.unit_float()
        return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)

    def state_words(self) -> tuple[int, int, int, int]:
        """The four state words, for equality checks against C++."""
        return tuple(self.s)  # type: ignore[return-value]


def argmax(values: Sequence[int], rng: Rng) -> int:
    """The position of the largest of ``values``, the model's one tie-break (C++: ``Argmax``).

    The first largest when it is alone; on a tie of t > 1, the rng.below(t)-th of them in
    order. The rng is drawn only on a tie, so both languages draw alike. Raises ValueError
    for no values.
    """
    best = max(values)
    ties = [j for j, v in enumerate(values) if v == best]
    return ties[0] if len(ties) == 1 else ties[rng.below(len(ties))]
