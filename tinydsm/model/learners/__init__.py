"""Learning routines (Sec. III-D, Sec. IV-E): one per module, the same four calls each.

A learner improves the learned parameters of one skill. Its state is one record
in the Learners region (``layout(k, params)``); the skill's own state holds the
accepted parameters and their fitness, so a learner's memory can be released
once the skill is learned and rebuilt from the skill on regression.

    layout(k, params)                              ->  its state record's Layout (k learned parameters)
    init(rec, params)                                  fresh state
    propose(rec, cur, f_cur, ranges, rng, params)  ->  candidate parameters (also in rec)
    update(rec, f_new, f_cur, rng, params)         ->  True if the candidate replaces cur

``params`` is the learner's parameters (``SaParams``, ``QParams``; None for random search).
"""

from __future__ import annotations

from types import ModuleType

from . import annealing, qlearning, random

__all__ = ["LEARNERS", "learner_module"]

LEARNERS: dict[str, ModuleType] = {"sa": annealing, "q": qlearning, "random": random}


def learner_module(kind: str) -> ModuleType:
    return LEARNERS[kind]
