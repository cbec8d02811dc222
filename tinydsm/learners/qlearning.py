"""A Q-table learner (Sec. IV-E): alpha = 0.011, single-step updates, epsilon-greedy.

The paper leaves the table's states and actions open (docs/paper-notes.md).
Here the actions are the 3^k local moves of the k parameters (each one step
down, none, or up; "none" re-evaluates the current parameters), in a single
state, so the table has 3^k entries. The reward of a move is the fitness change
it brought, Q(a) += alpha * (r - Q(a)) with no discount, and a move is kept when
it did not lower the fitness. Epsilon decays geometrically from eps_start to
eps_end, once per update.
"""

from __future__ import annotations

from typing import Sequence

from ..config import QParams
from ..fixed import q16_mul
from ..layout import INT32, UINT8, Layout, Record
from ..rng import Rng
from .proposal import clamp, widths

__all__ = ["layout", "init", "propose", "update", "n_actions"]


def n_actions(k: int) -> int:
    return 3 ** k


def layout(k: int, params: QParams) -> Layout:
    return Layout(f"QState{k}", [
        ("q", INT32, n_actions(k)), ("cand", INT32, k), ("epsilon", INT32), ("action", UINT8),
    ])


def init(rec: Record, params: QParams) -> None:
    rec.zero()
    rec.set("epsilon", params.eps_start)


def _greedy(rec: Record, n: int, rng: Rng) -> int:
    q = [rec.get("q", a) for a in range(n)]
    best = max(q)
    ties = [a for a in range(n) if q[a] == best]
    return ties[0] if len(ties) == 1 else ties[rng.below(len(ties))]


def propose(rec: Record, cur: Sequence[int], f_cur: int, ranges: Sequence[tuple[int, int]],
            rng: Rng, params: QParams) -> list[int]:
    k = len(ranges)
    n = n_actions(k)
    a = rng.below(n) if rng.q16_unit() < rec.get("epsilon") else _greedy(rec, n, rng)
    rec.set("action", a)
    cand, digits = [], a
    for j, ((lo, hi), w) in enumerate(zip(ranges, widths(ranges, f_cur, params.step_gain, params.step_min))):
        direction = digits % 3 - 1  # -1, 0, +1
        digits //= 3
        step = 1 + rng.below(w) if direction else 0
        v = clamp(cur[j] + direction * step, lo, hi)
        rec.set("cand", v, j)
        cand.append(v)
    return cand


def update(rec: Record, f_new: int, f_cur: int, rng: Rng, params: QParams) -> bool:
    a = rec.get("action")
    q = rec.get("q", a)
    rec.set("q", q + q16_mul(params.alpha, (f_new - f_cur) - q), a)
    rec.set("epsilon", max(params.eps_end, q16_mul(rec.get("epsilon"), params.eps_decay)))
    k = rec.layout.field("cand").count
    stay = a == (n_actions(k) - 1) // 2  # all digits 1: no move, a re-evaluation
    return stay or f_new >= f_cur
