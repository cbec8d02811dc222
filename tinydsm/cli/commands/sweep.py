"""``tinydsm sweep``: the six IM configurations of Table im_configs over seeds (Sec. V-E-2)."""

from __future__ import annotations

import argparse
import csv

import numpy as np

from tinydsm.config.experiment import ExperimentConfig
from tinydsm.config.experiment import DEFAULT_HEALTH
from tinydsm.experiments.bands import band
from tinydsm.experiments.jobs import Job
from tinydsm.experiments.paper import IM_CONFIG_NAMES, P_POST_ROLES, figures, with_im_config
from tinydsm.experiments.plots import annotate_apart, plt, save_figure
from tinydsm.experiments.summary import fixed
from tinydsm.model.errors import UsageError

from .common import (
    add_agent,
    add_config,
    add_health,
    add_minutes,
    add_out,
    add_scheduler,
    add_seeds,
    add_workers,
    agent_from,
    body_flags,
    check_counts,
    health_from,
    markdown_table,
    output_folder,
    robot_from,
    run_all,
    seed_range,
    seeds_flag,
    write_json,
    write_text,
)
from .sweep_stats import paired_against, pareto_efficient, rank, rank_odds

__all__ = ["add_arguments", "run", "FILES"]

#: Every file the command may write into --out (commands/common.py output_folder).
FILES = ("runs.csv", "results.json", "im_health.png", "pareto.png", "paired.png", "summary.md")

REFERENCE = "baseline"  #: the configuration every other one is compared with, seed by seed
_P_POST_TEXT = {"offset": "p_offset, in both branches of the progress",
                "post": "the post-threshold parameter alone"}
_SCOPE_TEXT = {"kg": "every skill of the KG from the start of the run",
               "pool": "the current pool (N̄max) and the skills discovered so far (H̄)"}


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_config(p)
    add_seeds(p, runs="seeds, one run of each IM configuration per seed")
    # 30 min: long enough that the developed regime, not the first minutes, dominates the
    # time averages, as the paper's f-bar of 0.90-0.98 implies (docs/paper-notes.md)
    add_minutes(p, default=30.0)
    add_workers(p)
    add_scheduler(p)
    add_health(p)
    p.add_argument("--p-post", metavar="|".join(P_POST_ROLES), default=P_POST_ROLES[0],
                   help="what the p_post column of the paper's Table III sets: Appendix A's p_offset, in "
                        "both branches of the progress (default), or the post-threshold parameter alone "
                        "(docs/paper-notes.md)")
    p.add_argument("--configs", metavar="A,B", default=",".join(IM_CONFIG_NAMES),
                   help="comma-separated IM configurations of the paper's Table III to run, from "
                        f"{', '.join(IM_CONFIG_NAMES)} (default: all six)")
    add_agent(p)
    add_out(p, "out/sweep")


def run(args: argparse.Namespace) -> int:
    check_counts(args)
    health = health_from(args) or DEFAULT_HEALTH
    base = robot_from(args, develops=True)
    names = [c for c in args.configs.split(",") if c]
    if not names:
        raise UsageError("--configs", args.configs, "names no IM configuration")
    twice = next((c for c in names if names.count(c) > 1), None)
    if twice is not None:  # its runs would be counted twice in its mean, sd and odds
        raise UsageError("--configs", args.configs, f"names {twice} twice")
    robots = {c: with_im_config(base, c, args.p_post) for c in names}  # validates before any run
    agent = agent_from(args, list(robots.values()))
    jobs = [Job(c, robots[c], ExperimentConfig(minutes=args.minutes, seed=s, health=health), agent)
            for c in names for s in seed_range(args)]
    with output_folder(args.out, "sweep", FILES) as out:
        records = run_all(jobs, args.workers, "sweep", args.scheduler)

        runs_of = {c: [r for r in records if r.label == c] for c in names}
        stats: dict[str, dict] = {}
        for c in names:
            runs = runs_of[c]
            cols = {"f": [r.metrics.f_bar for r in runs], "H": [r.metrics.h_bar for r in runs],
                    "Nmax": [r.metrics.nmax_bar for r in runs], "score": [r.metrics.score for r in runs]}
            stats[c] = {k: {"mean": float(np.mean(v)), "sd": float(np.std(v, ddof=1)) if len(v) > 1 else None}
                        for k, v in cols.items()}
        order = rank(stats)
        scores = {c: {r.seed: r.metrics.score for r in runs_of[c]} for c in names}
        paired = paired_against(scores, REFERENCE) if REFERENCE in names else {}
        odds = rank_odds(scores)
        paper = figures()["im"]["scores"]
        paper_order = sorted(paper, key=lambda c: -paper[c]["score"])

        verdict = _verdict(paired, odds, order[0], names)
        with (out / "runs.csv").open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(["config", "seed", "f_bar", "H_bar", "Nmax_bar", "im_score", "final_mean_fitness",
                        "regressions"])
            for r in records:
                m = r.metrics
                w.writerow([r.label, r.seed, f"{m.f_bar:.4f}", f"{m.h_bar:.4f}", f"{m.nmax_bar:.4f}",
                            f"{m.score:.4f}", f"{m.final_mean_fitness:.4f}",
                            sum(e.startswith("regressed:") for _, e in r.events)])
        write_json(out / "results.json", {"seeds": args.seeds, "first_seed": args.first_seed, "minutes": args.minutes,
                                          "health": health, "p_post": args.p_post, "configs": stats, "ranking": order,
                                          "paper_ranking": paper_order, f"paired_vs_{REFERENCE}": paired,
                                          "rank_odds": odds, "verdict": verdict})

        grid = np.linspace(0, args.minutes, 301)
        fig, (ax_n, ax_h) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        for i, c in enumerate(names):
            runs = runs_of[c]
            for ax, attr in ((ax_n, "n_max"), (ax_h, "entropy")):
                mean, _, _, sd = band([(r.t_min, getattr(r, attr)) for r in runs], grid)
                ax.plot(grid, mean, color=f"C{i}", label=c)
                ax.fill_between(grid, mean - sd, mean + sd, color=f"C{i}", alpha=0.15)
        ax_n.set_ylim(bottom=-0.2)  # the first step has no neglect yet: log10(0 + eps) = -3, off the axis
        ax_n.set_ylabel("$N_{max}(t)$ (log10 steps)")
        ax_h.set_ylabel("$H(t)$")
        ax_h.set_xlabel("simulated time [min]")
        ax_n.legend(fontsize=8, ncol=3)
        for ax in (ax_n, ax_h):
            ax.grid(alpha=0.3)
        ax_n.set_title(f"IM health: mean ± sd over {args.seeds} run{'s' if args.seeds != 1 else ''}")
        save_figure(fig, out / "im_health.png")

        fig, ax = plt.subplots(figsize=(6.5, 4.5))
        xs = [stats[c]["Nmax"]["mean"] for c in names]
        ys = [stats[c]["f"]["mean"] for c in names]
        hs = [stats[c]["H"]["mean"] for c in names]
        efficient = [pareto_efficient(stats)[c] for c in names]  # in the two plotted axes
        sc = ax.scatter(xs, ys, c=hs, cmap="viridis", s=90, edgecolors=["red" if e else "k" for e in efficient],
                        linewidths=[2.5 if e else 0.8 for e in efficient])
        fig.colorbar(sc, label="$\\bar H$")
        ax.set_xlabel("$\\overline{N}_{max}$ (lower is better)")
        ax.set_ylabel("$\\bar f$ (higher is better)")
        ax.margins(x=0.2, y=0.15)  # room for the labels
        ax.set_title("Pareto view (Appendix D); red outline = Pareto-efficient in $\\bar f$, $\\overline{N}_{max}$",
                     fontsize=10)
        ax.grid(alpha=0.3)
        fig.tight_layout()  # final positions first: the labels are placed apart in display space
        annotate_apart(ax, names, xs, ys)
        save_figure(fig, out / "pareto.png")
        if paired:
            _plot_paired(paired, args.seeds, out / "paired.png")

        rows = []
        for c in order:
            s, p = stats[c], paper.get(c, {})
            rows.append([c, fixed(s['f']['mean']), fixed(s['H']['mean']), fixed(s['Nmax']['mean'], 2),
                         fixed(s['score']['mean']) + (" (one seed)" if s['score']['sd'] is None
                                                      else f" ± {s['score']['sd']:.3f}"),
                         f"{p.get('f', float('nan')):.3f}", f"{p.get('H', float('nan')):.3f}",
                         f"{p.get('Nmax', float('nan')):.2f}",
                         f"{p.get('score', float('nan')):.3f} ± {p.get('score_sd', float('nan')):.3f}",
                         _paired_cell(paired.get(c)), _odds_cell(odds, c)])
        md = markdown_table(["IM", "f̄", "H̄", "N̄max", "IM Score", "paper f̄", "paper H̄", "paper N̄max",
                             "paper IM Score", f"Δ vs {REFERENCE} (paired)", "P(first) · P(last)"], rows)
        text = (f"# IM configuration sweep (the paper's Table V)\n\n`tinydsm sweep {seeds_flag(args)} "
                f"--minutes {args.minutes:g}" + body_flags(args)
                + (f" --health {health}" if health != DEFAULT_HEALTH else "")
                + (f" --p-post {args.p_post}" if args.p_post != P_POST_ROLES[0] else "")
                + (f" --configs {','.join(names)}" if names != list(IM_CONFIG_NAMES) else "")
                + f"`\n\nOur ranking: {' > '.join(order)}\n\n{verdict}\n\n"
                f"Paper's ranking: {' > '.join(paper_order)}\n\n{md}\n\n"
                f"IM Score: mean ± sd over runs. Δ vs {REFERENCE}: the mean seed-by-seed difference of the IM "
                "Score ± its standard error; \"(within noise)\" marks a difference within two standard errors "
                "of zero, which this many seeds cannot order. P(first) · P(last): how often the configuration "
                "ranks first and last when the seeds are resampled with replacement (a paired bootstrap). "
                f"H̄ and N̄max range over {_SCOPE_TEXT[health]} (`--health {health}`). "
                f"The p_post column of Table III sets {_P_POST_TEXT[args.p_post]} (`--p-post {args.p_post}`).\n\n"
                "![IM health](im_health.png)\n\n![Pareto](pareto.png)\n"
                + ("\n![Paired differences](paired.png)\n" if paired else ""))
        write_text(out / "summary.md", text)
    print(md)  # once the files are in --out: a reader gone (`| head`) cannot take them away
    print("ranking:", " > ".join(order))
    print(verdict)
    unresolved = [c for c, d in paired.items() if not d["resolved"]]
    if unresolved:
        seeds = f"{args.seeds} seed" + ("s" if args.seeds > 1 else "")
        print(f"not resolved from {REFERENCE} by {seeds}: {', '.join(unresolved)}")
    if odds:
        for key in ("first", "last"):
            likely = sorted(odds, key=lambda c: -odds[c][key])
            print(f"odds of ranking {key} (bootstrap over seeds): "
                  + ", ".join(f"{c} {odds[c][key]:.2f}" for c in likely if odds[c][key] >= 0.005))
    print(f"wrote {args.out}/summary.md, results.json, runs.csv, im_health.png, pareto.png"
          + (", paired.png" if paired else ""))
    return 0


def _plot_paired(paired: dict[str, dict], seeds: int, path) -> None:
    """Each configuration's IM Score minus the baseline's, with a two-standard-error bar."""
    names = sorted(paired, key=lambda c: paired[c]["mean"])
    fig, ax = plt.subplots(figsize=(6.5, 0.5 * len(names) + 1.5))
    for i, c in enumerate(names):
        d = paired[c]
        ax.errorbar(d["mean"], i, xerr=2 * (d["se"] or 0.0), fmt="o", capsize=4,
                    color="C3" if d["resolved"] else "0.4")
    ax.axvline(0, color="k", lw=0.8)
    ax.set_yticks(range(len(names)), names)
    ax.set_xlabel(f"IM Score − {REFERENCE} (same seeds), ± 2 SE")
    ax.set_title(f"paired differences over {seeds} seed{'s' if seeds != 1 else ''}; red = resolved")
    ax.grid(alpha=0.3, axis="x")
    save_figure(fig, path)


def _verdict(paired: dict[str, dict], odds: dict[str, dict] | None, leader: str, names: list[str]) -> str:
    """One sentence: does this many seeds order the configurations (``names``, those run), or is
    the ranking noise?"""
    lead = "" if odds is None else f"; P(first) of the leader, {leader}, is {odds[leader]['first']:.2f}"
    if REFERENCE not in names:
        return f"Ranking not tested: {REFERENCE} was not run, so there are no paired differences{lead}."
    if not paired:
        return f"Ranking not tested: {REFERENCE} alone was run, so there is nothing to compare it with{lead}."
    if all(d["se"] is None for d in paired.values()):
        return (f"Ranking not tested: one seed gives the paired differences from {REFERENCE} "
                f"no standard error{lead}.")
    within = sum(not d["resolved"] for d in paired.values())
    if within == 0:
        return f"Ranking resolved: every paired difference from {REFERENCE} lies beyond 2 SE{lead}."
    return (f"Ranking within noise: {within} of {len(paired)} paired differences from {REFERENCE} "
            f"lie within 2 SE of zero{lead}.")


def _odds_cell(odds: dict[str, dict] | None, c: str) -> str:
    return "—" if odds is None else f"{odds[c]['first']:.2f} · {odds[c]['last']:.2f}"


def _paired_cell(d: dict | None) -> str:
    if d is None:
        return "—"
    if d["identical"]:
        return "0 (identical runs)"
    if d["se"] is None:
        return f"{d['mean']:+.3f} (one seed)"
    return f"{d['mean']:+.3f} ± {d['se']:.3f}" + ("" if d["resolved"] else " (within noise)")
