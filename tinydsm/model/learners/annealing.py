"""Simulated annealing (Sec. IV-E): T falls linearly from T_start to T_end by T_step.

One proposal per execution: every parameter moves uniformly within its
neighbourhood (proposal.py). A better or equal candidate is accepted; a worse
one with probability exp(energy_scale * (f_new - f_cur) / T), where
energy_scale turns fitness into energy (docs/paper-notes.md). T steps down once
per update.
"""

from __future__ import annotations

import functools

from typing import Sequence

from ..fixed import q16_exp, q16_muldiv
from ..layout import INT32, Layout, Record
from ..params import SaParams
from ..rng import Rng
from .proposal import clamp, widths

__all__ = ["layout", "init", "propose", "update"]


@functools.cache  # a Layout is immutable: every skill of this shape shares one
def layout(k: int, params: SaParams) -> Layout:
    return Layout(f"SaState{k}", [("cand", INT32, k), ("temperature", INT32)])


def init(rec: Record, params: SaParams) -> None:
    rec.zero()
    rec.set("temperature", params.T_start)


def propose(rec: Record, cur: Sequence[int], f_cur: int, ranges: Sequence[tuple[int, int]],
            rng: Rng, params: SaParams) -> list[int]:
    cand = []
    for j, ((lo, hi), w) in enumerate(zip(ranges, widths(ranges, f_cur, params.step_gain, params.step_min))):
        v = clamp(cur[j] + rng.below(2 * w + 1) - w, lo, hi)
        rec.set("cand", v, j)
        cand.append(v)
    return cand


def update(rec: Record, f_new: int, f_cur: int, rng: Rng, params: SaParams) -> bool:
    t = rec.get("temperature")
    if f_new >= f_cur:
        accepted = True
    else:  # Metropolis: the rng is drawn only for a worse candidate
        x = q16_muldiv(f_new - f_cur, params.energy_scale, t)
        accepted = rng.q16_unit() < q16_exp(x)
    rec.set("temperature", max(params.T_end, t - params.T_step))
    return accepted
