"""A Q-table learner (Sec. IV-E): alpha = 0.011, single-step updates, epsilon-greedy.

The paper leaves the table's states and actions open (docs/paper-notes.md).
Here the actions are the 3^k - 1 local moves of the k parameters (each one
step down, none, or up, not all none), in a single state, so the table has
3^k - 1 entries. The reward of a move is the fitness change it brought,
Q(a) += alpha * (r - Q(a)) with no discount, and a move is kept when it did
not lower the fitness. After as many rejected moves in a row as there are
actions, the current A is re-evaluated instead (always kept), so one lucky
evaluation of the current A cannot stall learning under sensor noise.
Epsilon decays geometrically from eps_start to eps_end, once per update.
"""

from __future__ import annotations

import functools

from typing import Sequence

from ..fixed import q16_mul
from ..layout import INT32, UINT8, Layout, Record
from ..params import QParams
from ..rng import Rng, argmax
from .proposal import clamp, widths

__all__ = ["layout", "init", "propose", "update", "n_actions", "REEVALUATE"]

#: Stored in ``action`` when the step re-evaluates the current A.
REEVALUATE = 255


def n_actions(k: int) -> int:
    return 3 ** k - 1


@functools.cache  # a Layout is immutable: every skill of this shape shares one
def layout(k: int, params: QParams) -> Layout:
    return Layout(f"QState{k}", [
        ("q", INT32, n_actions(k)), ("cand", INT32, k), ("epsilon", INT32),
        ("action", UINT8), ("rejections", UINT8),
    ])


def _greedy(rec: Record, n: int, rng: Rng) -> int:
    return argmax([rec.get("q", a) for a in range(n)], rng)


def init(rec: Record, params: QParams) -> None:
    rec.zero()
    rec.set("epsilon", params.eps_start)


def _digits(a: int, k: int) -> list[int]:
    """Move a (skipping the all-zero move) as k directions in {-1, 0, +1}."""
    code = a if a < (3 ** k - 1) // 2 else a + 1
    out = []
    for _ in range(k):
        out.append(code % 3 - 1)
        code //= 3
    return out


def propose(rec: Record, cur: Sequence[int], f_cur: int, ranges: Sequence[tuple[int, int]],
            rng: Rng, params: QParams) -> list[int]:
    k = len(ranges)
    n = n_actions(k)
    if rec.get("rejections") >= n:
        rec.set("action", REEVALUATE)
        for j in range(k):
            rec.set("cand", cur[j], j)
        return list(cur)
    a = rng.below(n) if rng.q16_unit() < rec.get("epsilon") else _greedy(rec, n, rng)
    rec.set("action", a)
    cand = []
    for j, (d, (lo, hi), w) in enumerate(zip(_digits(a, k), ranges,
                                            widths(ranges, f_cur, params.step_gain, params.step_min))):
        v = clamp(cur[j] + (d * (1 + rng.below(w)) if d else 0), lo, hi)
        rec.set("cand", v, j)
        cand.append(v)
    return cand


def update(rec: Record, f_new: int, f_cur: int, rng: Rng, params: QParams) -> bool:
    a = rec.get("action")
    if a == REEVALUATE:
        rec.set("rejections", 0)
        return True
    q = rec.get("q", a)
    rec.set("q", q + q16_mul(params.alpha, (f_new - f_cur) - q), a)
    rec.set("epsilon", max(params.eps_end, q16_mul(rec.get("epsilon"), params.eps_decay)))
    accepted = f_new >= f_cur
    rec.set("rejections", 0 if accepted else min(255, rec.get("rejections") + 1))
    return accepted
