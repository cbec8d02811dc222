"""Development metrics (Appendices B and C) and the IM Score (Sec. IV-E).

These summarise a run for people; they are floats and never feed back into a
decision of the agent.

- experience E_t = number of pool skills with f >= f_threshold (Appendix B);
- maximum neglect N_max(t) = log10(max_k R_k(t) + 1e-3), R_k = steps since
  skill k was last selected (Appendix C); which skills count: HEALTH_SCOPES;
- selection entropy H(t) = -sum p_k log p_k / log K over the cumulative
  selection counts C_k of K skills, 0 while at most one skill has been
  selected (Appendix C);
- mean fitness over all skills of the KG (an undiscovered skill counts 0);
- IM Score = f_bar - 0.25 * Nmax_bar + 0.05 * H_bar, each averaged over simulated
  time: the value after a step holds until the next step ends (interactions
  differ in length; a MOVE SQUARE lasts eight moves).

Short runs (docs/paper-notes.md): N_max is averaged floored at 0, log10 of one
step. With no skill neglected (every watched skill selected this step, as on
the first step) the formula gives log10(eps) = -3, which the score would turn
into a +0.75 bonus: a one-step run would outscore a developed robot. Floored,
the neglect term is never a reward, so a run's score is at most f_bar + MU * H_bar
and a shorter run, with less time to raise f_bar, gains nothing by being short.
The per-step N_max of the trace stays Appendix C's value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

# Which skills the health metrics range over is the experiment's choice (its config's HEALTH_SCOPES).
from tinydsm.config.experiment import DEFAULT_HEALTH, HEALTH_SCOPES

__all__ = ["experience", "max_neglect", "selection_entropy", "mean_fitness", "im_score",
           "SelectionTracker", "RunMetrics", "time_average", "LAMBDA", "MU", "NEGLECT_EPS",
           "NMAX_FLOOR"]

LAMBDA = 0.25  #: weight of the neglect penalty in the IM Score
MU = 0.05  #: weight of the entropy reward in the IM Score
NEGLECT_EPS = 1e-3
NMAX_FLOOR = 0.0  #: N_max in the time averages is at least log10(1): see "Short runs" above


def experience(fitness: Sequence[float], thresholds: Sequence[float], pool: Iterable[int]) -> int:
    """E_t = sum over o in M_O of [f(o, t) >= f_threshold(o)]."""
    return sum(1 for k in pool if fitness[k] >= thresholds[k])


def max_neglect(recency: Iterable[int]) -> float:
    """N_max = log10(max_k R_k + eps); an empty pool has no neglect (log10 eps)."""
    return math.log10(max(recency, default=0) + NEGLECT_EPS)


def selection_entropy(counts: Sequence[int]) -> float:
    """Normalised Shannon entropy of the cumulative selection counts, in [0, 1]."""
    k = len(counts)
    total = sum(counts)
    if k <= 1 or total == 0:
        return 0.0
    h = -sum(c / total * math.log(c / total) for c in counts if c > 0)
    return h / math.log(k)


def mean_fitness(fitness: Sequence[float]) -> float:
    return sum(fitness) / len(fitness) if fitness else 0.0


def im_score(f_bar: float, nmax_bar: float, h_bar: float) -> float:
    return f_bar - LAMBDA * nmax_bar + MU * h_bar


def time_average(values: Sequence[float], t_end: Sequence[float], until: float, start: float = 0.0) -> float:
    """Average of a step series over simulated time from ``start`` (default: the run's start).

    ``values[i]`` holds from ``t_end[i]`` (when step i ended) to ``t_end[i + 1]``,
    the last one until ``until``; a step that straddles ``start`` counts from there.
    """
    if not values:
        return 0.0
    bounds = list(t_end[1:]) + [max(until, t_end[-1])]
    weights = [max(0.0, b - max(a, start)) for a, b in zip(t_end, bounds)]
    total = sum(weights)
    if total <= 0:
        return values[-1]
    return sum(v * w for v, w in zip(values, weights)) / total


class SelectionTracker:
    """Selection counts C_k and last-selection steps, fed one step at a time."""

    def __init__(self, n_skills: int, scope: str = DEFAULT_HEALTH) -> None:
        if scope not in HEALTH_SCOPES:
            raise ValueError(f"health scope must be one of {HEALTH_SCOPES}, got {scope!r}")
        self.scope = scope
        self.counts = [0] * n_skills
        # step of the last selection; before one, of the discovery ("pool") or t0 ("kg")
        self.last = [-1 if scope == "pool" else 0] * n_skills
        # the skills H ranges over: all of the KG ("kg"), or those discovered so far ("pool")
        self.counted = [scope == "kg"] * n_skills

    def record(self, step: int, selected: int, pool: Iterable[int]) -> tuple[float, float]:
        """Account one step; returns (N_max, H) after it."""
        pool = list(pool)
        for k in pool:
            if not self.counted[k]:  # discovered now ("pool" only)
                self.counted[k], self.last[k] = True, step
        self.counts[selected] += 1
        self.last[selected] = step
        watched = pool if self.scope == "pool" else range(len(self.counts))
        n_max = max_neglect(step - self.last[k] for k in watched)
        h = selection_entropy([c for c, d in zip(self.counts, self.counted) if d])
        return n_max, h


@dataclass(frozen=True)
class RunMetrics:
    """The time-averaged figures of one run (Table im_scores columns)."""

    f_bar: float
    h_bar: float
    nmax_bar: float
    final_mean_fitness: float

    @property
    def score(self) -> float:
        return im_score(self.f_bar, self.nmax_bar, self.h_bar)

    @classmethod
    def from_rows(cls, rows: Sequence[dict], until_ms: float) -> "RunMetrics":
        t_end = [r["t_end_ms"] for r in rows]
        avg = lambda key: time_average([r[key] for r in rows], t_end, until_ms)  # noqa: E731
        nmax = [max(r["N_max"], NMAX_FLOOR) for r in rows]  # no neglect is no bonus (module docstring)
        return cls(
            f_bar=avg("f_mean"), h_bar=avg("H"), nmax_bar=time_average(nmax, t_end, until_ms),
            final_mean_fitness=rows[-1]["f_mean"] if rows else 0.0,
        )
