"""The neighbourhood shared by the local learners (SA and the Q-table).

Half-width of the step of parameter j: span_j * max(gain * (1 - f_cur), step_min),
at least one unit. The paper fixes SA's temperature schedule but not its
neighbourhood; shrinking it with the remaining error lets one schedule reach
millimetre precision on 50 mm moves (docs/paper-notes.md).
"""

from __future__ import annotations

from typing import Sequence

from ..fixed import Q16_ONE, q16_mul

__all__ = ["half_width", "clamp", "widths"]


def half_width(lo: int, hi: int, f_cur: int, gain: int, step_min: int) -> int:
    scale = max(q16_mul(gain, Q16_ONE - f_cur), step_min)
    return max(1, q16_mul(hi - lo, scale))


def clamp(v: int, lo: int, hi: int) -> int:
    return lo if v < lo else hi if v > hi else v


def widths(ranges: Sequence[tuple[int, int]], f_cur: int, gain: int, step_min: int) -> list[int]:
    return [half_width(lo, hi, f_cur, gain, step_min) for lo, hi in ranges]
