"""Golden runs: short development runs whose every step is pinned, so a change of behaviour shows.

Each case is a robot, a seed and a few simulated minutes. Its golden file
(``tests/golden/<case>.json``) holds, for every step, the pose packets the
world gave and the step's ``StepDigest`` (the decisions, the motor commands
and the image digest). Checking a case replays the packets into a fresh agent
(no world involved) and reports the first step whose digest differs.

After an intended change of behaviour, regenerate them and read the diff::

    scripts/golden            # = .venv/bin/python -m tinydsm.experiments.golden tests/golden
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from tinydsm.config.experiment import Event, ExperimentConfig
from tinydsm.config.robot import load_robot
from tinydsm.model.agent import Agent
from tinydsm.model.memory.requests import MemoryConfig
from tinydsm.model.params import RobotConfig

from .development import Development
from .replay import StepDigest, digest, replay_step, unpacket

__all__ = ["CASES", "Case", "record", "check", "main", "FORMAT"]

#: Version of the golden file format.
FORMAT = 1


@dataclass(frozen=True)
class Case:
    name: str
    robot: Callable[[], RobotConfig]
    seed: int
    minutes: float
    events: tuple[Event, ...] = ()


def _robot(learner: str = "sa", policy: str = "compact") -> Callable[[], RobotConfig]:
    def make() -> RobotConfig:
        r = load_robot().with_learner(learner)
        return dataclasses.replace(r, memory=MemoryConfig(policy=policy))
    return make


CASES = (
    Case("sa_compact", _robot("sa"), 11, 3.0),
    Case("q_compact", _robot("q"), 12, 3.0),
    Case("random_compact", _robot("random"), 13, 2.0),
    Case("sa_paper", _robot("sa", "paper"), 14, 3.0),
    Case("q_paper_load", _robot("q", "paper"), 15, 4.0,
         (Event(at_ms=120_000, kind="payload", grams=380.0),)),
)


def record(case: Case) -> dict:
    """Run the case in the world; its golden document."""
    robot = case.robot()
    dev = Development(robot, ExperimentConfig(minutes=case.minutes, seed=case.seed, events=case.events))
    rows = [(row["packets"], row["image"]) for row in dev.rows()]
    # the digests: replay the recorded packets (the same code path as ``check``), which must
    # leave the images the run in the world left
    agent = Agent(robot, case.seed)
    steps = []
    for t, (packets, image) in enumerate(rows):
        res, _ = replay_step(agent, [unpacket(p) for p in packets])
        d = digest(agent, res)
        if d.image != image:
            raise RuntimeError(f"{case.name}: the replay of step {t} left another image than the run")
        steps.append({"packets": packets, "digest": d.as_json()})
    return {"format": FORMAT, "case": case.name, "seed": case.seed, "minutes": case.minutes,
            "image_bytes": len(agent.memory.sram), "steps": steps}


def check(case: Case, doc: dict) -> str | None:
    """Replay a golden document; None if every step matches, else the first difference."""
    agent = Agent(case.robot(), doc["seed"])
    for t, s in enumerate(doc["steps"]):
        res, io = replay_step(agent, [unpacket(p) for p in s["packets"]])
        got, want = digest(agent, res), StepDigest.from_json(s["digest"])
        if got != want or not io.exhausted:
            diffs = [f.name for f in dataclasses.fields(StepDigest) if getattr(got, f.name) != getattr(want, f.name)]
            return f"{case.name}: step {t} differs in {', '.join(diffs) or 'packets read'}"
    return None


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tinydsm.experiments.golden", description="regenerate the golden runs")
    p.add_argument("folder", type=Path)
    args = p.parse_args(argv)
    args.folder.mkdir(parents=True, exist_ok=True)
    for case in CASES:
        doc = record(case)
        path = args.folder / f"{case.name}.json"
        # one step per line, so that a diff shows which steps changed
        lines = [json.dumps({k: v for k, v in doc.items() if k != "steps"})[:-1] + ', "steps": [']
        lines += [json.dumps(s, separators=(",", ":")) + ("," if i < len(doc["steps"]) - 1 else "")
                  for i, s in enumerate(doc["steps"])]
        lines.append("]}")
        path.write_text("\n".join(lines) + "\n")
        print(f"{path}: {len(doc['steps'])} steps", file=sys.stderr)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
