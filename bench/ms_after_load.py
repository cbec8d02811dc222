"""Why the square (MS) stays below f_thr after the +380 g load in the seeds that never relearn, and
when it comes back where it does (docs/results.md, "Why the square stays down after the load").

    PYTHONPATH=. python bench/ms_after_load.py [--preset paper-robot | --fit FIT_JSON] [--seeds 3,7,10] [--table LABEL]

MS has no learner of its own: it executes ML and MA four times (tinydsm/configs/millirobot.toml),
so its fitness changes only when it is executed again, and it is in the pool only while ML and MA
are learned (kg.query_pool). For each seed, the calibration's adaptation run (+380 g at 6.5 min,
30 minutes, bench/calibrate_world.py) and, from the load on: when each of ML, MA and MS fell
below f_thr and when it was back; while MS was below f_thr, how many steps it spent in the pool,
how many of them after ML and MA were both back at f_thr, how often it was selected then and
what those executions scored (and ML's and MA's own last fitness then), its motivation's rank
in the pool on those steps (1: the highest, the one the IM selects when it exploits) against the
next skill's motivation, and how often ML or MA regressed during MS's own executions. Where MS
is never back, also every skill's regressions and relearnings after the load, and what the
learning executions of a step that never came back after its last regression scored (their f, τ
and how many were accepted), and the τ at which its base skill's forces of then score f > 0 from
rest under the load (scoring_taus). Seeded: the same output every time.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import statistics
from pathlib import Path

from calibrate_world import ADAPT_MINUTES as MINUTES, LOAD_AT_MIN as LOAD_MIN, LOAD_G, loaded_motion

from tinydsm.config.experiment import Event, ExperimentConfig
from tinydsm.config.robot import load_robot
from tinydsm.config.world import PRESETS, WorldParams
from tinydsm.experiments.development import Development
from tinydsm.model.fixed import q16_to_float

WATCH = ("ML", "MA", "MS")


def trace(world: WorldParams, seed: int) -> dict:
    """One seed's figures (see the module's docstring); ``report`` prints them."""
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
    ms_m: list[tuple[float, float]] = []  # (MS's motivation, the next skill's) while it was in the pool
    regressed = {"ML": 0, "MA": 0}  # regressions of a step during MS's own executions
    before = None  # MS's fitness when the load came
    changes: list[tuple[float, str]] = []  # (minute, "regressed:ML" / "learned:ML" ...) from the load on
    learning: list[tuple[float, str, float, int, float, bool]] = []  # each learning execution: (minute, skill,
    # f_new, τ ms, the distance between its start and end readings in mm, accepted)
    names = [s.name for s in robot.skills]
    base_forces: dict[str, tuple[float, float]] = {}  # ML's and MA's base skill's forces at their last regression
    base = {s.name: s.requires[0] for s in robot.skills if s.name in ("ML", "MA")}  # the KG's (Sec. IV-C)
    for row in dev.rows():
        t = row["t_ms"] / 60_000
        for n, s in row["skills"].items():
            f_last[n] = s["f"]
        if row["t_ms"] < load_ms:
            before = f_last["MS"]
            continue
        changes += [(t, e) for e in row["events"] if e.split(":")[0] in ("regressed", "learned")]
        for n, b in base.items():
            if f"regressed:{n}" in row["events"]:
                f1, f2 = dev.agent.slots[names.index(b)].params()[:2]
                base_forces[n] = (q16_to_float(f1), q16_to_float(f2))
        if row["learning"]:
            (x0, y0, _), (x1, y1, _) = row["pose_start"], row["pose_end"]
            learning.append((t, row["selected"], row["f_new"], row["command"][0][0][1], math.hypot(x1 - x0, y1 - y0),
                             bool(row["accepted"])))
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
                ms_m.append((row["skills"]["MS"]["m"], max(s["m"] for n, s in row["skills"].items() if n != "MS")))
        if row["selected"] == "MS":
            for n in regressed:
                regressed[n] += f"regressed:{n}" in row["events"]
            ms_runs.append((t, row["skills"]["MS"]["f"], steps_back, f_last["ML"], f_last["MA"]))
    back_runs = [r for r in ms_runs if r[2]]
    return {"seed": seed, "world": world, "thr": thr, "fell": fell, "back": back, "before": before, "steps": steps,
            "in_pool": in_pool, "in_pool_steps_back": in_pool_steps_back, "ranks": ranks, "ms_runs": ms_runs,
            "back_runs": back_runs, "ms_m": ms_m, "regressed": regressed, "changes": changes,
            "learning": learning, "f_end": dict(f_last), "base_forces": base_forces}


def last_regression(fig: dict, name: str) -> float | None:
    """The minute of ``name``'s last regression after the load, if it was not learned again after it."""
    last = None
    for t, e in fig["changes"]:
        if e == f"regressed:{name}":
            last = t
        elif e == f"learned:{name}":
            last = None
    return last


def learning_after(fig: dict, name: str, since: float) -> list[tuple[float, str, float, int, float]]:
    """``name``'s learning executions from minute ``since`` on."""
    return [r for r in fig["learning"] if r[1] == name and r[0] >= since]


def scoring_taus(world: WorldParams, seed: int, name: str, forces: tuple[float, float]) -> list[int]:
    """The τ on a 50 ms grid up to ``name``'s ceiling at which ``forces``, driven once from rest with
    the load on in a fresh world of ``seed`` (calibrate_world.loaded_motion), score f > 0 for ML or
    MA: a motion within r = t / 2 of the target t (Sec. IV-C)."""
    spec = {s.name: s for s in load_robot(None).skills}[name]
    target = q16_to_float(spec.distance if name == "ML" else spec.angle)
    unit = "mm" if name == "ML" else "deg"
    return [tau for tau in range(50, spec.tau_max_ms + 1, 50)
            if abs(loaded_motion(world, seed, forces, tau, unit) - target) < target / 2]


def span(runs: list[tuple], k: int) -> str:
    return f"{min(r[k] for r in runs):.3f}–{max(r[k] for r in runs):.3f}"


def report(fig: dict) -> list[str]:
    seed, thr, fell, back, ranks = fig["seed"], fig["thr"], fig["fell"], fig["back"], fig["ranks"]
    ms_runs, back_runs, ms_m, regressed = fig["ms_runs"], fig["back_runs"], fig["ms_m"], fig["regressed"]
    out = [f"seed {seed}:"]
    for n in WATCH:
        if n not in fell:
            out.append(f"  {n}: not knocked below f_thr")
        else:
            out.append(f"  {n}: below f_thr at {fell[n]:.2f} min, " +
                       (f"back at {back[n]:.2f} min" if n in back else "never back by 30 min"))
    if "MS" not in fell:
        return out
    out.append(f"  MS's fitness when the load came: {fig['before']:.3f}")
    rank = f"median rank {statistics.median(ranks):g} of the pool, first in {sum(r == 1 for r in ranks)}" \
        if ranks else "—"
    out.append(f"  while MS was below f_thr: {fig['steps']} steps, MS in the pool in {fig['in_pool']}, "
               f"{fig['in_pool_steps_back']} of them with ML and MA at f_thr ({rank}); selected {len(ms_runs)} times, "
               f"{len(back_runs)} of them with ML and MA at f_thr")
    if back_runs:
        out.append(f"  those {len(back_runs)} executions, {back_runs[0][0]:.2f}–{back_runs[-1][0]:.2f} min: "
                   f"MS scored "
                   f"{span(back_runs, 1)} (f_thr {thr['MS']:.2f}), with ML at {span(back_runs, 3)} and MA at "
                   f"{span(back_runs, 4)} (f_thr {thr['ML']:.2f}, {thr['MA']:.2f})")
    if ms_m:
        out.append(f"  MS's motivation while in the pool with its steps back: median "
                   f"{statistics.median(a for a, _ in ms_m):.0f}, the next skill's "
                   f"{statistics.median(b for _, b in ms_m):.0f}; during MS's executions ML regressed "
                   f"{regressed['ML']} times and MA {regressed['MA']}")
    if "MS" not in back:
        out.append("  after the load: " + ", ".join(f"{e} {t:.2f}" for t, e in fig["changes"]))
        for n, f in fig["f_end"].items():
            since = last_regression(fig, n)
            if since is None or n == "MS":  # MS has no learner
                continue
            runs = learning_after(fig, n, since)
            out.append(f"  {n}: regressed at {since:.2f} min, not learned again by 30 min (f {f:.3f}); its {len(runs)} "
                       f"learning executions since scored f {span(runs, 2)}, τ {min(r[3] for r in runs):,}–"
                       f"{max(r[3] for r in runs):,} ms, moving the robot {min(r[4] for r in runs):.0f}–"
                       f"{max(r[4] for r in runs):.0f} mm, {sum(r[5] for r in runs)} accepted")
            if n in fig["base_forces"]:
                ok = scoring_taus(fig["world"], seed, n, fig["base_forces"][n])
                out.append(f"  {n}: its base's forces then score f > 0 from rest under the load at τ " +
                           (f"{ok[0]:,}–{ok[-1]:,} ms" if ok else "nowhere in its range"))
    return out


def table_rows(label: str, fig: dict) -> list[str]:
    """docs/results.md's row of one seed whose square fell with its steps and they came back (``label``:
    its world). The executions counted are those below f_thr, so one that brought MS back is not."""
    runs, ms_m, reg = fig["back_runs"], fig["ms_m"], fig["regressed"]
    motivation = f"{statistics.median(a for a, _ in ms_m):.0f} · {statistics.median(b for _, b in ms_m):.0f}" \
        if ms_m else "—"
    return [label, str(fig["seed"]), f"{fig['back']['ML']:.2f}", f"{fig['back']['MA']:.2f}", f"{fig['before']:.3f}",
            f"{fig['in_pool_steps_back']} of {fig['steps']}", str(len(runs)), span(runs, 1) if runs else "—",
            motivation, f"{reg['ML']} · {reg['MA']}",
            f"{fig['back']['MS']:.2f}" if "MS" in fig["back"] else "never"]


#: The table's columns (docs/results.md, "Why the square stays down after the load").
TABLE_HEAD = ["world", "seed", "ML back (min)", "MA back (min)", "MS's f at the load",
              "steps MS was in the pool with ML and MA at f_thr, of its steps below f_thr",
              "MS executed then", "MS's f then", "motivation: MS · the next skill (median)",
              "ML · MA regressed in MS's executions", "MS back (min)"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="paper-robot", choices=sorted(PRESETS))
    ap.add_argument("--fit", metavar="FIT_JSON", help="a search's best world (its fit.json) instead of the preset")
    ap.add_argument("--seeds", default="3,7,10")
    ap.add_argument("--table", metavar="LABEL", help="print the seeds as docs/results.md's table rows instead")
    args = ap.parse_args()
    fields = json.loads(Path(args.fit).read_text())["world_fields"] if args.fit else PRESETS[args.preset]
    for seed in (int(s) for s in args.seeds.split(",")):
        fig = trace(WorldParams(**fields), seed)
        print("| " + " | ".join(table_rows(args.table, fig)) + " |" if args.table else "\n".join(report(fig)))


if __name__ == "__main__":
    main()
