"""Intrinsic motivation m(o, t) = n(o, t) * p(o, t) * d(o, t) (Sec. III-C, Appendix A).

The scheduler keeps one ``SchedulerEntry`` per discovered skill. Formats:
novelty, progress and difficulty are Q16.16 (int32); the motivation product is
Q48.16 (int64), since n * p * d exceeds the int32 Q16.16 range (150 * 100 *
log2(2 + 4) is about 38,800: high_Nlimit's N_limit, a fresh skill's p and MS's four
prerequisites in the default graph).
"""

from __future__ import annotations

from typing import Sequence

from .fixed import Q16_ONE, q16_add, q16_log2, q16_mul, q16_muldiv, q16_sub, q48_mul
from .layout import INT32, INT64, UINT32, Layout
from .params import ImParams
from .rng import Rng, argmax

__all__ = ["SCHEDULER_ENTRY", "novelty_next", "progress", "difficulty", "motivation", "select"]

#: One scheduler entry per discovered skill (Scheduler region).
SCHEDULER_ENTRY = Layout("SchedulerEntry", [
    ("novelty", INT32), ("progress", INT32), ("difficulty", INT32),
    ("motivation", INT64), ("last_selected", UINT32), ("count", UINT32),
])


def novelty_next(n: int, executed: bool, im: ImParams) -> int:
    """n(o, t) from n(o, t-1): decays by beta when executed, else grows toward N_limit."""
    if executed:
        return q16_mul(n, Q16_ONE - im.beta)
    return q16_add(n, q16_mul(im.gamma, q16_sub(im.N_limit, n)))


def progress(f: int, f_threshold: int, im: ImParams) -> int:
    """p(o, t) (Appendix A).

    Below the threshold: f * p_scale / f_threshold + p_offset (one rounding).
    At or above it, ``im.progress_post`` chooses (docs/paper-notes.md):
    "literal" 1 - f * p_post as printed (p_post = p_offset = 20 in Table
    im-param; negative), "complement" (1 - f) * p_post (small, positive), or
    "slope" 1 - (f - f_threshold) * p_post: 1 at the threshold, falling with
    slope p_post, and negative past f_threshold + 1 / p_post.
    Table im_configs names the post-threshold parameter p_post; all three use it.
    ``im.progress_min`` bounds the result below (off by default): without it a
    skill assessed at f = 1 has p = 0, so m = 0, and novelty cannot bring it back.
    """
    if f < f_threshold:
        return q16_add(q16_muldiv(f, im.p_scale, f_threshold), im.p_offset)
    if im.progress_post == "literal":
        p = q16_sub(Q16_ONE, q16_mul(f, im.p_post))
    elif im.progress_post == "slope":
        p = q16_sub(Q16_ONE, q16_mul(f - f_threshold, im.p_post))
    else:
        p = q16_mul(Q16_ONE - f, im.p_post)
    return max(p, im.progress_min)


def difficulty(pred_fitness: Sequence[int]) -> int:
    """d(o, t) = log2(2 + sum of the fitness of pred(o)) (Appendix A)."""
    total = 2 * Q16_ONE
    for f in pred_fitness:
        total = q16_add(total, f)
    return q16_log2(total)


def motivation(n: int, p: int, d: int) -> int:
    """m = n * p * d in Q48.16 (int64), rounded half up at each product."""
    return q48_mul(q48_mul(n, p), d)


def select(candidates: Sequence[int], m: Sequence[int], rng: Rng) -> int:
    """o_next = argmax over the pool of m (Eq. argmax), ties broken by one rng draw.

    ``candidates`` are skill indices in KG order with motivations ``m``. The
    rng is drawn only when there is a tie, so both languages draw alike.
    """
    if len(candidates) != len(m):
        raise ValueError(f"{len(candidates)} candidates but {len(m)} motivations")
    return candidates[argmax(m, rng)]
