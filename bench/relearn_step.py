"""Why relearning after the +380 g load is a step in the first fit's world (docs/results.md,
"Why relearning after the load is a step").

    PYTHONPATH=. python bench/relearn_step.py [--seeds 1,3,4] [--resistances 1,1.3,1.5,2,2.5]

The world is the first fit's (docs/results/calibration/fit-first.json: payload_resistance 2.5,
dead zone 14 %), the paper-robot preset before the calibration read Sec. V-B's constraint on the
load; its seed 1's learned commands are the table's.

1. The drive table: seed 1's learned commands (MA on AMA's forces, ML on AML's) driven from
   rest in that world (its seed 3), unloaded and with 380 g at each
   payload_resistance; MA's forces also at tau's ceiling of 8,000 ms.
2. The traces: for each seed, the adaptation run (`tinydsm adapt`'s: +380 g at 6.5 min, 18
   minutes), and for every skill executed after the load: how often, how many learning
   executions, how many of them scored f = 0, the best candidate, the final fitness and the
   learner's temperature when it was first given one again. Skills never executed after the load
   are listed as such. Seeded: the same output every time.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

from calibrate_world import LOAD_AT_MIN as LOAD_MIN, LOAD_G, drive_from_rest

from tinydsm.config.experiment import Event, ExperimentConfig
from tinydsm.config.robot import load_robot
from tinydsm.config.world import WorldParams
from tinydsm.experiments.development import Development
from tinydsm.model.fixed import q16_to_float

MINUTES = 18.0  # the first fit's adaptation run (docs/results.md, "The fit")
#: the first fit's world, where the load stops the robot at the atomic skills' forces
FIRST_FIT: dict[str, float] = json.loads(
    (Path(__file__).resolve().parents[1] / "docs/results/calibration/fit-first.json").read_text())["world_fields"]
#: seed 1's accepted commands before the load (the trace of `tinydsm adapt` in the first fit's world)
COMMANDS = (("MA: AMA's forces (-0.393, 0.447), tau 2,235 ms", (-0.393, 0.447), 2235, "deg"),
            ("MA: the same at tau's ceiling, 8,000 ms", (-0.393, 0.447), 8000, "deg"),
            ("ML: AML's forces (0.444, 0.513), tau 1,243 ms", (0.444, 0.513), 1243, "mm"))


def drive(params: WorldParams, grams: float, duty: tuple[float, float], tau: int) -> tuple[float, float]:
    return drive_from_rest(params, 3, duty, tau, grams)


def drive_table(resistances: list[float]) -> None:
    base = WorldParams(**FIRST_FIT)
    print("| command (seed 1's) | unloaded | " + " | ".join(f"+380 g, resistance {r:g}" for r in resistances) + " |")
    print("|---" * (2 + len(resistances)) + "|")
    for label, duty, tau, unit in COMMANDS:
        cells = []
        for grams, r in [(0.0, 1.0)] + [(LOAD_G, r) for r in resistances]:
            d, psi = drive(dataclasses.replace(base, payload_resistance=r), grams, duty, tau)
            cells.append(f"{psi:.1f}°" if unit == "deg" else f"{d:.1f} mm")
        print(f"| {label} | " + " | ".join(cells) + " |")


def trace(seed: int) -> None:
    robot = dataclasses.replace(load_robot(None), world=WorldParams(**FIRST_FIT))
    event = Event(at_ms=round(LOAD_MIN * 60_000), kind="payload", grams=LOAD_G)
    dev = Development(robot, ExperimentConfig(minutes=MINUTES, seed=seed, events=(event,)))
    names = dev.agent.kg.names
    seen: dict[str, dict] = {}
    for row in dev.rows():
        if row["t_ms"] < LOAD_MIN * 60_000:
            continue
        s = row["selected"]
        slot = dev.agent.slots[names.index(s)]
        k = seen.setdefault(s, {"first": row["t_ms"] / 60_000, "n": 0, "f_new": [], "T": None})
        k["n"] += 1
        if row["learning"]:
            k["f_new"].append(row["f_new"])
        if k["T"] is None and slot.learner is not None and "temperature" in [f.name for f in slot.learner.layout]:
            k["T"] = q16_to_float(slot.learner.get("temperature"))
        k["f"] = row["skills"][s]["f"]
    print(f"seed {seed}:")
    for s in names:
        if s not in seen:
            print(f"  {s}: never executed after the load")
            continue
        k = seen[s]
        fn = k["f_new"]
        best = f"{max(fn):.3f}" if fn else "—"
        temp = "—" if k["T"] is None else f"{k['T']:.4f}"
        print(f"  {s}: first at {k['first']:.2f} min, executed {k['n']}, learning {len(fn)}, "
              f"f = 0 in {sum(f == 0 for f in fn)}, best candidate {best}, final f {k['f']:.3f}, "
              f"temperature when executed learning {temp}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="1,3,4")
    ap.add_argument("--resistances", default="1,1.3,1.5,2,2.5")
    args = ap.parse_args()
    drive_table([float(r) for r in args.resistances.split(",")])
    print()
    for seed in (int(s) for s in args.seeds.split(",")):
        trace(seed)


if __name__ == "__main__":
    main()
