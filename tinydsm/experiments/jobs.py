"""Many development runs across processes, for the experiment commands.

Runs go through a standard ``concurrent.futures`` executor, so a larger engine
can stand in for it (a Dask cluster's, commands/common.py); every run is seeded
on its own and results come back in job order, never in the order they complete,
so they depend neither on the number of workers nor on where they ran.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from typing import Callable, Sequence

from tinydsm.config.experiment import ExperimentConfig
from tinydsm.model.params import RobotConfig

from .development import develop
from .metrics import RunMetrics
from .summary import summarise

__all__ = ["Job", "RunRecord", "run_jobs", "default_workers"]


@dataclass(frozen=True)
class Job:
    label: str  #: the group this run belongs to (a learner, an IM configuration ...)
    robot: RobotConfig
    experiment: ExperimentConfig
    agent: str = "python"  #: which agent drives the world: "python" (the model) or "native" (C++)


@dataclass(frozen=True)
class RunRecord:
    """What the experiment commands keep of one run."""

    label: str
    seed: int
    t_min: list[float]
    f_mean: list[float]
    n_max: list[float]
    entropy: list[float]
    experience: list[int]
    fitness: dict[str, list[float]]  #: per skill, NaN before its discovery
    motivation: dict[str, list[float]]
    learned_min: dict[str, float | None]
    final_fitness: dict[str, float]
    events: list[tuple[float, str]]
    metrics: RunMetrics
    extra: dict = field(default_factory=dict)


def execute_job(job: Job) -> RunRecord:
    rows = list(develop(job.robot, job.experiment, agent=job.agent))
    names = [s.name for s in job.robot.skills]
    nan = math.nan
    summary = summarise(job.robot, rows, seed=job.experiment.seed, minutes=job.experiment.minutes,
                        health=job.experiment.health)
    return RunRecord(
        label=job.label,
        seed=job.experiment.seed,
        t_min=[r["t_ms"] / 60_000 for r in rows],
        f_mean=[r["f_mean"] for r in rows],
        n_max=[r["N_max"] for r in rows],
        entropy=[r["H"] for r in rows],
        experience=[r["E"] for r in rows],
        fitness={n: [r["skills"][n]["f"] if n in r["skills"] else nan for r in rows] for n in names},
        motivation={n: [r["skills"][n]["m"] if n in r["skills"] else nan for r in rows] for n in names},
        learned_min={k.name: k.learned_min for k in summary.skills},
        final_fitness={k.name: k.final_fitness for k in summary.skills},
        events=[(r["t_ms"] / 60_000, e) for r in rows for e in r["events"]],
        metrics=summary.metrics,
    )


def default_workers() -> int:
    return max(1, os.cpu_count() or 1)


def run_jobs(jobs: Sequence[Job], workers: int | None = None,
             on_done: Callable[[], None] | None = None,
             executor: Executor | None = None) -> list[RunRecord]:
    """Run every job; results in job order whatever the worker count."""
    workers = workers or default_workers()
    if workers == 1 and executor is None:
        out = []
        for j in jobs:
            out.append(execute_job(j))
            if on_done:
                on_done()
        return out
    own = executor is None
    ex = executor or ProcessPoolExecutor(max_workers=workers)
    try:
        futures = {ex.submit(execute_job, j): i for i, j in enumerate(jobs)}
        results: list[RunRecord | None] = [None] * len(jobs)
        for fut in as_completed(futures):
            results[futures[fut]] = fut.result()
            if on_done:
                on_done()
    finally:
        if own:
            ex.shutdown()
    return results  # type: ignore[return-value]
