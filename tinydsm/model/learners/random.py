"""Random search (Sec. IV-E): a uniform random action every time, the lower-bound reference.

Each candidate is drawn uniformly from the whole parameter range and always
becomes the skill's A: random search keeps no memory of what worked.
"""

from __future__ import annotations

import functools

from typing import Any, Sequence

from ..layout import INT32, Layout, Record
from ..rng import Rng

__all__ = ["layout", "init", "propose", "update"]


@functools.cache  # a Layout is immutable: every skill of this shape shares one
def layout(k: int, params: Any) -> Layout:
    return Layout(f"RandomState{k}", [("cand", INT32, k)])


def init(rec: Record, params: Any) -> None:
    rec.zero()


def propose(rec: Record, cur: Sequence[int], f_cur: int, ranges: Sequence[tuple[int, int]],
            rng: Rng, params: Any) -> list[int]:
    cand = []
    for j, (lo, hi) in enumerate(ranges):
        v = lo + rng.below(hi - lo + 1)
        rec.set("cand", v, j)
        cand.append(v)
    return cand


def update(rec: Record, f_new: int, f_cur: int, rng: Rng, params: Any) -> bool:
    return True
