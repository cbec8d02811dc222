"""The run summary: when each skill was discovered and first reached f_thr, and where it ended."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Sequence

from .config import RobotConfig
from .fixed import q16_to_float
from .metrics import DEFAULT_HEALTH, RunMetrics

__all__ = ["SkillSummary", "RunSummary", "summarise", "format_summary", "fixed"]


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

    def to_json(self) -> dict:
        d = asdict(self)
        d["metrics"]["im_score"] = self.metrics.score
        return d


def summarise(robot: RobotConfig, rows: Sequence[dict], *, seed: int, minutes: float,
              health: str = DEFAULT_HEALTH) -> RunSummary:
    out = []
    for spec in robot.skills:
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
        out.append(SkillSummary(spec.name, disc, learned, final, count))
    learner = robot.learner.kind
    return RunSummary(robot.name, learner, seed, minutes, len(rows), rows[-1]["E"] if rows else 0,
                      tuple(out), RunMetrics.from_rows(rows, minutes * 60_000), health)


def _minutes(v: float | None) -> str:
    return "never" if v is None else f"{v:6.2f} min"


def format_summary(s: RunSummary) -> str:
    lines = [
        f"tinydsm run: robot {s.robot}, learner {s.learner}, seed {s.seed}, "
        f"{s.minutes:g} simulated min, {s.steps} interactions",
        f"{'skill':<8}{'discovered':>14}{'reached f_thr':>16}{'final f':>10}{'runs':>7}",
    ]
    for k in s.skills:
        lines.append(f"{k.name:<8}{_minutes(k.discovered_min):>14}{_minutes(k.learned_min):>16}"
                     f"{fixed(k.final_fitness):>10}{k.executions:>7}")
    m = s.metrics
    lines.append(f"experience E = {s.final_experience}/{len(s.skills)}; mean fitness {fixed(m.final_mean_fitness)}; "
                 f"time-averaged f {fixed(m.f_bar)}, H {fixed(m.h_bar)}, Nmax {fixed(m.nmax_bar, 2)}, "
                 f"IM Score {fixed(m.score)}"
                 + (" (Nmax over the pool, H over the skills discovered so far)" if s.health == "pool" else ""))
    return "\n".join(lines)
