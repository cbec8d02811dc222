"""The sweep's statistics: the ranking, the paired comparison with a reference, the rank odds.

They work on IM Scores by configuration. Runs of different configurations with
the same seed share the world's noise stream, so the comparisons pair them by seed.
"""

from __future__ import annotations

import numpy as np

__all__ = ["rank", "paired_against", "rank_odds", "pareto_efficient"]


def rank(stats: dict[str, dict]) -> list[str]:
    """Configurations by mean IM Score, best first."""
    return sorted(stats, key=lambda c: -stats[c]["score"]["mean"])


def paired_against(scores: dict[str, dict[int, float]], reference: str) -> dict[str, dict]:
    """Each configuration's IM Score minus the reference's, seed by seed.

    Runs with the same seed share the world's noise stream and the agent's
    stream until their decisions diverge, so the paired difference can spread
    less than two independent means. A difference is ``resolved`` when it lies
    more than two standard errors from zero; otherwise this many seeds cannot
    order the two configurations. One seed gives no standard error (None).
    """
    out = {}
    ref = scores[reference]
    for c, by_seed in scores.items():
        if c == reference:
            continue
        d = np.array([by_seed[s] - ref[s] for s in sorted(by_seed) if s in ref])
        se = float(np.std(d, ddof=1) / np.sqrt(len(d))) if len(d) > 1 else None
        out[c] = {"mean": float(np.mean(d)), "se": se,
                  "resolved": se is not None and bool(abs(np.mean(d)) > 2 * se),
                  "identical": bool(np.all(d == 0))}
    return out


def rank_odds(scores: dict[str, dict[int, float]], resamples: int = 2000) -> dict[str, dict] | None:
    """How often each configuration ranks first and last when the seeds are resampled.

    A paired bootstrap: each resample draws the seeds with replacement and keeps
    every configuration's runs of the drawn seeds together. Ties share the count.
    The resampling is seeded, so a sweep reports the same odds every time. One
    seed, or no configuration, gives no odds (None).
    """
    names = list(scores)
    if not names:
        return None
    seeds = sorted(set.intersection(*(set(v) for v in scores.values())))
    if len(seeds) < 2:
        return None
    table = np.array([[scores[c][s] for s in seeds] for c in names])  # configurations x seeds
    draws = np.random.default_rng(0).integers(0, len(seeds), size=(resamples, len(seeds)))
    means = table[:, draws].mean(axis=2)  # configurations x resamples
    odds = {}
    for key, best in (("first", means.max(axis=0)), ("last", means.min(axis=0))):
        hit = means == best
        share = (hit / hit.sum(axis=0)).mean(axis=1)
        odds[key] = dict(zip(names, share.tolist()))
    return {c: {"first": odds["first"][c], "last": odds["last"][c]} for c in names}


def pareto_efficient(stats: dict[str, dict], with_entropy: bool = False) -> dict[str, bool]:
    """Per configuration: is it Pareto-efficient in its mean f-bar (higher is better) and mean
    N-bar-max (lower), and with ``with_entropy`` in mean H-bar (higher) too? Efficient: no other
    configuration is at least as good in each and differs in one (Appendix D). The sweep's
    Pareto view marks the two plotted axes' (docs/paper-notes.md, "The Pareto view"). O(n^2)."""
    keys = ("f", "Nmax", "H") if with_entropy else ("f", "Nmax")
    sign = {"f": 1.0, "Nmax": -1.0, "H": 1.0}  # every objective as "higher is better"
    point = {c: tuple(sign[k] * stats[c][k]["mean"] for k in keys) for c in stats}
    return {c: not any(all(b >= a for a, b in zip(point[c], q)) and q != point[c] for q in point.values())
            for c in stats}
