"""The run summary: when each skill was discovered and first reached f_thr, and where it ended.

The experience E (Appendix B) is reported over every skill of the KG and, beside it,
over the skills this body can develop (tinydsm.experiments.development.developable): a skill whose
sensor or actuator the body lacks never enters the pool, so E over all of them cannot
reach its total. For a body that can develop every skill the two are one figure.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Sequence

from tinydsm.config.experiment import DEFAULT_HEALTH
from tinydsm.model.fixed import q16_to_float
from tinydsm.model.params import RobotConfig

from .metrics import RunMetrics

__all__ = ["SkillSummary", "RunSummary", "summarise", "format_summary", "experience_text", "fixed"]


def fixed(value: float, digits: int = 3) -> str:
    """``value`` with ``digits`` decimals; a value that rounds to zero prints as 0, never -0."""
    text = f"{value:.{digits}f}"
    return text[1:] if text.startswith("-") and float(text) == 0 else text


@dataclass(frozen=True)
class SkillSummary:
    name: str
    discovered_min: float | None  #: simulated minutes at discovery
    learned_min: float | None  #: first time f >= f_threshold
    final_fitness: float
    executions: int
    developable: bool = True  #: the body has what the skill and its prerequisites need


@dataclass(frozen=True)
class RunSummary:
    robot: str
    learner: str
    seed: int
    minutes: float
    steps: int
    final_experience: int
    skills: tuple[SkillSummary, ...]
    metrics: RunMetrics
    health: str = DEFAULT_HEALTH  #: the skills H and N_max range over (metrics.HEALTH_SCOPES)

    @property
    def developable_skills(self) -> int:
        """The denominator of E over the developable skills (E itself never counts another)."""
        return sum(k.developable for k in self.skills)

    def to_json(self) -> dict:
        d = asdict(self)
        d["metrics"]["im_score"] = self.metrics.score
        d["developable_skills"] = self.developable_skills
        return d


def summarise(robot: RobotConfig, rows: Sequence[dict], *, seed: int, minutes: float,
              health: str = DEFAULT_HEALTH) -> RunSummary:
    from .development import developable

    out = []
    for spec, can in zip(robot.skills, developable(robot)):
        thr = q16_to_float(spec.f_threshold)
        disc = learned = None
        final, count = 0.0, 0
        for r in rows:
            s = r["skills"].get(spec.name)
            if s is None:
                continue
            if disc is None:
                disc = r["t_ms"] / 60_000
            if learned is None and s["f"] >= thr:
                learned = r["t_ms"] / 60_000
            final = s["f"]
            count += r["selected"] == spec.name
        out.append(SkillSummary(spec.name, disc, learned, final, count, can))
    learner = robot.learner.kind
    return RunSummary(robot.name, learner, seed, minutes, len(rows), rows[-1]["E"] if rows else 0,
                      tuple(out), RunMetrics.from_rows(rows, minutes * 60_000), health)


def experience_text(s: RunSummary) -> str:
    """``E/total``, and beside it E over the developable skills when the body lacks what some need."""
    text = f"{s.final_experience}/{len(s.skills)}"
    never = [k.name for k in s.skills if not k.developable]
    if never:
        text += (f" ({s.final_experience}/{s.developable_skills} of the developable skills; "
                 f"the body can never develop {', '.join(never)})")
    return text


def _minutes(v: float | None) -> str:
    return "never" if v is None else f"{v:6.2f} min"


def format_summary(s: RunSummary, command: str = "run", clock: str = "simulated") -> str:
    """The run's summary as ``tinydsm COMMAND`` prints it; ``clock``: whose minutes they are
    (``tinydsm hil``'s are emulated)."""
    w = max([7, *(len(k.name) for k in s.skills)]) + 1  # the name column: a name may have 31 characters
    lines = [
        f"tinydsm {command}: robot {s.robot}, learner {s.learner}, seed {s.seed}, "
        f"{s.minutes:g} {clock} min, {s.steps} interactions",
        f"{'skill':<{w}}{'discovered':>14}{'reached f_thr':>16}{'final f':>10}{'runs':>7}",
    ]
    for k in s.skills:
        lines.append(f"{k.name:<{w}}{_minutes(k.discovered_min):>14}{_minutes(k.learned_min):>16}"
                     f"{fixed(k.final_fitness):>10}{k.executions:>7}")
    m = s.metrics
    lines.append(f"experience E = {experience_text(s)}; mean fitness {fixed(m.final_mean_fitness)}; "
                 f"time-averaged f {fixed(m.f_bar)}, H {fixed(m.h_bar)}, Nmax {fixed(m.nmax_bar, 2)}, "
                 f"IM Score {fixed(m.score)}"
                 + (" (Nmax over the pool, H over the skills discovered so far)" if s.health == "pool" else ""))
    return "\n".join(lines)
