"""The envelope's statistics: when a run completes development, and what a setting's runs share.

Development is complete when the experience E_t of Appendix B reaches the number
of skills in the KG: every skill is in the pool and at its f_threshold after the
same interaction. This is the paper's "toggling the experience to 5" of segment (G)
(Sec. V-A, Fig. x_A_01), the moment the robot has progressed "from atomic motion
patterns to complex geometric behaviors". It need not last: under camera noise a
learned skill's re-assessment can drop it below f_thr again, which the held share
below measures.

A row's E holds after its interaction, so the completion time is the end of that
interaction: the start of the next row. The last row's end is past the run's span.
"""

from __future__ import annotations

import math
from typing import Sequence

from tinydsm.experiments.metrics import time_average

__all__ = ["completion_min", "reached_all_min", "censored_median", "held_share", "step_ends"]


def step_ends(t_min: Sequence[float], until: float) -> list[float]:
    """End of each interaction, min: the next one's start; the last one ends at ``until``."""
    return list(t_min[1:]) + [max(until, t_min[-1])] if t_min else []


def completion_min(t_min: Sequence[float], experience: Sequence[int], n_skills: int) -> float | None:
    """End of the first interaction after which E_t = n_skills, min; None if it never came.

    ``t_min`` are the interactions' start times (RunRecord.t_min). An interaction
    that completes development as the last row ends past the run and does not count.
    O(len(t_min)).
    """
    for i, e in enumerate(experience):
        if e >= n_skills:
            return t_min[i + 1] if i + 1 < len(t_min) else None
    return None


def reached_all_min(learned_min: dict[str, float | None]) -> float | None:
    """When the last skill first reached f_thr, each at its own time, min; None if one never did.

    A weaker reading of "complete" than completion_min: the skills need not be at
    f_thr together. Uses the run summary's times (the start of the interaction).
    """
    times = list(learned_min.values())
    return None if not times or any(t is None for t in times) else max(times)


def censored_median(times: Sequence[float | None]) -> float | None:
    """Median over all runs, a run that never completed counting as later than any.

    None when at least half the runs never completed (the median is beyond the run).
    """
    if not times:
        return None
    xs = sorted(math.inf if t is None else t for t in times)
    n = len(xs)
    mid = xs[n // 2] if n % 2 else 0.5 * (xs[n // 2 - 1] + xs[n // 2])
    return None if math.isinf(mid) else mid


def held_share(t_min: Sequence[float], fitness: Sequence[float], f_threshold: float, until: float) -> float | None:
    """Share of the time a skill was at f_thr, from its first reaching it to the run's end.

    A NaN fitness (the skill left the pool) counts as below. None if it never reached f_thr.
    """
    at = [f >= f_threshold for f in fitness]  # NaN compares False
    if True not in at:
        return None
    first = at.index(True)
    ends = step_ends(t_min, until)[first:]
    return time_average([float(a) for a in at[first:]], ends, until)
