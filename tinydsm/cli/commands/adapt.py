"""``tinydsm adapt``: add a payload mid-development and watch the agent relearn (Sec. V-B)."""

from __future__ import annotations

import argparse
import math
import statistics

import numpy as np

from tinydsm.config.experiment import MAX_PAYLOAD_G, Event, ExperimentConfig
from tinydsm.experiments.jobs import Job, RunRecord
from tinydsm.experiments.plots import (dot_lone_points, legend_column, lone_point_handle, plt, save_figure,
                                      skill_colour)
from tinydsm.experiments.summary import fixed
from tinydsm.model.errors import UsageError
from tinydsm.model.fixed import q16_to_float

from .common import (
    add_config,
    add_learner,
    add_minutes,
    add_out,
    add_scheduler,
    add_seeds,
    add_workers,
    body_flags,
    check_counts,
    fmt_min,
    markdown_table,
    minutes_text,
    output_folder,
    robot_from,
    run_all,
    seed_range,
    seeds_flag,
    write_json,
    write_text,
)

__all__ = ["add_arguments", "run", "FILES", "analyse", "experience_back", "segment_w", "relearn_figure", "w_cell"]


#: Every file the command may write into --out (commands/common.py output_folder).
FILES = ("results.json", "adapt.png", "summary.md")


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_config(p)
    add_learner(p)
    add_seeds(p, default=5, runs="seeds, one run each")
    add_minutes(p, default=18.0)
    p.add_argument("--at", type=float, default=6.5, metavar="MIN", help="payload time, minutes (default: 6.5)")
    p.add_argument("--grams", type=float, default=380.0, metavar="G", help=f"payload mass, at most {MAX_PAYLOAD_G:g} g (default: 380 g)")
    add_workers(p)
    add_scheduler(p)
    add_out(p, "out/adapt")


def _before(t: list[float], y: list[float], at: float) -> float:
    vals = [v for tt, v in zip(t, y) if tt < at and not math.isnan(v)]
    return vals[-1] if vals else math.nan


#: The load's immediate effect is looked for within this many minutes after it.
RESPONSE_MIN = 2.0


def analyse(r: RunRecord, at: float, thresholds: dict[str, float]) -> dict[str, dict]:
    """Per skill: fitness before the load, its minimum soon after, the drop, and the time to relearn.

    A skill is affected when it was at its threshold before the load and fell
    below it within RESPONSE_MIN; it is relearned when it is back at the threshold.
    """
    out = {}
    for name, f in r.fitness.items():
        before = _before(r.t_min, f, at)
        after = [(tt, v) for tt, v in zip(r.t_min, f) if tt >= at and not math.isnan(v)]
        soon = [v for tt, v in after if tt < at + RESPONSE_MIN]
        low = min(soon, default=math.nan)
        thr = thresholds[name]
        relearn = None
        dropped = before >= thr and any(v < thr for v in soon)
        if dropped:
            first_low = next(tt for tt, v in after if v < thr)
            back = next((tt for tt, v in after if tt > first_low and v >= thr), None)
            relearn = None if back is None else back - at
        m = r.motivation[name]
        m_before = [v for tt, v in zip(r.t_min, m) if at - 1 <= tt < at and not math.isnan(v)]
        m_after = [v for tt, v in zip(r.t_min, m) if at <= tt < at + 2 and not math.isnan(v)]
        out[name] = {
            "f_before": before, "f_min_after": low, "drop": before - low if not math.isnan(before) else math.nan,
            "fell_below_threshold": dropped, "relearn_min": relearn,
            "m_before_mean": float(np.mean(m_before)) if m_before else math.nan,
            "m_after_max": max(m_after) if m_after else math.nan,
        }
    return out


def experience_back(t_min: list[float], experience: list[int], at: float) -> float | None:
    """Segment (W) read off the experience E_t (Appendix A): minutes from the load until E_t is
    back at its level just before it, once it fell below that within RESPONSE_MIN. 0 if it did not
    fall, None if it never came back within the run (docs/paper-notes.md, "Two readings of W")."""
    before = _before(t_min, [float(e) for e in experience], at)
    after = [(tt, e) for tt, e in zip(t_min, experience) if tt >= at]
    first_low = next((tt for tt, e in after if e < before and tt < at + RESPONSE_MIN), None)
    if first_low is None:
        return 0.0
    return next((tt - at for tt, e in after if tt > first_low and e >= before), None)


def segment_w(relearn: list[float | None]) -> float | None:
    """W of one run from the relearn times of the skills the load knocked below f_thr (None: never
    back at f_thr within the run): 0 if none was hit, None (never ended) if one never came back,
    else the last one's time (docs/paper-notes.md, "The calibration's reading of Sec. V-B")."""
    if any(r is None for r in relearn):
        return None
    return max(relearn, default=0.0)  # type: ignore[type-var]


def relearn_figure(ws: list[float | None]) -> tuple[float | None, float | None, list[float] | None]:
    """The seeds' W (None: never ended) as (median, mean, range): the median over every seed, a
    W that never ended ranking above every other, and None when the median seed's never ended
    (more than half never relearned); the mean and range over the seeds that ended."""
    ended = [w for w in ws if w is not None]
    med = statistics.median(math.inf if w is None else w for w in ws) if ws else math.inf
    return (med if math.isfinite(med) else None, statistics.fmean(ended) if ended else None,
            [min(ended), max(ended)] if ended else None)


def w_cell(ws: list[float | None]) -> str:
    """The seeds' W (None: never ended) as the median, "never" if that seed never ended, and how
    many seeds had W = 0 and never ended."""
    med, _, _ = relearn_figure(ws)
    return (f"{'never' if med is None else f'{med:.2f}'} "
            f"({sum(w == 0 for w in ws)} at 0, {sum(w is None for w in ws)} never)")


def _legend(window: float) -> str:
    """What each column of the table is (analyse), for a reader of summary.md."""
    return (f"mean drop within {window:g} min: the fitness just before the load minus its lowest in the "
            f"{minutes_text(window)} after it, mean over the seeds in which the skill was in the pool then. "
            f"runs below f_thr: the seeds in which the skill was at f_thr before the load and fell below "
            f"it within those {minutes_text(window)}. mean min to relearn: minutes from the load until such a "
            "skill was back at f_thr, mean over those that came back. relearned: how many of them came back "
            "within the run. motivation spike (median): the skill's highest motivation in the 2 minutes "
            "after the load over its mean in the minute before, the median over the seeds.")


def run(args: argparse.Namespace) -> int:
    check_counts(args)
    if not math.isfinite(args.grams):
        raise UsageError("--grams", args.grams, "must be finite")
    if not 0 < args.grams <= MAX_PAYLOAD_G:
        raise UsageError("--grams", args.grams, f"must be in (0, {MAX_PAYLOAD_G:g}] g")
    if not 0 <= args.at < args.minutes:  # NaN fails too
        raise UsageError("--at", args.at, f"must be within the run (0 <= at < {args.minutes:g} min)")
    # a payload acts only on the motion physics: on another body it would measure noise
    robot = robot_from(args, develops=True, moves="a payload changes nothing it does, so there is no "
                                                  "adaptation to measure")
    if robot.world.stalls(args.grams):
        raise UsageError("--grams", args.grams, robot.world.stall_reason(args.grams))
    event = Event(at_ms=round(args.at * 60_000), kind="payload", grams=args.grams)
    jobs = [Job("adapt", robot, ExperimentConfig(minutes=args.minutes, seed=s, events=(event,)))
            for s in seed_range(args)]
    with output_folder(args.out, "adapt", FILES) as out:
        records = run_all(jobs, args.workers, "adapt", args.scheduler)
        thresholds = {s.name: q16_to_float(s.f_threshold) for s in robot.skills}
        per_run = [analyse(r, args.at, thresholds) for r in records]
        names = list(thresholds)

        table = []
        for n in names:
            drops = [a[n]["drop"] for a in per_run if not math.isnan(a[n]["drop"])]
            fell = sum(a[n]["fell_below_threshold"] for a in per_run)
            rel = [a[n]["relearn_min"] for a in per_run if a[n]["relearn_min"] is not None]
            spike = [a[n]["m_after_max"] / a[n]["m_before_mean"] for a in per_run
                     if a[n]["m_before_mean"] > 0 and not math.isnan(a[n]["m_after_max"])]
            table.append([n, fixed(float(np.mean(drops))) if drops else "—", f"{fell}/{len(per_run)}",
                          fmt_min(float(np.mean(rel))) if rel else "—", f"{len(rel)}/{fell}",
                          f"{np.median(spike):.1f}×" if spike else "—"])
        window = min(RESPONSE_MIN, args.minutes - args.at)  # a load near the end has less of the run after it
        md = markdown_table(["skill", f"mean drop within {window:g} min", "runs below f_thr", "mean min to relearn",
                             "relearned", "motivation spike (median)"], table)
        # segment W under both readings (docs/paper-notes.md, "Two readings of W"); None: never ended
        w_skill = [segment_w([s["relearn_min"] for s in a.values() if s["fell_below_threshold"]]) for a in per_run]
        w_exp = [experience_back(r.t_min, r.experience, args.at) for r in records]
        w_line = (f"Segment W (Sec. V-B), the median seed's, in minutes from the load, with the seeds at 0 and "
                  f"those not ended within the {minutes_text(args.minutes - args.at)} after it: {w_cell(w_skill)} until "
                  f"every skill hit is back at f_thr; {w_cell(w_exp)} until the experience E_t is back at its level.")
        # the run's length too: a W that never ended is censored at minutes - at_min
        write_json(out / "results.json", {"seeds": args.seeds, "first_seed": args.first_seed, "minutes": args.minutes,
                                          "at_min": args.at, "grams": args.grams, "runs": [
            {"seed": r.seed, "w_min": ws, "w_experience_min": we, "skills": a}
            for r, ws, we, a in zip(records, w_skill, w_exp, per_run)]})

        r0, w0, we0 = records[0], w_skill[0], w_exp[0]
        fig = plt.figure(figsize=(12, 6.5))
        grid = fig.add_gridspec(2, 2, width_ratios=(6.0, 1.3))
        ax_m = fig.add_subplot(grid[0, 0])
        ax_f = fig.add_subplot(grid[1, 0], sharex=ax_m)
        handles, lone = [], False
        for i, n in enumerate(names):
            c = skill_colour(n, i)
            (line,) = ax_m.plot(r0.t_min, r0.motivation[n], color=c, lw=1.1, label=n)
            ax_f.plot(r0.t_min, r0.fitness[n], color=c, lw=1.1, label=n)
            for ax, series in ((ax_m, r0.motivation[n]), (ax_f, r0.fitness[n])):
                lone |= dot_lone_points(ax, r0.t_min, series, c, n)
            handles.append(line)
        for ax in (ax_m, ax_f):
            # the span with the added weight (it stays on), and in it segment W as the paper's Fig.
            # ex_adaption shades it: from the load until the skills it hit are back (both readings)
            ax.axvspan(args.at, args.minutes, color="grey", alpha=0.08)
            ax.axvspan(args.at, args.minutes if w0 is None else args.at + w0, color="grey", alpha=0.22)
            if we0 is not None:
                ax.axvline(args.at + we0, color="k", ls="-.", lw=1.0)
            ax.axvline(args.at, color="tab:orange", ls="--")
            ax2 = ax.twinx()
            ax2.step(r0.t_min, r0.experience, where="post", color="k", ls=":", lw=1.1)
            ax2.set_ylabel("experience E_t")
            ax2.set_ylim(0, len(names) + 0.5)
        ax_f.plot(args.at, 0.02, marker="D", color="tab:orange", ms=9, mec="k")
        w_end = args.minutes if w0 is None else args.at + w0
        if w_end > args.at:  # the segment's letter on it, as the paper's Fig. ex_adaption labels it
            ax_m.text((args.at + w_end) / 2, 0.97, "(W)", transform=ax_m.get_xaxis_transform(), ha="center",
                      va="top", fontsize=10, fontweight="bold")
        from matplotlib.lines import Line2D  # matplotlib only once a plot is drawn (tinydsm/experiments/plots.py)
        from matplotlib.patches import Patch

        w_label = ("segment W: not ended within the run" if w0 is None else
                   f"segment W: every skill hit back at f_thr ({w0:.2f} min)")
        we_label = ("E_t not back at its level within the run" if we0 is None else
                    f"E_t back at its level ({we0:.2f} min)")
        handles += [Patch(color="grey", alpha=0.12, label=f"with the +{args.grams:g} g payload"),
                    Patch(color="grey", alpha=0.35, label=w_label),
                    Line2D([], [], color="k", ls="-.", label=we_label),
                    Line2D([], [], color="tab:orange", ls="--", marker="D", mec="k", label="payload added"),
                    Line2D([], [], color="k", ls=":", label="experience E_t (right axis)")]
        if lone:
            handles.append(lone_point_handle())
        legend_column(fig, fig.add_subplot(grid[:, 1]), handles)
        ax_m.set_ylabel("motivation m")
        ax_f.set_ylabel("fitness f")
        ax_f.set_xlabel("simulated time [min]")
        ax_m.set_title(f"adaptation: +{args.grams:g} g at {args.at:g} min, seed {r0.seed}")
        save_figure(fig, out / "adapt.png")
        write_text(out / "summary.md",
                   f"# Adaptation (Sec. V-B)\n\n`tinydsm adapt {seeds_flag(args)} --minutes {args.minutes:g} "
                   f"--at {args.at:g} --grams {args.grams:g}{body_flags(args)}`"
                   f"\n\n{md}\n\n{_legend(window)}\n\n{w_line}\n\n![adaptation](adapt.png)\n")
    print(md)  # once the files are in --out: a reader gone (`| head`) cannot take them away
    print(w_line)
    print(f"wrote {args.out}/summary.md, results.json, adapt.png")
    return 0
