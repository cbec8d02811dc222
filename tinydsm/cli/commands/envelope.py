"""``tinydsm envelope``: does development still complete on a less kind body than the default robot?

Cheap millirobots differ from one another. Each setting changes the physical
parameters of the world (WorldParams, one at a time or a few together) and
develops the robot over seeds; a setting's figures are the share of seeds that
complete development (envelope_stats.completion_min) within 15 minutes (for a run
longer than that) and within the run, and the median time to completion. Nothing of the robot's method changes, except
in the ``median`` group: bodies of the grid again, with the pose read as the median of five
camera packets at rest (``[sas] pose_samples = 5``, a robot-side option, not the paper's).
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from dataclasses import dataclass

import numpy as np

from tinydsm.config.experiment import ExperimentConfig
from tinydsm.config.world import WorldParams
from tinydsm.experiments.development import never_developable
from tinydsm.experiments.jobs import Job, RunRecord
from tinydsm.experiments.plots import plt, save_figure
from tinydsm.model.errors import ConfigError, UsageError
from tinydsm.model.fixed import q16_to_float
from tinydsm.model.params import RobotConfig

from .common import (
    add_config,
    add_minutes,
    add_out,
    add_scheduler,
    add_seeds,
    add_workers,
    body_flags,
    check_counts,
    fmt_min,
    markdown_table,
    output_folder,
    robot_from,
    run_all,
    seed_range,
    seeds_flag,
    write_json,
    write_text,
)
from .envelope_stats import censored_median, completion_min, held_share, reached_all_min

__all__ = ["add_arguments", "run", "FILES", "Setting", "SETTINGS", "GROUPS", "EARLY_MIN", "FRAME_MS"]

#: Every file the command may write into --out (commands/common.py output_folder).
FILES = ("results.json", "envelope.png", "summary.md")

EARLY_MIN = 15.0  #: the paper's "within 15 minutes" (abstract, Sec. VI)


@dataclass(frozen=True, kw_only=True)
class Setting:
    """One body: WorldParams fields set on top of the config's world, and robot fields on top
    of the config's robot (the method: only in the ``median`` group)."""

    group: str  #: the parameter varied ("combined" when several are)
    label: str
    world: tuple[tuple[str, float], ...] = ()
    robot: tuple[tuple[str, int], ...] = ()
    #: camera frames an execution waits for beyond the world's, each charged FRAME_MS on top of
    #: the config's own turnaround (``overhead_ms``), whatever that is
    frames: int = 0

    def world_fields(self, base: WorldParams) -> dict[str, float]:
        """The WorldParams fields this setting sets on ``base``: its own, and the turnaround
        lengthened by its frames."""
        fields = dict(self.world)
        if self.frames:
            fields["overhead_ms"] = round(base.overhead_ms + self.frames * FRAME_MS)
        return fields


def _one(group: str, label: str, **world: float) -> Setting:
    return Setting(group=group, label=label, world=tuple(world.items()))


#: Packets per pose reading in the ``median`` group.
MEDIAN_SAMPLES = 5


def _median(s: Setting) -> Setting:
    """``s`` with the pose read as the median of MEDIAN_SAMPLES packets."""
    return dataclasses.replace(s, group="median", label=f"{s.label} · median {MEDIAN_SAMPLES}",
                               robot=(("pose_samples", MEDIAN_SAMPLES),))


#: The default grid. Each range runs from the default robot (gain_right 0.92, dead zone 12 %,
#: camera 0.3 mm / 0.3 deg, 150 g, push 15 ms) to what a cheap millirobot may have.
SETTINGS: tuple[Setting, ...] = (
    _one("default", "default robot"),
    _one("gain_right", "gain_right 0.85", gain_right=0.85),
    _one("gain_right", "gain_right 0.80", gain_right=0.80),
    _one("gain_right", "gain_right 0.75", gain_right=0.75),
    _one("dead_zone", "dead_zone 16 %", dead_zone=0.16),
    _one("dead_zone", "dead_zone 20 %", dead_zone=0.20),
    _one("camera", "camera 0.5 mm, 0.5°", camera_sigma_mm=0.5, camera_sigma_deg=0.5),
    _one("camera", "camera 0.7 mm, 0.7°", camera_sigma_mm=0.7, camera_sigma_deg=0.7),
    _one("camera", "camera 1 mm, 1°", camera_sigma_mm=1.0, camera_sigma_deg=1.0),
    _one("camera", "camera 1 mm, 0.3°", camera_sigma_mm=1.0),
    _one("camera", "camera 0.3 mm, 1°", camera_sigma_deg=1.0),
    _one("mass_g", "mass 200 g", mass_g=200.0),
    _one("mass_g", "mass 250 g", mass_g=250.0),
    _one("push_max_ms", "push 30 ms", push_max_ms=30.0),
    _one("push_max_ms", "push 45 ms", push_max_ms=45.0),
    _one("combined", "gain 0.75 + dead zone 20 %", gain_right=0.75, dead_zone=0.20),
    _one("combined", "mass 250 g + dead zone 20 %", mass_g=250.0, dead_zone=0.20),
    _one("combined", "camera 1 mm, 1° + push 45 ms", camera_sigma_mm=1.0, camera_sigma_deg=1.0, push_max_ms=45.0),
    _one("combined", "all moderate", gain_right=0.80, dead_zone=0.16, camera_sigma_mm=0.5,
         camera_sigma_deg=0.5, mass_g=200.0, push_max_ms=30.0),
    _one("combined", "all at the limit", gain_right=0.75, dead_zone=0.20, camera_sigma_mm=1.0,
         camera_sigma_deg=1.0, mass_g=250.0, push_max_ms=45.0),
)
#: The default robot, the camera rows and the combined rows with the camera at 1 mm, 1°, again
#: with a median reading: the same bodies, so each row compares with its own above.
SETTINGS += tuple(_median(s) for s in SETTINGS
                  if s.group in ("default", "camera") or dict(s.world).get("camera_sigma_mm") == 1.0)
#: The world takes a reading in no time. A real camera gives a frame every 33 ms (an assumed
#: 30 frames/s), so each extra packet costs one; this row charges an execution for the extra
#: frames of two readings (an atomic skill's; a square's steps read about one each) by
#: lengthening the config's turnaround, the default's 1,000 ms to 1,267 (docs/world.md, "Median readings").
FRAME_MS = 1000 / 30
_FRAMES = 2 * (MEDIAN_SAMPLES - 1)
SETTINGS += (dataclasses.replace(_median(_one("median", f"camera 1 mm, 1° + {_FRAMES} frames", camera_sigma_mm=1.0,
                                              camera_sigma_deg=1.0)), frames=_FRAMES),)
GROUPS = tuple(dict.fromkeys(s.group for s in SETTINGS))


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_config(p)
    add_seeds(p, runs="seeds, one run of each setting per seed")
    add_minutes(p, default=30.0)
    add_workers(p)
    add_scheduler(p)
    p.add_argument("--params", metavar="A,B", default=",".join(GROUPS),
                   help=f"groups of settings to run, of {', '.join(GROUPS)} (default: all)")
    add_out(p, "out/envelope")


def _chosen(args: argparse.Namespace) -> list[Setting]:
    groups = [g for g in args.params.split(",") if g]
    if not groups:
        raise UsageError("--params", args.params, "names no group of settings")
    for g in groups:
        if g not in GROUPS:
            raise UsageError("--params", g, f"unknown group; choose from {', '.join(GROUPS)}")
    twice = next((g for g in groups if groups.count(g) > 1), None)
    if twice is not None:  # as sweep --configs refuses one: it would run once, the command line says twice
        raise UsageError("--params", args.params, f"names {twice} twice")
    return [s for s in SETTINGS if s.group in groups]


def _robot_of(base: RobotConfig, s: Setting) -> RobotConfig:
    """The config's robot with the setting's world and robot fields; refused if WorldParams
    rejects the world."""
    try:
        world = s.world_fields(base.world)
        return dataclasses.replace(base, world=dataclasses.replace(base.world, **world), **dict(s.robot))
    except ValueError as exc:  # e.g. the config's physics step is too long for the new mass
        key, _, why = str(exc).partition(" ")
        field = key.rpartition(".")[2]
        value = world.get(field, getattr(base.world, field, None))
        raise ConfigError(key, value, f"{why} (envelope setting {s.label!r})") from None


def run(args: argparse.Namespace) -> int:
    check_counts(args)  # --minutes finite and at most a day of simulated time, like every command
    settings = _chosen(args)
    # no skill to master: no completion to measure; no motor skill: no setting acts on the body
    base = robot_from(args, develops=True, moves="the envelope's settings (the motors, the camera on the pose, "
                                                 "the mass, the push) change nothing it does")
    robots = [_robot_of(base, s) for s in settings]  # every setting is checked before any run
    jobs = [Job(s.label, robot, ExperimentConfig(minutes=args.minutes, seed=seed))
            for s, robot in zip(settings, robots) for seed in seed_range(args)]
    with output_folder(args.out, "envelope", FILES) as out:
        records = run_all(jobs, args.workers, "envelope", args.scheduler)
        md = _write(args, settings, base, records, out)
    print(md)  # once the files are in --out: a reader gone (`| head`) cannot take them away
    print(f"wrote {args.out}/summary.md, results.json, envelope.png")
    return 0


def _write(args: argparse.Namespace, settings: list[Setting], base: RobotConfig, records: list[RunRecord],
           out: Path) -> str:
    """The figures, the table, the heatmap and the summary, into the staged folder; returns the table."""
    names = [k.name for k in base.skills]
    thresholds = {k.name: q16_to_float(k.f_threshold) for k in base.skills}
    never = never_developable(base)  # the settings change the world, never the body's SAS
    goal = [n for n in names if n not in never]
    results = [_setting_figures(s, [r for r in records if r.label == s.label], names, thresholds, args.minutes, goal,
                                base.world) for s in settings]
    write_json(out / "results.json", {"seeds": args.seeds, "first_seed": args.first_seed, "minutes": args.minutes,
                                      "early_min": EARLY_MIN, "skills": names, "never_developable": list(never),
                                      "settings": results})
    _plot(results, names, args, out / "envelope.png")
    md = _table(results, names, args.minutes)
    skills = (f"{len(goal)}: every skill of the KG" if not never else
              f"{len(goal)}, the skills this body can develop ({', '.join(never)} never can: it lacks what "
              "they need)")
    write_text(
        out / "summary.md",
        f"# The development envelope\n\n`tinydsm envelope {seeds_flag(args)} --minutes {args.minutes:g}"
        + body_flags(args)
        + ("" if args.params == ",".join(GROUPS) else f" --params {args.params}") + "`\n\n"
        f"{md}\n\n"
        "A run completes development when its experience E_t reaches "
        f"{skills} in the pool and at its f_threshold after the same interaction "
        "(the paper's \"experience toggling to 5\", Sec. V-A). The time is the end of that interaction. "
        f"{_by_text(args.minutes)}: the share of seeds complete by then. median: over every seed, "
        "a seed that never completed counting as later than any (\"—\" when half never did). "
        "all skills reached: the share of seeds in which every skill reached f_thr at least once, not necessarily "
        "together. complete at end: the share of seeds complete after their last interaction, which may end past "
        "the run (so a seed can be complete at the end and not by then). held: the share of time a skill stayed at f_thr after first reaching it, mean over the "
        "seeds that reached it. regressions: a skill at f_thr falling below it, per run.\n\n"
        "![envelope](envelope.png)\n")
    return md


def _early(minutes: float) -> bool:
    """Whether the table has a column "by EARLY_MIN" beside "by the run's end": only when the
    run lasts longer (at EARLY_MIN or less the two are one column)."""
    return minutes > EARLY_MIN


def _by_text(minutes: float) -> str:
    return f"by {EARLY_MIN:g} / by {minutes:g}" if _early(minutes) else f"by {minutes:g}"


def _setting_figures(s: Setting, runs: list[RunRecord], names: list[str], thresholds: dict[str, float],
                     minutes: float, goal: list[str], base: WorldParams) -> dict:
    """A setting's figures; ``goal``: the skills that make development complete, those the body
    can develop (E_t never counts another); ``base``: the config's world, the setting's on top."""
    done = [completion_min(r.t_min, r.experience, len(goal)) for r in runs]
    every = [reached_all_min({n: r.learned_min[n] for n in goal}) for r in runs]
    held = {n: [h for r in runs if (h := held_share(r.t_min, r.fitness[n], thresholds[n], minutes)) is not None]
            for n in names}
    share = lambda xs: sum(xs) / len(xs)  # noqa: E731
    return {
        "label": s.label, "group": s.group, "world": s.world_fields(base), "robot": dict(s.robot),
        # None when the run ends before EARLY_MIN: a seed may complete after the run's end
        "complete_by_early": share([t is not None and t <= EARLY_MIN for t in done]) if minutes >= EARLY_MIN else None,
        "complete_by_end": share([t is not None and t <= minutes for t in done]),
        "median_min": censored_median(done),
        "every_skill_reached": share([t is not None for t in every]),
        "complete_at_end": share([bool(r.experience) and r.experience[-1] >= len(goal) for r in runs]),
        "regressions_per_run": share([sum(e.startswith("regressed:") for _, e in r.events) for r in runs]),
        "skills": {n: {"reached": share([r.learned_min[n] is not None for r in runs]),
                       "held": float(np.mean(held[n])) if held[n] else None} for n in names},
        "completion_min": {str(r.seed): t for r, t in zip(runs, done)},
    }


def _table(results: list[dict], names: list[str], minutes: float) -> str:
    rows = []
    for d in results:
        held = " · ".join("—" if d["skills"][n]["held"] is None else f"{d['skills'][n]['held']:.2f}" for n in names)
        early = [f"{d['complete_by_early']:.1f}"] if _early(minutes) else []
        rows.append([d["label"], *early, f"{d['complete_by_end']:.1f}",
                     fmt_min(d["median_min"]), f"{d['every_skill_reached']:.1f}", f"{d['complete_at_end']:.1f}",
                     held, f"{d['regressions_per_run']:.0f}"])
    return markdown_table(["setting", *_share_columns(minutes), "median min",
                           "all skills reached", "complete at end", f"held ({' · '.join(names)})", "regressions"], rows)


def _share_columns(minutes: float) -> list[str]:
    return ([f"by {EARLY_MIN:g} min"] if _early(minutes) else []) + [f"by {minutes:g} min"]


def _plot(results: list[dict], names: list[str], args: argparse.Namespace, path) -> None:
    """Three panels sharing the settings' rows: shares complete, the median time, the held shares."""
    n = len(results)
    labels = [d["label"] for d in results]
    shares = np.array([([d["complete_by_early"]] if _early(args.minutes) else []) + [d["complete_by_end"]]
                       for d in results])
    median = np.array([[np.nan if d["median_min"] is None else d["median_min"]] for d in results])
    held = np.array([[np.nan if d["skills"][k]["held"] is None else d["skills"][k]["held"] for k in names]
                     for d in results])
    # panel widths in inches: a column of the first two panels 1.1 (room for their two-line titles),
    # a skill's column of the third as much up to 5 skills, then narrower down to 0.45 (its name)
    cell = 1.1 if len(names) <= 5 else max(0.45, 5.5 / len(names))
    widths = [1.1 * shares.shape[1], 1.1, cell * len(names)]
    fig, axes = plt.subplots(1, 3, figsize=(min(40.0, max(11.0, 2.2 + sum(widths))), 0.34 * n + 2.2), sharey=True,
                             gridspec_kw={"width_ratios": widths})
    # grey: no value (never completed, never reached)
    cmap_share = plt.get_cmap("RdYlGn").with_extremes(bad="0.85")
    cmap_time = plt.get_cmap("viridis_r").with_extremes(bad="0.85")
    panels = (
        # two lines: a panel of one column is too narrow for either title on one line
        (axes[0], shares, cmap_share, (0, 1), _share_columns(args.minutes),
         "share of seeds\ncomplete", lambda v: f"{v:.1f}"),
        (axes[1], median, cmap_time, (0, args.minutes), ["median"], "minutes to\ncomplete",
         lambda v: f"{v:.1f}"),
        (axes[2], held, cmap_share, (0, 1), names, "share of time held at $f_{thr}$", lambda v: f"{v:.2f}"),
    )
    for ax, data, cmap, (lo, hi), cols, title, fmt in panels:
        ax.imshow(np.ma.masked_invalid(data), cmap=cmap, vmin=lo, vmax=hi, aspect="auto")
        for (i, j), v in np.ndenumerate(data):
            text = ("—" if title.startswith("share of time") else f"> {args.minutes:g}") if np.isnan(v) else fmt(v)
            ax.text(j, i, text, ha="center", va="center", fontsize=7.5)
        ax.set_xticks(range(len(cols)), cols, fontsize=8)
        ax.xaxis.tick_top()
        ax.set_title(title, fontsize=9, pad=18)
        groups = [d["group"] for d in results]
        for i in range(1, n):  # a rule between groups of settings
            if groups[i] != groups[i - 1]:
                ax.axhline(i - 0.5, color="k", lw=0.8)
    axes[0].set_yticks(range(n), labels, fontsize=8)
    fig.suptitle(f"development envelope: {args.seeds} seed{'s' if args.seeds > 1 else ''} × {args.minutes:g} "
                 "simulated min per setting",
                 fontsize=10)
    save_figure(fig, path)
