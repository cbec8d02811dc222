"""Why the square (MS) stays below f_thr after the +380 g load in the seeds that never relearn
(docs/results.md, "Why the square stays down after the load").

    PYTHONPATH=. python bench/ms_after_load.py [--preset paper-robot | --fit FIT_JSON] [--seeds 1,7,9]

MS has no learner of its own: it executes ML and MA four times (tinydsm/configs/millirobot.toml),
so its fitness changes only when it is executed again, and it is in the pool only while ML and MA
are learned (kg.query_pool). For each seed, the calibration's adaptation run (+380 g at 6.5 min,
30 minutes, bench/calibrate_world.py) and, from the load on: when each of ML, MA and MS fell
below f_thr and when it was back; while MS was below f_thr, how many steps it spent in the pool,
how many of them after ML and MA were both back at f_thr, how often it was selected then and
what those executions scored (and ML's and MA's own last fitness then), and its motivation's
rank in the pool on those steps (1: the highest, the one the IM selects when it exploits). Seeded: the same output every time.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
from pathlib import Path

from tinydsm.config.experiment import Event, ExperimentConfig
from tinydsm.config.robot import load_robot
from tinydsm.config.world import PRESETS, WorldParams
from tinydsm.experiments.development import Development
from tinydsm.model.fixed import q16_to_float

LOAD_G, LOAD_MIN, MINUTES = 380.0, 6.5, 30.0  # the calibration's adaptation run
WATCH = ("ML", "MA", "MS")


def trace(world: WorldParams, seed: int) -> None:
    robot = dataclasses.replace(load_robot(None), world=world)
    thr = {s.name: q16_to_float(s.f_threshold) for s in robot.skills}
    load_ms = round(LOAD_MIN * 60_000)
    event = Event(at_ms=load_ms, kind="payload", grams=LOAD_G)
    dev = Development(robot, ExperimentConfig(minutes=MINUTES, seed=seed, events=(event,)))
    fell: dict[str, float] = {}
    back: dict[str, float] = {}
    f_last = {s.name: 0.0 for s in robot.skills}
    steps = in_pool = in_pool_steps_back = 0
    ms_runs: list[tuple[float, float, bool, float, float]] = []  # (minute, MS's f, ML and MA at f_thr, their f)
    ranks: list[int] = []
    for row in dev.rows():
        t = row["t_ms"] / 60_000
        for n, s in row["skills"].items():
            f_last[n] = s["f"]
        if row["t_ms"] < load_ms:
            continue
        for n in WATCH:
            below = f_last[n] < thr[n]
            if below and n not in fell:
                fell[n] = t
            elif not below and n in fell and n not in back:
                back[n] = t
        if "MS" not in fell or "MS" in back:
            continue
        steps_back = all(f_last[n] >= thr[n] for n in ("ML", "MA"))
        steps += 1
        if "MS" in row["pool"]:
            in_pool += 1
            if steps_back:
                in_pool_steps_back += 1
                m = sorted((s["m"] for s in row["skills"].values()), reverse=True)
                ranks.append(m.index(row["skills"]["MS"]["m"]) + 1)
        if row["selected"] == "MS":
            ms_runs.append((t, row["skills"]["MS"]["f"], steps_back, f_last["ML"], f_last["MA"]))
    print(f"seed {seed}:")
    for n in WATCH:
        if n not in fell:
            print(f"  {n}: not knocked below f_thr")
        else:
            print(f"  {n}: below f_thr at {fell[n]:.2f} min, " +
                  (f"back at {back[n]:.2f} min" if n in back else "never back by 30 min"))
    if "MS" not in fell:
        return
    back_runs = [r for r in ms_runs if r[2]]
    rank = f"median rank {statistics.median(ranks):g} of the pool, first in {sum(r == 1 for r in ranks)}" \
        if ranks else "—"
    print(f"  while MS was below f_thr: {steps} steps, MS in the pool in {in_pool}, {in_pool_steps_back} of them with ML and MA "
          f"at f_thr ({rank}); selected {len(ms_runs)} times, {len(back_runs)} of them with ML and MA at f_thr")
    if back_runs:
        span = lambda k: f"{min(r[k] for r in back_runs):.3f}–{max(r[k] for r in back_runs):.3f}"  # noqa: E731
        print(f"  those {len(back_runs)} executions, {back_runs[0][0]:.2f}–{back_runs[-1][0]:.2f} min: MS scored "
              f"{span(1)} (f_thr {thr['MS']:.2f}), with ML at {span(3)} and MA at {span(4)} "
              f"(f_thr {thr['ML']:.2f}, {thr['MA']:.2f})")

def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="paper-robot", choices=sorted(PRESETS))
    ap.add_argument("--fit", metavar="FIT_JSON", help="a search's best world (its fit.json) instead of the preset")
    ap.add_argument("--seeds", default="1,7,9")
    args = ap.parse_args()
    fields = json.loads(Path(args.fit).read_text())["world_fields"] if args.fit else PRESETS[args.preset]
    for seed in (int(s) for s in args.seeds.split(",")):
        trace(WorldParams(**fields), seed)


if __name__ == "__main__":
    main()
