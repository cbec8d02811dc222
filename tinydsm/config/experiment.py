"""The experiment config: a run's length, seed, payload events and health scope, from TOML.

The dataclasses (``ExperimentConfig``, ``Event``) are defined here, not in the model, as the
model never reads them: the world and the experiments do. Every error names its key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from tinydsm.model.errors import ConfigError, UsageError

from .tables import Table, read_toml
from .world import WorldParams

__all__ = ["Event", "ExperimentConfig", "load_experiment", "parse_experiment", "check_minutes",
           "check_steps", "MAX_MINUTES", "MAX_PAYLOAD_G", "HEALTH_SCOPES", "DEFAULT_HEALTH", "DEFAULT_MINUTES",
           "DEFAULT_SEED"]

#: What a run can mean: at most a day of simulated time.
MAX_MINUTES = 24 * 60.0
#: A run's length and seed when neither the experiment file nor the command line gives one (the
#: generated firmware's seed too: tinydsm.codegen.pico.firmware_context).
DEFAULT_MINUTES = 15.0
DEFAULT_SEED = 1
#: The payloads at most this heavy in all, g (the body itself is at most world.mass_g's bound).
MAX_PAYLOAD_G = 10_000.0
#: Which skills the health metrics of Appendix C range over (docs/paper-notes.md):
#: "kg": every skill of the KG from t0 (a skill not yet selected has R_k = t), and H
#: normalised by log K for all K skills of the KG, as the mean fitness is;
#: "pool": N_max over the current pool, R_k counted from a skill's discovery, and H over
#: the K skills discovered so far. The experiment config chooses; tinydsm.experiments.metrics computes.
HEALTH_SCOPES = ("kg", "pool")
DEFAULT_HEALTH = "kg"


@dataclass(frozen=True, kw_only=True)
class Event:
    at_ms: int  #: simulated time of the event
    kind: str  #: "payload"
    grams: float = 0.0


@dataclass(frozen=True, kw_only=True)
class ExperimentConfig:
    minutes: float = DEFAULT_MINUTES
    seed: int = DEFAULT_SEED
    events: tuple[Event, ...] = ()
    health: str = DEFAULT_HEALTH  #: which skills the metrics of Appendix C range over (metrics.HEALTH_SCOPES)

    @property
    def duration_ms(self) -> int:
        return round(self.minutes * 60_000)


def check_minutes(key: str, minutes: float) -> None:
    """A run's length: finite, positive and at most MAX_MINUTES (a day of simulated time)."""
    if not math.isfinite(minutes):
        raise ConfigError(key, minutes, "must be finite")
    if not 0 < minutes <= MAX_MINUTES:
        raise ConfigError(key, minutes, f"must be in (0, {MAX_MINUTES:g}] simulated minutes (a day)")


def check_steps(key: str, minutes: float) -> None:
    """A run of ``minutes`` has a step: its span (ExperimentConfig.duration_ms) is at least 1 ms.
    A run with none measures nothing, so every command that runs one refuses it (a key given
    as ``--x`` is the command line's: UsageError; else the file's: ConfigError)."""
    if ExperimentConfig(minutes=minutes).duration_ms < 1:
        error = UsageError if key.startswith("--") else ConfigError
        raise error(key, minutes, "is under a millisecond of simulated time: the run would have no step")


def parse_experiment(data: Mapping[str, Any], *, minutes: float | None = None,
                     seed: int | None = None, health: str | None = None,
                     world: WorldParams | None = None) -> ExperimentConfig:
    """``world``: the robot's, when known; a payload under which it could never move is refused."""
    robot = next((k for k in ("sas", "kg", "skills") if k in data), None)
    if robot is not None:  # the two kinds of file given the other's way round
        raise ConfigError(robot, data[robot], "belongs to a robot config, not an experiment: "
                                              "give this file as --config")
    t = Table(data, "")
    m_file = t.number("minutes", DEFAULT_MINUTES, positive=True, hi=MAX_MINUTES)
    s_file = t.get("seed", DEFAULT_SEED, (int,))
    m = m_file
    if minutes is not None:  # the command line overrides the file
        check_minutes("--minutes", minutes)
        m = minutes
    s = seed if seed is not None else s_file
    if not 0 <= s < 1 << 64:
        raise ConfigError("--seed" if seed is not None else "seed", s, "must be in [0, 2**64)")
    h_file = t.get("health", DEFAULT_HEALTH, (str,))
    h = health if health is not None else h_file
    for value in (h_file, h):  # the file's value is checked even when the command line overrides it
        if value not in HEALTH_SCOPES:
            raise ConfigError("health", value, f"must be one of {', '.join(HEALTH_SCOPES)}")
    events = []
    carried = 0.0  # the payloads add up: the load they make is bounded, not each alone
    for i, raw in enumerate(t.get("events", [], (list,))):
        e = Table(raw, f"events[{i}]")
        kind = e.get("kind", ..., (str,))
        if kind != "payload":
            raise ConfigError(e.key("kind"), kind, "must be 'payload'")
        at = e.number("at_min", ..., lo=0, hi=MAX_MINUTES)
        if at >= m:
            raise ConfigError(e.key("at_min"), at, f"is not before the end of the run ({m} min)")
        grams = float(e.number("grams", ..., positive=True, hi=MAX_PAYLOAD_G))
        carried += grams
        if carried > MAX_PAYLOAD_G:
            raise ConfigError(e.key("grams"), grams, f"brings the payloads to {carried:,.0f} g in all, more than "
                                                     f"{MAX_PAYLOAD_G:,.0f} g")
        if world is not None and world.stalls(carried):
            raise ConfigError(e.key("grams"), grams, f"brings the payloads to {carried:g} g, which "
                                                     + world.stall_reason(carried))
        events.append(Event(at_ms=round(at * 60_000), kind=kind, grams=grams))
        e.done()
    t.done()
    return ExperimentConfig(minutes=float(m), seed=s, events=tuple(sorted(events, key=lambda ev: ev.at_ms)),
                            health=h)


def load_experiment(path: str | Path | None = None, **overrides: Any) -> ExperimentConfig:
    return parse_experiment(read_toml(path, "experiment") if path is not None else {}, **overrides)
