"""How a skill's assessments decide: re-assessing a candidate, mastery on m of n and re-assessing
a failing move's base (``[assessment]``).

Two robot-side options for noisy bodies and a third for a load that stops the robot at its
atomic skills' forces, all off by default, none changing a formula or f_thr of the paper
(docs/paper-notes.md, "Assessment on noisy bodies"):

- **Re-assessing a candidate** (``candidate_executions = k``, odd, 1..9). A learner's
  candidate whose first assessment is at least the accepted A's fitness would be taken on
  that one reading; it is executed k - 1 more times and the learner decides on the median
  of the k fitnesses, which also becomes the skill's fitness. A lucky reading of one
  execution then no longer becomes the bar every later candidate must beat. An extension:
  the paper assesses each execution once (Sec. III-D).
- **Mastery on m of n** (``mastery_passes = m`` of ``mastery_window = n``, 1 <= m <= n <= 32).
  The paper deems a skill learned "if f(.) >= f_threshold" (Sec. III-A-2): the last
  assessment alone. With the option, a skill is learned (its bit of the learned set: the
  KG pool, resource balancing, the learned/regressed events) while at least m of its last
  n assessments were at f_thr. The history is one uint32 bit mask in the skill's state
  record (``SkillStateH{k}``, skills.skill_state_layout), newest in bit 0, pushed wherever
  the skill's fitness is written. m = n = 1 is the paper's rule and keeps no history.
- **Re-assessing the base of a failing move** (``recheck_base_after = r``, 0 = off, 1..255).
  ML and MA execute their base skill's forces (AML's, AMA's) and learn only tau (Sec. IV-C).
  When r learning executions of such a skill in a row score f = 0 (nothing of its target
  reached, the floor of the normalised scale), the agent executes the base skill's accepted A
  once more in the same step and assesses it, as a sequence's monitored steps are (Sec. V-C):
  below f_thr the base regresses, gets its learner again and takes its dependants out of the
  pool until its forces are relearned. The count is a uint8 in the move skill's state record
  (``SkillStateF{k}``), reset by a scored execution and by the re-assessment. An extension:
  the paper does not say how a failing ML or MA reaches its prerequisite's forces
  (docs/paper-notes.md, "Relearning after the load").

The learner still runs only below f_thr: a skill learns while not learned and its fitness
is below f_thr, and otherwise re-assesses its accepted A. So a skill whose fitness reached
f_thr is confirmed by re-assessments before it counts as learned, and a learned skill that
reads one bad assessment is re-assessed again rather than re-learned. Integers only.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .params import SkillSpec

__all__ = ["AssessmentConfig", "CANDIDATE_EXECUTIONS", "MASTERY_WINDOW_MAX", "history_push", "mastered",
           "needs_reassessment", "median_fitness", "RECHECK_AFTER_MAX", "counts_fails", "fails_next", "needs_base_recheck"]

#: Executions a candidate's assessment may take: odd, so the median is one of them, and at most
#: 9, the C++ runtime's buffer (csrc/src/assessment.hpp), as for pose_samples.
CANDIDATE_EXECUTIONS = (1, 3, 5, 7, 9)
#: The longest mastery window: the bits of the history word.
MASTERY_WINDOW_MAX = 32
#: The most f = 0 learning executions recheck_base_after may wait for: the uint8 count's range.
RECHECK_AFTER_MAX = 255


@dataclass(frozen=True, kw_only=True)
class AssessmentConfig:
    """The ``[assessment]`` table; the defaults are the paper's method."""

    candidate_executions: int = 1  #: k: a promising candidate's fitness is the median of k executions
    mastery_passes: int = 1  #: m: assessments at f_thr among the last n that make a skill learned
    mastery_window: int = 1  #: n: the assessments the mastery rule looks at
    recheck_base_after: int = 0  #: r: this many f = 0 learning executions of a move skill re-assess its base; 0 off

    def __repr__(self) -> str:
        """The dataclass's repr, without ``recheck_base_after`` while it is off, so a config that
        does not use it keeps the plan hash it had before the option existed (agent.plan_hash)."""
        shown = [f for f in fields(self) if f.name != "recheck_base_after" or self.recheck_base_after]
        return f"AssessmentConfig({', '.join(f'{f.name}={getattr(self, f.name)!r}' for f in shown)})"

    @property
    def counts_fails(self) -> bool:
        """Whether a move skill's state holds its count of f = 0 learning executions."""
        return self.recheck_base_after > 0

    @property
    def keeps_history(self) -> bool:
        """Whether the skill state holds the mastery history: only a window over one assessment."""
        return self.mastery_window > 1

    @property
    def is_paper(self) -> bool:
        return self == AssessmentConfig()


def history_push(history: int, passed: bool, window: int) -> int:
    """The history after one more assessment: shifted up, ``passed`` in bit 0, ``window`` bits kept."""
    mask = (1 << window) - 1
    return ((history << 1) | int(passed)) & mask


def mastered(history: int, passes: int) -> bool:
    """At least ``passes`` of the assessments the history holds were at f_thr."""
    return bin(history).count("1") >= passes


def needs_reassessment(f_first: int, f_cur: int, k: int) -> bool:
    """A candidate is executed again when its first fitness would beat or equal the accepted A's."""
    return k > 1 and f_first >= f_cur


def counts_fails(rule: AssessmentConfig, spec: SkillSpec) -> bool:
    """Whether the skill's state counts its f = 0 learning executions: a move skill (one with a
    base skill and a learner) under ``recheck_base_after``."""
    return rule.counts_fails and spec.base is not None and spec.learner != "none"


def fails_next(fails: int, f_new: int) -> int:
    """The count of f = 0 learning executions in a row after one more, assessed at ``f_new``."""
    return min(fails + 1, RECHECK_AFTER_MAX) if f_new <= 0 else 0


def needs_base_recheck(fails: int, after: int) -> bool:
    """The base skill is re-assessed once ``after`` (> 0) learning executions in a row scored f = 0."""
    return after > 0 and fails >= after


def median_fitness(fs: list[int]) -> int:
    """The median of an odd number of fitnesses (one of them). O(k log k)."""
    if len(fs) % 2 != 1:
        raise ValueError(f"a median needs an odd number of fitnesses, got {len(fs)}")
    return sorted(fs)[len(fs) // 2]
