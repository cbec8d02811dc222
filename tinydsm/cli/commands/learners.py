"""``tinydsm learners``: SA vs Q-learning vs random under the same IM, KG and thresholds (Sec. V-E-1)."""

from __future__ import annotations

import argparse
import csv

import numpy as np

from tinydsm.config.experiment import ExperimentConfig
from tinydsm.experiments.bands import band
from tinydsm.experiments.jobs import Job
from tinydsm.experiments.plots import plt, save_figure
from tinydsm.model.params import LEARNER_KINDS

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

__all__ = ["add_arguments", "run", "FILES"]

#: Every file the command may write into --out (commands/common.py output_folder).
FILES = ("learners.png", "runs.csv", "results.json", "summary.md")

_COLOURS = {"sa": "tab:blue", "q": "tab:green", "random": "tab:red"}


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_config(p)
    add_seeds(p, runs="seeds, one run of each learner per seed")
    add_minutes(p)
    add_workers(p)
    add_scheduler(p)
    add_out(p, "out/learners")


def run(args: argparse.Namespace) -> int:
    check_counts(args)
    base = robot_from(args, develops=True)
    jobs = [Job(kind, base.with_learner(kind), ExperimentConfig(minutes=args.minutes, seed=seed))
            for kind in LEARNER_KINDS for seed in seed_range(args)]
    with output_folder(args.out, "learners", FILES) as out:
        records = run_all(jobs, args.workers, "learners", args.scheduler)
        names = [s.name for s in base.skills]

        # Fig. sim_experience: mean fitness over time, min-max band across runs.
        grid = np.linspace(0, args.minutes, 301)
        fig, ax = plt.subplots(figsize=(8, 5.2))
        for kind in LEARNER_KINDS:
            runs = [r for r in records if r.label == kind]
            mean, lo, hi, _ = band([(r.t_min, r.f_mean) for r in runs], grid)
            ax.plot(grid, mean, color=_COLOURS[kind], label=f"{kind}: mean")
            ax.fill_between(grid, lo, hi, color=_COLOURS[kind], alpha=0.2, label=f"{kind}: min–max over runs")
        ax.set_xlabel("simulated time [min]")
        ax.set_ylabel("mean skill fitness f̄")
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
        # below the axes: inside, it would hide the bands (random's reaches 0, SA's and Q's 1)
        ax.legend(fontsize=8, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.13), frameon=False)
        ax.set_title(f"learners: mean fitness of {len(names)} skills, {args.seeds} runs each; band = min–max")
        save_figure(fig, out / "learners.png")

        with (out / "runs.csv").open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(["learner", "seed", "final_mean_fitness", "f_bar"] + [f"learned_min_{n}" for n in names])
            for r in records:
                w.writerow([r.label, r.seed, f"{r.metrics.final_mean_fitness:.4f}", f"{r.metrics.f_bar:.4f}"]
                           + ["" if r.learned_min[n] is None else f"{r.learned_min[n]:.3f}" for n in names])

        table, data = [], {}
        for kind in LEARNER_KINDS:
            runs = [r for r in records if r.label == kind]
            final = [r.metrics.final_mean_fitness for r in runs]
            reached = {n: [r.learned_min[n] for r in runs if r.learned_min[n] is not None] for n in names}
            data[kind] = {
                "final_mean_fitness": {"mean": float(np.mean(final)), "min": min(final), "max": max(final)},
                "skills": {n: {"runs_reaching_f_thr": len(reached[n]),
                               "mean_time_to_f_thr_min": float(np.mean(reached[n])) if reached[n] else None}
                           for n in names},
            }
            table.append([kind, f"{np.mean(final):.3f}", f"{min(final):.3f}–{max(final):.3f}"]
                         + [f"{fmt_min(data[kind]['skills'][n]['mean_time_to_f_thr_min'])} "
                            f"({len(reached[n])}/{len(runs)})" for n in names])
        write_json(out / "results.json", {"seeds": args.seeds, "first_seed": args.first_seed,
                                          "minutes": args.minutes, "learners": data})
        md = markdown_table(["learner", "final mean f", "min–max"] + [f"{n}: min to f_thr (runs)" for n in names],
                            table)
        write_text(out / "summary.md",
                   f"# Learners (Sec. V-E-1)\n\n`tinydsm learners {seeds_flag(args)} --minutes {args.minutes:g}"
                   f"{body_flags(args)}`\n\n"
                   f"{md}\n\n![mean fitness](learners.png)\n")
    print(md)  # once the files are in --out: a reader gone (`| head`) cannot take them away
    print(f"wrote {args.out}/summary.md, results.json, runs.csv, learners.png")
    return 0
