"""Fit the world's imperfections to the physical timeline the paper reports (the "paper-robot" preset).

    python bench/calibrate_world.py search [--seeds 3] [--passes 2] [--start PRESET | --start-fit FIT_JSON] [--out DIR]
    python bench/calibrate_world.py measure [--preset paper-robot | --fit FIT_JSON] [--seeds 10] [--out DIR]
        [--assessment K=V] [--world K=V] [--sa K=V]
    python bench/calibrate_world.py check [--json docs/results/calibration/timeline-paper-robot.json]
    python bench/calibrate_world.py table [--folder docs/results/calibration]
    python bench/calibrate_world.py grid [--fit docs/results/calibration/fit.json]
    python bench/calibrate_world.py options JSON [JSON ...]
    python bench/calibrate_world.py seeds LABEL=JSON [LABEL=JSON ...]
    python bench/calibrate_world.py readings LABEL=JSON [LABEL=JSON ...]
    python bench/calibrate_world.py chance LABEL=JSON[,JSON ...] [LABEL=JSON[,JSON ...] ...]
    python bench/calibrate_world.py relearning LABEL=JSON[,JSON ...] [LABEL=JSON[,JSON ...] ...]
    python bench/calibrate_world.py profile [--fit FIT_JSON] [--first-seed 41] [--seeds 40] [--out DIR]
    python bench/calibrate_world.py lines [--fit FIT_JSON] [--profile PROFILE_JSON] [--line PARAMETER]
    python bench/calibrate_world.py config [--preset paper-robot] > robot.toml

(from the repository's root, with PYTHONPATH=.)

A bad argument, a JSON that cannot be read or is not of the kind a mode reads (a measured
timeline, a fit.json, a profile.json) is refused in one line naming it, exit status 2, before any
run and with nothing written.

The targets (TARGETS below) are the paper's own figures of its physical robot:
AMA at f_thr after about 1.8 min and about 50 interactions, the basic movements after about
4.5 min, all patterns within 15 min, about 9 min of relearning after the +380 g load, and the
square's cumulative error of about 7.5 mm. docs/paper-notes.md ("The calibration's targets")
says how each is read off a simulated run.

Segment W is read off a 30-minute adaptation run; a seed whose hit skill never comes back has
a W that never ended (segment_w's None, ranking above every W that did), and a median seed that
never relearns costs NEVER_RELEARNED_RESIDUAL. A seventh residual, ``load_stops``, is the share of seeds whose load stops the robot at the atomic
skills' learned forces (load_stops): Sec. V-B says the load only lengthens tau
(docs/paper-notes.md, "The calibration's reading of Sec. V-B").

``search`` is a coordinate descent from the "kind" world (WorldParams' defaults), a preset
(``--start``) or an earlier search's best (``--start-fit``) over a small grid of values per
parameter (SEARCH; the load's two speed-proportional parameters as one coordinate over their
product, JOINT), a few seeds per point, run on the process pool. Its loss is the sum of the
squared residuals (the targets' relative ones and load_stops). It prints every point it measured and
the best one with its residuals, and writes OUT/fit.json. ``measure`` gives the targets'
figures under a preset on more seeds (OUT/timeline-<preset>.json). ``check`` recomputes seed 1
of a measured JSON under the same preset and compares it figure for figure (the run is
deterministic, so they must agree exactly). ``table`` prints docs/results.md's side-by-side
table of the "kind" and "paper-robot" timelines from their JSON. ``measure --assessment K=V``
(repeatable) sets a robot-side ``[assessment]`` option on top of the built-in robot, and
``grid`` prints a search's joint coordinate (two of the load's parameters) as a table of loss,
median W and load_stops at its best point; ``measure --world K=V`` (repeatable) sets a world field
on top of the preset's or the fit's, ``measure --sa K=V`` a ``[learner.sa]`` key of the robot (SA's
proposal, which the paper leaves open: a method setting the fit never searches), and ``relearning`` prints pooled JSONs' W, its zeros, the
seeds never relearned and load_stops (docs/results.md, "A load that only slows the robot").
``options`` prints measured JSONs side by side, labelled
by their options (docs/results.md, "Relearning with the base re-assessment"). ``measure --fit FIT_JSON`` measures a search's best
world instead of the preset's values (an earlier fit's, on seeds it never saw), and ``seeds``
prints measured JSONs side by side, one labelled column each, with the targets outside +-30 %
(docs/results.md, "The timeline on seeds the fit never saw"). ``readings`` prints measured JSONs'
W under its two readings, every hit skill back at f_thr and the experience back at its level
(docs/paper-notes.md, "Two readings of W"), and ``chance`` pools measured JSONs' runs per label
and prints the share of sets of ten seeds drawn from them that meet each target's +-30 % and
every one at once (docs/results.md, "How likely ten seeds meet the band"). ``profile`` measures
every grid value of each parameter through a search's best point, the others held, on seeds the
search never saw (OUT/profile.json), and ``lines`` prints, per parameter, the value with the lowest
loss on the fit's seeds and on those, or one parameter's whole line (docs/results.md, "The fit's
lines on seeds it never saw"). ``config`` prints the built-in
robot's config under a preset, for ``tinydsm sweep --config`` and the other commands.

The fit never looks at the IM sweep or at the learners' ranking: it runs only the default IM
configuration with the config's learner (SA), so the sweep and the ranking stay out-of-sample
checks of the calibrated world.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import math
import os
import resource
import statistics
import sys
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor
from importlib import resources
from pathlib import Path
from typing import NoReturn

from tinydsm.cli.commands.adapt import analyse, experience_back, relearn_figure, segment_w, w_cell
from tinydsm.config.world import PRESETS, WorldParams
from tinydsm.config.experiment import Event, ExperimentConfig
from tinydsm.config.robot import load_robot, parse_robot
from tinydsm.model.params import RobotConfig
from tinydsm.model.fixed import q16_to_float

#: (key, paper value, how it is compared, where the paper says it). "point": the residual is
#: measured / paper - 1; "bound": the paper gives an upper bound, the residual is
#: max(0, measured / paper - 1).
TARGETS: tuple[tuple[str, float, str, str], ...] = (
    ("ama_min", 1.8, "point", "Sec. V-A, segment (C): AMA at f_thr 'after around 1.8 min'"),
    ("ama_interactions", 50.0, "point", "Sec. V-A, segment (C): 'only about ~50 interactions'"),
    ("basics_min", 4.5, "point", "Sec. V-A, summary: 'learned basic movements in only ~4.5 min'"),
    ("all_min", 15.0, "bound", "Abstract, Sec. V-A, Conclusion: 'to complex geometric patterns within 15 minutes'"),
    ("relearn_min", 9.0, "point", "Sec. V-B: '(W), which lasts for ~9 min'"),
    ("square_mm", 7.5, "point", "Sec. V-C: cumulative error over 8 movements 'averages ~7.5 mm over 10 runs'"),
)
#: Decimal places of each target's figure in the tables.
DIGITS = {"ama_min": 2, "ama_interactions": 0, "basics_min": 2, "all_min": 2, "relearn_min": 2, "square_mm": 1}
#: The search grid: the world's imperfections (motor gains, dead zone, friction, gearbox push,
#: camera noise, the load's effect on rolling and on cornering) and the turnaround per
#: interaction, each over values a millirobot can have; the first value is the "kind" world's.
#: Camera noise is one coordinate: position and heading noise scaled together, as in
#: bench/sweep_noise.py.
SEARCH: dict[str, tuple[float, ...]] = {
    "gain_right": (0.92, 0.88, 0.84, 0.80, 0.76),
    "dead_zone": (0.12, 0.14, 0.16, 0.20),
    "rolling_resistance": (0.0133, 0.017, 0.02, 0.03),
    "push_max_ms": (15.0, 20.0, 25.0, 30.0, 35.0, 45.0, 55.0, 65.0, 80.0),
    "camera_sigma": (0.3, 0.35, 0.4, 0.45, 0.5),
    # finer where the load's effect turns from a slowdown into a stop (docs/results.md, "Why
    # relearning after the load is a step")
    "payload_resistance": (1.0, 1.1, 1.2, 1.3, 1.35, 1.4, 1.45, 1.5, 1.6, 2.0, 2.5, 3.0),
    # the load's share of the passive wheels' cornering: 0 leaves the yaw damping alone, 1 makes it
    # grow with the total mass (its bound, docs/world.md)
    "payload_cornering": (0.0, 0.25, 0.5, 0.75, 1.0),
    # the load's speed-proportional rolling loss: 0 adds none, 1 its bound (docs/world.md)
    "payload_drag": (0.0, 0.25, 0.5, 0.75, 1.0),
    # the turnaround per interaction: the paper's 50 interactions in 1.8 min are 2.16 s each
    "overhead_ms": (1000.0, 1250.0, 1500.0, 1750.0, 2000.0, 2250.0, 2500.0),
}
#: Parameters searched as one coordinate over the product of their grids: the load's two
#: speed-proportional effects, on the turn (cornering) and on every wheel (drag), act only together,
#: under the payload, and trade against each other, so one at a time the descent stops between
#: them. (Fits before the drag existed searched payload_resistance jointly with payload_cornering;
#: each fit's JSON records its own.)
JOINT: tuple[tuple[str, ...], ...] = (("payload_cornering", "payload_drag"),)


def coordinates() -> list[tuple[str, ...]]:
    """The search's coordinates in SEARCH's order: each parameter alone, or its JOINT group."""
    out: list[tuple[str, ...]] = []
    for name in SEARCH:
        group = next((g for g in JOINT if name in g), (name,))
        if group not in out:
            out.append(group)
    return out
#: The adaptation experiment of Sec. V-B: +380 g at 6.5 min, run to 30 min, so that 23.5 minutes
#: after the load are seen (docs/paper-notes.md, "The calibration's reading of Sec. V-B").
LOAD_G, LOAD_AT_MIN, ADAPT_MINUTES = 380.0, 6.5, 30.0
#: The residual of a median W that never ends: more than the +1.61 of the longest W the run can
#: measure (23.5 min against 9), so that no point gains by a relearning that does not happen.
NEVER_RELEARNED_RESIDUAL = 2.0
DEV_MINUTES = 15.0
SQUARES = 10  #: Sec. V-C: ten squares after development


def world_fields(point: dict[str, float]) -> dict[str, float]:
    """A search point as WorldParams fields (the camera coordinate sets both noises)."""
    out = dict(point)
    if "camera_sigma" in out:
        s = out.pop("camera_sigma")
        out["camera_sigma_mm"] = s
        out["camera_sigma_deg"] = s
    return out


def config_text(preset: str, fields: dict[str, float] | None = None) -> str:
    """The built-in robot's config under ``preset``, with ``fields`` set on top of it: the one way
    to run any command under a preset (``--config``; docs/world.md, "Presets")."""
    from importlib import resources

    base = resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text()
    lines = [f'preset = "{preset}"'] + [f"{k} = {v!r}" for k, v in (fields or {}).items()]
    return base + "\n[world]\n" + "\n".join(lines) + "\n"


def robot_with(fields: dict[str, float], assessment: dict[str, int] | None = None,
               sa: dict[str, float] | None = None) -> RobotConfig:
    """The built-in robot in the world ``fields``, with the ``[assessment]`` options given and SA's
    ``[learner.sa]`` keys ``sa`` (read as a config file's, validated as one: a ConfigError)."""
    if sa:
        data = tomllib.loads(resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text())
        data.setdefault("learner", {}).setdefault("sa", {}).update(sa)
        base = parse_robot(data)
    else:
        base = load_robot(None)
    robot = dataclasses.replace(base, world=dataclasses.replace(base.world, **fields))
    if assessment:
        robot = dataclasses.replace(robot, assessment=dataclasses.replace(robot.assessment, **assessment))
    return robot


def _development(robot: RobotConfig, seed: int) -> dict:
    """AMA's time and interactions, the basics', completion, and the square's error, one seed."""
    from tinydsm.cli.commands.envelope_stats import completion_min
    from tinydsm.cli.commands.square import RecordingIO
    from tinydsm.experiments.development import Development

    dev = Development(robot, ExperimentConfig(minutes=DEV_MINUTES, seed=seed))
    names = [s.name for s in robot.skills]
    thr = {s.name: q16_to_float(s.f_threshold) for s in robot.skills}
    learned: dict[str, float | None] = {n: None for n in names}
    interactions, ama_interactions = 0, None
    t_min, exp = [], []
    for row in dev.rows():
        interactions += len(row["command"])
        t_min.append(row["t_ms"] / 60_000)
        exp.append(row["E"])
        for n, s in row["skills"].items():
            if learned[n] is None and s["f"] >= thr[n]:
                learned[n] = row["t_ms"] / 60_000
                if n == "AMA":
                    ama_interactions = interactions
    basics = [learned[n] for n in ("AML", "AMA", "ML", "MA")]
    squares = None
    agent, world = dev.agent, dev.world
    i = agent.kg.names.index("MS")
    if agent.slots[i] is not None:
        errs = []
        for _ in range(SQUARES):
            world.reset_if_near_wall()
            io = RecordingIO(world)
            agent.perform("MS", io)
            (x0, y0, _), (x1, y1, _) = io.path[0], io.path[-1]
            errs.append(math.hypot(x1 - x0, y1 - y0))
        squares = statistics.fmean(errs)
    return {"ama_min": learned["AMA"], "ama_interactions": ama_interactions,
            "basics_min": None if None in basics else max(basics),  # type: ignore[type-var]
            "all_min": completion_min(t_min, exp, len(names)), "square_mm": squares,
            "interactions": interactions}


def threshold_reach(target: float, f_thr: float) -> float:
    """The least motion of ML or MA that scores f_thr: its fitness is 1 - |o - t| / r with
    r = t / 2 (Sec. IV-C, tinydsm/configs/millirobot.toml), so f >= f_thr needs o >= t - (1 - f_thr) r."""
    return target - (1.0 - f_thr) * target / 2


def load_stops(reach: dict[str, float], target: dict[str, float], f_thr: float) -> bool:
    """Whether the load stops the robot at the atomic skills' learned forces: for ML ("mm") or MA
    ("deg"), the farthest motion at tau's ceiling under the load (``reach``; a skill not learned
    at the load is absent) is short of what scores f_thr, so no tau in its range compensates the
    load (Sec. V-B: the load "only affects the learned duration of the motor commands tau")."""
    return any(reach[k] < threshold_reach(target[k], f_thr) for k in reach)


def drive_from_rest(world: WorldParams, seed: int, forces: tuple[float, float], tau: float,
                    grams: float) -> tuple[float, float]:
    """``forces`` for ``tau`` ms, driven once from rest with ``grams`` of payload in a fresh world of
    ``seed``: the distance in mm and the signed turn in degrees, read in [-180, 180)."""
    from tinydsm.sim.world import World

    w = World(world, seed=seed)
    if grams:
        w.add_payload(grams)
    x0, y0, h0 = w.true_pose()
    w.drive(forces, (tau, tau), tau)
    x, y, h = w.true_pose()
    return math.hypot(x - x0, y - y0), (h - h0 + 180) % 360 - 180


def loaded_motion(world: WorldParams, seed: int, forces: tuple[float, float], tau: float, unit: str) -> float:
    """How far ``forces`` for ``tau`` ms carry the robot with the load on (drive_from_rest): the
    distance ("mm") or the turn's size ("deg", in [0, 180])."""
    mm, deg = drive_from_rest(world, seed, forces, tau, LOAD_G)
    return mm if unit == "mm" else abs(deg)


def load_reach(robot: RobotConfig, forces: dict[str, tuple[float, float]], seed: int) -> dict[str, float]:
    """AML's forces' distance ("mm") and AMA's forces' turn ("deg") under the load: the farthest
    over tau = ceiling / 2**k (k = 0..5, the ceiling ML's or MA's tau_max_ms), each driven once from
    rest with the load on, in a fresh world of ``seed`` (loaded_motion, as bench/relearn_step.py
    drives them).

    The ladder, not the ceiling alone, because a heading is read in [-180, 180): a turn past 272.25
    deg would read short of MA's 87.75. Doubling tau about doubles a turn, so the first rung past
    87.75 turns well below that, and a turn that reaches it at some tau is seen reaching it."""
    spec = {s.name: s for s in robot.skills}
    return {unit: max(loaded_motion(robot.world, seed, forces[base], spec[move].tau_max_ms / 2**k, unit)
                      for k in range(6))
            for base, move, unit in (("AML", "ML", "mm"), ("AMA", "MA", "deg")) if base in forces}


def _adaptation(robot: RobotConfig, seed: int) -> dict:
    """Segment (W): from the load until every skill it knocked below f_thr is back at it; and how far
    the atomic skills' forces, as learned when the load came, still move the loaded robot."""
    from types import SimpleNamespace

    from tinydsm.experiments.development import Development

    load_ms = round(LOAD_AT_MIN * 60_000)
    event = Event(at_ms=load_ms, kind="payload", grams=LOAD_G)
    dev = Development(robot, ExperimentConfig(minutes=ADAPT_MINUTES, seed=seed, events=(event,)))
    names = [s.name for s in robot.skills]
    thr = {s.name: q16_to_float(s.f_threshold) for s in robot.skills}
    t_min, exp, fit, mot = [], [], {n: [] for n in names}, {n: [] for n in names}
    forces: dict[str, tuple[float, float]] = {}
    for row in dev.rows():
        t_min.append(row["t_ms"] / 60_000)
        exp.append(row["E"])
        for n in names:
            s = row["skills"].get(n)
            fit[n].append(s["f"] if s else math.nan)
            mot[n].append(s["m"] if s else math.nan)
        if row["t_ms"] < load_ms:  # the forces learned by the load: an atomic skill at f_thr
            forces = {}
            for base in ("AML", "AMA"):
                slot = dev.agent.slots[names.index(base)]
                if slot is not None and row["skills"][base]["f"] >= thr[base]:
                    f1, f2 = slot.params()[:2]
                    forces[base] = (q16_to_float(f1), q16_to_float(f2))
    rec = SimpleNamespace(t_min=t_min, fitness=fit, motivation=mot)
    per = analyse(rec, LOAD_AT_MIN, thr)  # type: ignore[arg-type]
    hit = [a["relearn_min"] for a in per.values() if a["fell_below_threshold"]]
    reach = load_reach(robot, forces, seed)
    spec = {s.name: s for s in robot.skills}
    target = {"mm": q16_to_float(spec["ML"].distance), "deg": q16_to_float(spec["MA"].angle)}
    return {"relearn_min": segment_w(hit), "affected": len(hit),
            "relearn_e_min": experience_back(t_min, exp, LOAD_AT_MIN),
            "never_relearned": sum(r is None for r in hit), "load_reach": reach,
            "load_stops": load_stops(reach, target, thr["ML"])}


def measure_seed(fields: tuple[tuple[str, float], ...], seed: int,
                 assessment: tuple[tuple[str, int], ...] = (), sa: tuple[tuple[str, float], ...] = ()) -> dict:
    """Every target's figure of one seed under the world ``fields``, the ``[assessment]``
    options and SA's ``[learner.sa]`` keys (for the process pool)."""
    robot = robot_with(dict(fields), dict(assessment), dict(sa))
    return {"seed": seed, **_development(robot, seed), **_adaptation(robot, seed)}


def aggregate(runs: list[dict]) -> dict:
    """The targets' figures over seeds: the median seed's, each paper figure being one physical
    robot's run (docs/paper-notes.md). A time never reached counts as the run's end (15 min;
    AMA's interactions: all of the run's), so the median is censored, never optimistic; a
    square is measured only where MS was discovered. Means and ranges are kept beside it."""
    out: dict = {}
    for key, _, _, _ in TARGETS:
        vals = [r[key] for r in runs]
        out[key + "_reached"] = sum(v is not None for v in vals)
        if key == "relearn_min":  # a run whose relearning never ended ranks last (relearn_figure)
            out[key], out[key + "_mean"], out[key + "_range"] = relearn_figure(vals)
            continue
        if key in ("ama_min", "basics_min", "all_min"):
            vals = [DEV_MINUTES if v is None else v for v in vals]
        elif key == "ama_interactions":
            vals = [r["interactions"] if v is None else v for v, r in zip(vals, runs)]
        else:
            vals = [v for v in vals if v is not None]
        out[key] = statistics.median(vals) if vals else None
        out[key + "_mean"] = statistics.fmean(vals) if vals else None
        out[key + "_range"] = [min(vals), max(vals)] if vals else None
    out["complete_by_15"] = out.pop("all_min_reached") / len(runs)
    out["never_relearned"] = sum(r["never_relearned"] for r in runs)
    out["load_stops"] = sum(r["load_stops"] for r in runs) / len(runs)
    return out


def residuals(fig: dict) -> dict[str, float]:
    res = {}
    for key, paper, kind, _ in TARGETS:
        v = fig[key]
        if v is None:  # never reached within the run: as far off as doubling it; W: NEVER_RELEARNED_RESIDUAL
            res[key] = NEVER_RELEARNED_RESIDUAL if key == "relearn_min" else 1.0
            continue
        r = v / paper - 1
        res[key] = max(0.0, r) if kind == "bound" else r
    # a seed that did not complete by 15 min misses the bound, whatever the mean says
    res["all_min"] = max(res["all_min"], 1.0 - fig["complete_by_15"])
    # the text's constraint: the share of seeds whose load stops the robot (paper: none)
    res["load_stops"] = fig["load_stops"]
    return res


def loss(res: dict[str, float]) -> float:
    return sum(r * r for r in res.values())


def measure_point(pool: ProcessPoolExecutor, points: list[dict[str, float]], seeds: list[int]) -> list[dict]:
    """Each point's aggregate figures, residuals and loss; every (point, seed) run in the pool."""
    jobs = [(p, s) for p in points for s in seeds]
    futures = [pool.submit(measure_seed, tuple(sorted(world_fields(p).items())), s) for p, s in jobs]
    runs = [f.result() for f in futures]
    out = []
    for k, p in enumerate(points):
        mine = runs[k * len(seeds):(k + 1) * len(seeds)]
        fig = aggregate(mine)
        res = residuals(fig)
        out.append({"point": p, "figures": fig, "residuals": res, "loss": loss(res), "runs": mine})
    return out


def point_key(point: dict[str, float]) -> tuple:
    """A search point as a dict key: its (parameter, value) pairs in name order."""
    return tuple(sorted(point.items()))


def by_point(points: list[dict]) -> dict[tuple, dict]:
    """A search's (or a profile's) measured points by their point_key."""
    return {point_key(p["point"]): p for p in points}


def points_cost(t0: float, c0: float, log: list[dict], seeds: list[int], workers: int) -> dict:
    """What measuring ``log``'s points on ``seeds`` cost since wall time t0 and CPU time c0."""
    return {"wall_s": time.time() - t0, "cpu_s": cpu_s() - c0, "points": len(log), "runs": len(log) * len(seeds),
            "workers": workers}


def cost_line(cost: dict, seeds: list[int]) -> str:
    return f"cost: {cost['points']} points x {len(seeds)} seeds, {cost['cpu_s']:.0f} CPU-s, {cost['wall_s']:.0f} s wall"


def recorded(log: list[dict]) -> list[dict]:
    """Measured points as a fit's or a profile's JSON keeps them: without their runs."""
    return [{k: m[k] for k in ("point", "figures", "residuals", "loss")} for m in log]


def cpu_s() -> float:
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def fmt(v: float | None, nd: int = 2) -> str:
    return "—" if v is None else f"{v:.{nd}f}"


def figure_cell(fig: dict, key: str) -> str:
    """A target's median in a table; a relearning whose median seed never ended is "never"."""
    if key == "relearn_min" and fig[key] is None:
        return "never"
    return fmt(fig[key], DIGITS[key])


#: The constraint's row in the tables (docs/paper-notes.md, "The calibration's reading of Sec. V-B").
STOPS_ROW = ("load_stops", "0", "Sec. V-B: the load 'only affects the learned duration of the motor commands τ'")


def fit_table(fig: dict, res: dict[str, float]) -> str:
    from tinydsm.cli.commands.common import markdown_table

    rows = []
    for key, paper, kind, where in TARGETS:
        shown = figure_cell(fig, key)
        if key == "all_min":
            shown += f" (complete by 15 min: {fig['complete_by_15']:.1f})"
        rows.append([key, ("≤ " if kind == "bound" else "") + f"{paper:g}", shown, f"{res[key]:+.2f}", where])
    rows.append([STOPS_ROW[0], STOPS_ROW[1], f"{fig['load_stops']:.1f}", f"{res['load_stops']:+.2f}", STOPS_ROW[2]])
    return markdown_table(["target", "paper", "measured", "residual", "source"], rows)


def side_by_side(kind: dict, paper: dict) -> str:
    """docs/results.md's table: the median figure and residual of each world, per target."""
    from tinydsm.cli.commands.common import markdown_table

    rows = []
    for key, value, how, where in TARGETS:
        cells = [key, ("≤ " if how == "bound" else "") + f"{value:g}"]
        for d in (kind, paper):
            cells += [figure_cell(d["figures"], key), f"{d['residuals'][key]:+.2f}"]
        rows.append(cells + [where])
    rows.append([STOPS_ROW[0], STOPS_ROW[1]] + [c for d in (kind, paper) for c in (
        f"{d['figures']['load_stops']:.1f}", f"{d['residuals']['load_stops']:+.2f}")] + [STOPS_ROW[2]])
    rows.append(["complete by 15 min", "all", f"{kind['figures']['complete_by_15']:.1f}", "",
                 f"{paper['figures']['complete_by_15']:.1f}", "", "the share of seeds with E_t = 5 by then"])
    return markdown_table(["target", "paper", "kind", "residual", "paper-robot", "residual", "source"], rows)


def parse_option(text: str) -> tuple[str, int]:
    """``K=V``: an integer ``[assessment]`` option; the key must be one of AssessmentConfig's."""
    from tinydsm.model.assessment import AssessmentConfig

    key, _, value = text.partition("=")
    if key not in {f.name for f in dataclasses.fields(AssessmentConfig)} or not value.isdigit():
        refuse(f"--assessment {text!r}", "must be KEY=INTEGER, KEY one of AssessmentConfig's fields")
    return key, int(value)


def parse_world(text: str) -> tuple[str, float]:
    """``K=V``: a ``[world]`` field set on top of the measured world; the key must be one of
    WorldParams' and the value a number."""
    key, _, value = text.partition("=")
    if key not in {f.name for f in dataclasses.fields(WorldParams)}:
        refuse(f"--world {text!r}", "must be KEY=NUMBER, KEY one of WorldParams' fields")
    try:
        number = float(value)
    except ValueError:
        refuse(f"--world {text!r}", "must be KEY=NUMBER, KEY one of WorldParams' fields")
    try:
        WorldParams(**{key: number})
    except ValueError as e:
        refuse(f"--world {text!r}", str(e))
    return key, number


def parse_sa(text: str) -> tuple[str, float]:
    """``K=V``: a ``[learner.sa]`` key set on the built-in robot; refused as its config would be."""
    from tinydsm.model.errors import ConfigError
    from tinydsm.model.params import SaParams

    key, _, value = text.partition("=")
    try:
        number = float(value)
    except ValueError:
        number = math.nan
    if key not in {f.name for f in dataclasses.fields(SaParams)} or not math.isfinite(number):
        refuse(f"--sa {text!r}", "must be KEY=NUMBER, KEY one of SaParams' fields")
    try:
        robot_with({}, sa={key: number})
    except ConfigError as e:
        refuse(f"--sa {text!r}", str(e))
    return key, number


def option_label(data: dict) -> str:
    """A measured JSON's column: its preset, its [assessment] options ("off": the paper's) and its
    [learner.sa] keys (none: the built-in robot's)."""
    opts = data.get("assessment") or {}
    sa = "".join(f", learner.sa.{k} = {v:g}" for k, v in sorted((data.get("sa") or {}).items()))
    return data["preset"] + ", " + (", ".join(f"{k} = {v}" for k, v in sorted(opts.items())) or "options off") + sa


def option_table(datas: list[dict]) -> str:
    """docs/results.md's timeline with the [assessment] options: median figure and residual per
    JSON, then completion, the skills the load knocked below f_thr and those never relearned."""
    from tinydsm.cli.commands.common import markdown_table

    rows = []
    for key, value, how, _ in TARGETS:
        cells = [key, ("≤ " if how == "bound" else "") + f"{value:g}"]
        for d in datas:
            cells += [figure_cell(d["figures"], key), f"{d['residuals'][key]:+.2f}"]
        rows.append(cells)
    rows.append([STOPS_ROW[0], STOPS_ROW[1]] + [c for d in datas for c in (
        f"{d['figures']['load_stops']:.1f}", f"{d['residuals']['load_stops']:+.2f}")])
    hit = lambda d: [r for r in d["runs"] if r["affected"]]  # noqa: E731
    extra = (("complete by 15 min", lambda d: f"{d['figures']['complete_by_15']:.1f}"),
             ("skills the load knocked below f_thr / never relearned",
              lambda d: f"{sum(r['affected'] for r in d['runs'])} / {d['figures']['never_relearned']}"),
             ("seeds hit / all hit skills relearned by 30 min",
              lambda d: f"{len(hit(d))} / {sum(r['never_relearned'] == 0 for r in hit(d))}"))
    for name, cell in extra:
        rows.append([name, ""] + [c for d in datas for c in (cell(d), "")])
    head = ["target", "paper"] + [h for d in datas for h in (option_label(d), "residual")]
    return markdown_table(head, rows)


def options(args: argparse.Namespace) -> int:
    print(option_table([read_measured(j) for j in args.json]))
    return 0


#: The band acceptance 3 of the calibration asks of every target's residual.
BAND = 0.30


def within_band(res: dict[str, float]) -> list[str]:
    """The targets whose residual lies outside +-BAND (load_stops, a share and no target, apart)."""
    return [key for key, *_ in TARGETS if abs(res[key]) > BAND]


def seeds_table(columns: list[tuple[str, dict]]) -> str:
    """docs/results.md's residuals by set of seeds: per labelled JSON the median figure and residual
    of each target, load_stops, completion, and which targets miss +-BAND."""
    from tinydsm.cli.commands.common import markdown_table

    rows = []
    for key, value, how, _ in TARGETS:
        cells = [key, ("≤ " if how == "bound" else "") + f"{value:g}"]
        for _, d in columns:
            cells += [figure_cell(d["figures"], key), f"{d['residuals'][key]:+.2f}"]
        rows.append(cells)
    rows.append([STOPS_ROW[0], STOPS_ROW[1]] + [c for _, d in columns for c in (
        f"{d['figures']['load_stops']:.1f}", f"{d['residuals']['load_stops']:+.2f}")])
    rows.append(["complete by 15 min", ""] + [c for _, d in columns for c in (
        f"{d['figures']['complete_by_15']:.1f}", "")])
    rows.append([f"targets outside ±{BAND:.0%}", ""] + [c for _, d in columns for c in (
        ", ".join(within_band(d["residuals"])) or "none", "")])
    head = ["target", "paper"]
    for label, d in columns:
        head += [f"{label}, seeds {d['seeds'][0]}–{d['seeds'][-1]}", "residual"]
    return markdown_table(head, rows)


def readings_table(columns: list[tuple[str, dict]]) -> str:
    """docs/results.md's two readings of W side by side, per labelled JSON: the median W until every
    skill hit is back at f_thr (the calibration's, segment_w) and until the experience E_t is back
    at its level before the load (experience_back), and the seeds where the two differ."""
    from tinydsm.cli.commands.common import markdown_table

    rows = []
    for label, d in columns:
        skill = [r["relearn_min"] for r in d["runs"]]
        exp = [r["relearn_e_min"] for r in d["runs"]]
        rows.append([f"{label}, seeds {d['seeds'][0]}–{d['seeds'][-1]}", w_cell(skill), w_cell(exp),
                     str(sum(a != b for a, b in zip(skill, exp)))])
    return markdown_table(["seeds", "W: every skill hit back at f_thr", "W: E_t back at its level",
                           "seeds that differ"], rows)


def relearning_table(columns: list[tuple[str, list[dict]]]) -> str:
    """docs/results.md's relearning per labelled pool of runs: the median seed's W (the
    calibration's reading), the range of the Ws that ended, how many seeds the load hit nothing
    in (W = 0) and never relearned, and load_stops."""
    from tinydsm.cli.commands.common import markdown_table

    rows = []
    for label, runs in columns:
        ws = [r["relearn_min"] for r in runs]
        seeds = sorted(r["seed"] for r in runs)
        med, _, span = relearn_figure(ws)
        rows.append([f"{label}, seeds {seeds[0]}–{seeds[-1]}", "never" if med is None else f"{med:.2f}",
                     "—" if span is None else f"{span[0]:.2f}–{span[1]:.2f}", str(sum(w == 0 for w in ws)),
                     str(sum(w is None for w in ws)), f"{sum(r['load_stops'] for r in runs) / len(ws):.2f}"])
    return markdown_table(["world", "median W", "W of the seeds that ended", "seeds at W = 0", "never relearned",
                           "load_stops"], rows)


def pools(items: list[str]) -> list[tuple[str, list[dict]]]:
    """``LABEL=JSON[,JSON...]`` arguments as (label, the runs of its JSONs pooled)."""
    return [(label, [r for p in paths.split(",") for r in read_measured(p)["runs"]])
            for label, paths in map(split_label, items)]


def relearning(args: argparse.Namespace) -> int:
    print(relearning_table(pools(args.column)))
    return 0


def refuse(what: str, why: str) -> NoReturn:
    """Bad input: one line naming it, exit status 2."""
    print(f"{what}: {why}", file=sys.stderr)
    raise SystemExit(2)


def check_out_folder(path: str) -> None:
    """--out checked before any run (as tinydsm's commands check theirs): a folder, or one that
    can be made; refused in one line, not after the runs."""
    from tinydsm.cli.commands.common import check_out
    from tinydsm.model.errors import TinyDsmError

    try:
        check_out(path)
    except TinyDsmError as e:
        print(e, file=sys.stderr)
        raise SystemExit(2) from None


def split_label(item: str) -> tuple[str, str]:
    """A ``LABEL=JSON`` argument as (label, path)."""
    label, sep, path = item.rpartition("=")
    if not sep or not label or not path:
        refuse(f"column {item!r}", "must be LABEL=JSON")
    return label, path


#: What the commands read of each JSON the calibration writes: ``measure``'s timeline (and each of
#: its runs, measure_seed's figures of one seed), ``search``'s fit and ``profile``'s lines.
MEASURED_KEYS = ("preset", "world_fields", "seeds", "figures", "residuals")
RUN_KEYS = ("seed", "interactions", *(key for key, *_ in TARGETS), "affected", "never_relearned", "load_stops")
FIT_KEYS = ("seeds", "search", "best", "world_fields", "points")
PROFILE_KEYS = ("seeds", "best", "points")


def read_json(path: str, what: str, keys: tuple[str, ...]) -> dict:
    """The JSON object at ``path`` that holds ``keys``; refused in one line (exit 2) when it cannot
    be read, is no JSON object, or lacks one of them: ``what`` names the kind of JSON expected."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError) as e:
        refuse(path, f"cannot be read as {what} ({e})")
    if not isinstance(data, dict):
        refuse(path, f"holds no JSON object: not {what}")
    require(path, data, keys, what)
    return data


def require(path: str, data: dict, keys: tuple[str, ...], what: str) -> None:
    """Refuse ``data`` read from ``path``, in one line, if it lacks one of ``keys``."""
    missing = [k for k in keys if k not in data]
    if missing:
        refuse(path, f"has no {missing[0]}: not {what}")


def read_measured(path: str) -> dict:
    """A JSON that ``measure`` wrote: its figures, and runs that hold every figure of a seed."""
    what = "a measured JSON (one `measure` wrote)"
    data = read_json(path, what, ())
    runs = data.get("runs")
    if not isinstance(runs, list) or not runs:
        refuse(path, f"has no runs: not {what}")
    require(path, data, MEASURED_KEYS, what)
    for i, run in enumerate(runs):
        missing = [k for k in RUN_KEYS if k not in run] if isinstance(run, dict) else ["figures"]
        if missing:
            refuse(path, f"runs[{i}] has no {missing[0]}: not {what}")
    if not isinstance(data["seeds"], list) or len(data["seeds"]) != len(runs):
        refuse(path, f"seeds does not list its {len(runs)} runs' seeds: not {what}")
    return data


def read_fit(path: str) -> dict:
    """A fit.json that ``search`` wrote."""
    return read_json(path, "a fit.json that `search` wrote", FIT_KEYS)


def fit_world(path: str) -> dict[str, float]:
    """A fit.json's best world, refused in one line when WorldParams refuses one of its fields."""
    fields = read_fit(path)["world_fields"]
    try:
        WorldParams(**fields)
    except (TypeError, ValueError) as e:
        refuse(path, f"world_fields: {e}")
    return fields


def labelled(items: list[str]) -> list[tuple[str, dict]]:
    """``LABEL=JSON`` arguments as (label, the JSON's data)."""
    return [(label, read_measured(path)) for label, path in map(split_label, items)]


def seed_sets(args: argparse.Namespace) -> int:
    print(seeds_table(labelled(args.column)))
    return 0


#: How many sets of ten seeds ``chance`` draws, and from which generator seed (fixed: the same
#: runs give the same shares).
DRAWS, DRAW_SEED = 2000, 1


def chance(runs: list[dict], size: int = 10) -> dict[str, float]:
    """The share of ``size``-seed sets drawn from ``runs`` (without replacement, DRAWS of them) on
    which each target's median lies within +-BAND, and on which every one does ("all"): how likely
    one set of ten seeds meets the band, given the seeds' scatter."""
    import numpy as np

    rng = np.random.default_rng(DRAW_SEED)
    hits = {key: 0 for key, *_ in TARGETS} | {"all": 0}
    for _ in range(DRAWS):
        pick = [runs[i] for i in rng.choice(len(runs), size, replace=False)]
        out = within_band(residuals(aggregate(pick)))
        for key, *_ in TARGETS:
            hits[key] += key not in out
        hits["all"] += not out
    return {k: v / DRAWS for k, v in hits.items()}


def chance_table(columns: list[tuple[str, list[dict]]]) -> str:
    """docs/results.md's chance of a set of ten seeds meeting each target, per labelled pool of runs,
    and the loss of the pool's median figures."""
    from tinydsm.cli.commands.common import markdown_table

    shares = [(label, runs, chance(runs)) for label, runs in columns]
    keys = [key for key, *_ in TARGETS] + ["all"]
    rows = [[key if key != "all" else "every target"] + [f"{c[key]:.2f}" for _, _, c in shares] for key in keys]
    rows.append(["loss over all its seeds"] + [f"{loss(residuals(aggregate(runs))):.3f}" for _, runs, _ in shares])
    return markdown_table(["target"] + [f"{label} ({len(runs)} seeds)" for label, runs, _ in shares], rows)


def pooled(args: argparse.Namespace) -> int:
    """``chance LABEL=JSON[,JSON...] ...``: the runs of each label's JSONs pooled."""
    columns = pools(args.column)
    for label, runs in columns:
        if len(runs) < 10:
            refuse(f"column {label!r}", f"has {len(runs)} run(s); a set of ten seeds needs at least 10")
    print(chance_table(columns))
    return 0


def readings(args: argparse.Namespace) -> int:
    columns = labelled(args.column)
    for item, (_, d) in zip(args.column, columns):
        if any("relearn_e_min" not in r for r in d["runs"]):
            refuse(item, "has no experience reading of W (relearn_e_min): measured before it was recorded")
    print(readings_table(columns))
    return 0


def search(args: argparse.Namespace) -> int:
    check_out_folder(args.out)
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    t0, c0 = time.time(), cpu_s()
    best = {k: v[0] for k, v in SEARCH.items()}  # the "kind" world
    start = fit_world(args.start_fit) if args.start_fit else PRESETS[args.start]
    for k in best:  # or a preset's values (its camera noise is its mm field)
        best[k] = start.get("camera_sigma_mm" if k == "camera_sigma" else k, best[k])
    seen: dict[tuple, dict] = {}
    log = []
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        def evaluate(points: list[dict[str, float]]) -> list[dict]:
            new = [p for p in points if point_key(p) not in seen]
            for m in measure_point(pool, new, seeds) if new else []:
                seen[point_key(m["point"])] = m
                log.append(m)
                print(f"  loss {m['loss']:.3f}  " + " ".join(f"{k}={v:g}" for k, v in m["point"].items()
                                                          if v != SEARCH[k][0]) or "  (kind)", flush=True)
            return [seen[point_key(p)] for p in points]

        current = evaluate([best])[0]
        for n in range(args.passes):
            moved = False
            for group in coordinates():
                cands = [{**best, **dict(zip(group, vs))} for vs in itertools.product(*(SEARCH[g] for g in group))]
                scored = evaluate(cands)
                top = min(scored, key=lambda m: m["loss"])
                if top["loss"] < current["loss"]:
                    moved = moved or any(top["point"][g] != best[g] for g in group)
                    best, current = dict(top["point"]), top
            print(f"pass {n + 1}: loss {current['loss']:.3f}", flush=True)
            if not moved:
                break
    cost = points_cost(t0, c0, log, seeds, args.workers)
    fields = {k: v for k, v in world_fields(best).items()}
    print(fit_table(current["figures"], current["residuals"]))
    print(f"best world: {json.dumps(fields)}")
    print(cost_line(cost, seeds))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "fit.json").write_text(json.dumps({
        "seeds": seeds, "start": args.start_fit or args.start, "passes": args.passes, "targets": [list(t) for t in TARGETS], "search": SEARCH, "joint": JOINT, "best": best,
        "world_fields": fields, "figures": current["figures"], "residuals": current["residuals"],
        "loss": current["loss"], "cost": cost,
        "points": recorded(log)}, indent=2) + "\n")
    print(f"wrote {out / 'fit.json'}")
    return 0


def profile_points(fit: dict) -> list[dict[str, float]]:
    """Every grid value of each coordinate through a search's best point, the others held at
    their best: a joint coordinate's members one at a time (the lines through the best point,
    not the product grid). The best point itself once, first."""
    best = fit["best"]
    points = [dict(best)]
    for name in fit["search"]:
        for v in fit["search"][name]:
            p = {**best, name: v}
            if p not in points:
                points.append(p)
    return points


def profile(args: argparse.Namespace) -> int:
    check_out_folder(args.out)
    fit = read_fit(args.fit)
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    if set(seeds) & set(fit["seeds"]):
        refuse(f"--first-seed {args.first_seed} --seeds {args.seeds}",
               f"overlaps the seeds {fit['seeds'][0]}-{fit['seeds'][-1]} the fit saw")
    points = profile_points(fit)
    t0, c0 = time.time(), cpu_s()
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        log = measure_point(pool, points, seeds)
    cost = points_cost(t0, c0, log, seeds, args.workers)
    data = {"fit": args.fit, "fit_seeds": fit["seeds"], "seeds": seeds, "best": fit["best"],
            "search": fit["search"], "cost": cost,
            "points": recorded(log)}
    print(lines_table(fit, data))
    print(cost_line(cost, seeds))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "profile.json").write_text(json.dumps(data, indent=2) + "\n")
    print(f"wrote {out / 'profile.json'}")
    return 0


def lines_table(fit: dict, prof: dict) -> str:
    """docs/results.md's lines through the fit's best point, on the fit's seeds and on seeds it
    never saw: per coordinate the grid, the value with the lowest loss on each set of seeds (with
    that loss), and the held-out loss at the fit's own value."""
    from tinydsm.cli.commands.common import markdown_table

    inside, outside = by_point(fit["points"]), by_point(prof["points"])
    best = fit["best"]
    held = outside[point_key(best)]["loss"]
    rows = []
    for name, grid in fit["search"].items():
        line = [{**best, name: v} for v in grid]
        cells = [name, " / ".join(f"{v:g}" for v in grid), f"{best[name]:g}"]
        for seen in (inside, outside):
            scored = [(seen[point_key(p)]["loss"], p[name]) for p in line if point_key(p) in seen]
            low, at = min(scored)
            cells.append(f"{at:g} ({low:.3f})")
        rows.append(cells + [f"{held:.3f}"])
    f, g = fit["seeds"], prof["seeds"]
    return markdown_table(["parameter", "grid", "fit", f"lowest loss, seeds {f[0]}–{f[-1]}",
                           f"lowest loss, seeds {g[0]}–{g[-1]}", f"the fit's loss, seeds {g[0]}–{g[-1]}"], rows)


def line_table(fit: dict, prof: dict, name: str) -> str:
    """docs/results.md's line of one parameter through the fit's best point: its loss on the fit's
    seeds and on the held-out ones, and the held-out median W and load_stops."""
    inside, outside = by_point(fit["points"]), by_point(prof["points"])
    grid = fit["search"][name]
    line = [{**fit["best"], name: v} for v in grid]
    key = point_key
    f, g = fit["seeds"], prof["seeds"]
    held = f"seeds {g[0]}–{g[-1]}"
    rows = [(f"loss, seeds {f[0]}–{f[-1]}", lambda p: f"{inside[key(p)]['loss']:.3f}"),
            (f"loss, {held}", lambda p: f"{outside[key(p)]['loss']:.3f}"),
            (f"relearn_min (median seed), {held}", lambda p: figure_cell(outside[key(p)]["figures"], "relearn_min")),
            (f"load_stops, {held}", lambda p: f"{outside[key(p)]['figures']['load_stops']:.2f}")]
    out = [f"| {name} | " + " | ".join(f"{v:g}" for v in grid) + " |", "|---|" + "---|" * len(grid)]
    out += [f"| {label} | " + " | ".join(cell(p) for p in line) + " |" for label, cell in rows]
    return "\n".join(out)


def lines(args: argparse.Namespace) -> int:
    fit, prof = read_fit(args.fit), read_json(args.profile, "a profile.json that `profile` wrote", PROFILE_KEYS)
    if prof["best"] != fit["best"]:  # its lines run through another fit's best point
        refuse(args.profile, f"was measured through the best point of {prof.get('fit', 'another fit')}, "
                             f"not of {args.fit}")
    if args.line and args.line not in fit["search"]:  # an older fit searched fewer parameters
        refuse(f"--line {args.line}", f"is not a parameter {args.fit} searched ({', '.join(fit['search'])})")
    print(line_table(fit, prof, args.line) if args.line else lines_table(fit, prof))
    return 0


def measure(args: argparse.Namespace) -> int:
    check_out_folder(args.out)
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    fields = fit_world(args.fit) if args.fit else PRESETS[args.preset]
    world = dict(parse_world(w) for w in args.world)
    fields = {**fields, **world}
    try:  # each --world field alone may be fine, and the world they make with the others not
        WorldParams(**world_fields(fields))
    except ValueError as e:
        refuse(" ".join(f"--world {k}={v:g}" for k, v in world.items()) or "the measured world", str(e))
    options = dict(parse_option(o) for o in args.assessment)
    sa = dict(parse_sa(o) for o in args.sa)
    t0, c0 = time.time(), cpu_s()
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        futures = [pool.submit(measure_seed, tuple(sorted(fields.items())), s, tuple(sorted(options.items())),
                               tuple(sorted(sa.items())))
                   for s in seeds]
        runs = [f.result() for f in futures]
    fig = aggregate(runs)
    res = residuals(fig)
    print(fit_table(fig, res))
    print(f"cost: {len(seeds)} seeds, {cpu_s() - c0:.0f} CPU-s, {time.time() - t0:.0f} s wall")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"timeline-{args.preset}.json"
    path.write_text(json.dumps({"preset": args.preset, **({"fit": args.fit} if args.fit else {}),
                                **({"world": world} if world else {}),
                                "world_fields": fields, "assessment": options, **({"sa": sa} if sa else {}),
                                "seeds": seeds,
                                "targets": [list(t) for t in TARGETS], "figures": fig, "residuals": res,
                                "runs": runs}, indent=2) + "\n")
    print(f"wrote {path}")
    return 0


def check(args: argparse.Namespace) -> int:
    data = read_measured(args.json)
    if data["preset"] not in PRESETS:
        refuse(args.json, f"preset {data['preset']!r} is none of {', '.join(map(repr, PRESETS))}")
    if "fit" not in data and data["world_fields"] != {**PRESETS[data["preset"]], **data.get("world", {})}:
        print(f"{args.json}: measured with other values than PRESETS[{data['preset']!r}]", file=sys.stderr)
        return 1
    run = data["runs"][0]
    again = measure_seed(tuple(sorted(data["world_fields"].items())), run["seed"],
                         tuple(sorted(data.get("assessment", {}).items())), tuple(sorted(data.get("sa", {}).items())))
    bad = [k for k in run if run[k] != again[k]]
    for k in bad:
        print(f"seed {run['seed']} {k}: recorded {run[k]!r}, measured {again[k]!r}", file=sys.stderr)
    print(f"{args.json}: seed {run['seed']} {'differs' if bad else 'agrees'} ({len(run)} figures)")
    return 1 if bad else 0


def config(args: argparse.Namespace) -> int:
    sys.stdout.write(config_text(args.preset))
    return 0


def joint_table(fit: dict) -> str:
    """docs/results.md's table of a search's joint coordinate (JOINT's first group) at its best point:
    each cell the point's loss, its median W ("never" when the median seed never relearns) and the
    share of seeds whose load stops the robot."""
    rows_of, cols_of = fit["joint"][0]
    seen = by_point(fit["points"])
    cols = fit["search"][cols_of]
    lines = [f"| {rows_of} ↓, {cols_of} → | " + " | ".join(f"{c:g}" for c in cols) + " |",
             "|---|" + "---|" * len(cols)]
    for r in fit["search"][rows_of]:
        cells = []
        for c in cols:
            p = seen[point_key({**fit["best"], rows_of: r, cols_of: c})]
            w = p["figures"]["relearn_min"]
            cells.append(f"{p['loss']:.3f} · {'never' if w is None else f'{w:.2f}'} · {p['figures']['load_stops']:.2f}")
        lines.append(f"| {r:g} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def grid(args: argparse.Namespace) -> int:
    fit = read_json(args.fit, "a fit.json that `search` wrote with a joint coordinate", (*FIT_KEYS, "joint"))
    print(joint_table(fit))
    return 0


def table(args: argparse.Namespace) -> int:
    folder = Path(args.folder)
    kind, paper = (read_measured(str(folder / f"timeline-{p}.json")) for p in ("kind", "paper-robot"))
    print(side_by_side(kind, paper))
    return 0


class OneLineParser(argparse.ArgumentParser):
    """argparse that refuses a bad argument in one line, exit status 2, as refuse() does."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def count(text: str) -> int:
    """A positive integer argument (seeds, workers, passes)."""
    if not text.strip().isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive integer")
    return int(text)


def first_seed(text: str) -> int:
    """A seed: an integer, 0 or more."""
    if not text.strip().isdigit():
        raise argparse.ArgumentTypeError(f"{text!r} is not a seed (an integer, 0 or more)")
    return int(text)


def main(argv: list[str] | None = None) -> int:
    ap = OneLineParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="mode", required=True, parser_class=OneLineParser)
    for name, seeds in (("search", 3), ("measure", 10)):
        p = sub.add_parser(name)
        p.add_argument("--seeds", type=count, default=seeds)
        p.add_argument("--first-seed", type=first_seed, default=1)
        p.add_argument("--workers", type=count, default=min(2, os.cpu_count() or 1))
        p.add_argument("--out", default="out/calibrate")
    sub.choices["search"].add_argument("--passes", type=count, default=2)
    sub.choices["search"].add_argument("--start", default="kind", choices=sorted(PRESETS),
                                       help="the world the descent starts from (default: kind)")
    sub.choices["search"].add_argument("--start-fit", metavar="FIT_JSON",
                                       help="start from an earlier search's best world instead (its fit.json)")
    sub.choices["measure"].add_argument("--preset", default="paper-robot", choices=sorted(PRESETS))
    sub.choices["measure"].add_argument("--fit", metavar="FIT_JSON",
                                        help="measure a search's best world (its fit.json) instead of the preset's "
                                             "values; the JSON keeps --preset's name and records the fit")
    sub.choices["measure"].add_argument("--assessment", action="append", default=[], metavar="K=V",
                                        help="an [assessment] option, e.g. recheck_base_after=1 (repeatable)")
    sub.choices["measure"].add_argument("--world", action="append", default=[], metavar="K=V",
                                        help="a [world] field on top of the preset's or the fit's, e.g. "
                                             "payload_drag=0.5 (repeatable; the JSON records the whole world)")
    sub.choices["measure"].add_argument("--sa", action="append", default=[], metavar="K=V",
                                        help="a [learner.sa] key of the built-in robot, e.g. step_gain=0.15 "
                                             "(repeatable): a method setting, never searched by the fit")
    sub.add_parser("options").add_argument("json", nargs="+")
    sub.add_parser("seeds").add_argument("column", nargs="+", metavar="LABEL=JSON")
    sub.add_parser("readings").add_argument("column", nargs="+", metavar="LABEL=JSON")
    sub.add_parser("relearning").add_argument("column", nargs="+", metavar="LABEL=JSON[,JSON...]")
    sub.add_parser("chance").add_argument("column", nargs="+", metavar="LABEL=JSON[,JSON...]")
    sub.add_parser("check").add_argument("--json", default="docs/results/calibration/timeline-paper-robot.json")
    sub.add_parser("table").add_argument("--folder", default="docs/results/calibration")
    sub.add_parser("grid").add_argument("--fit", default="docs/results/calibration/fit.json")
    sub.add_parser("config").add_argument("--preset", default="paper-robot", choices=sorted(PRESETS))
    p = sub.add_parser("profile")
    p.add_argument("--fit", default="docs/results/calibration/fit.json")
    p.add_argument("--seeds", type=count, default=40)
    p.add_argument("--first-seed", type=first_seed, default=41)
    p.add_argument("--workers", type=count, default=min(2, os.cpu_count() or 1))
    p.add_argument("--out", default="out/calibrate")
    p = sub.add_parser("lines")
    p.add_argument("--fit", default="docs/results/calibration/fit.json")
    p.add_argument("--profile", default="docs/results/calibration/profile/profile.json")
    p.add_argument("--line", metavar="PARAMETER", choices=sorted(SEARCH),
                   help="one parameter's whole line instead of the table of every line's lowest loss")
    args = ap.parse_args(argv)
    return {"search": search, "measure": measure, "check": check, "table": table, "grid": grid, "config": config,
            "options": options, "seeds": seed_sets, "readings": readings,
            "chance": pooled, "relearning": relearning, "profile": profile, "lines": lines}[args.mode](args)


if __name__ == "__main__":
    sys.exit(main())
