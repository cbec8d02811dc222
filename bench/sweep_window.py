"""The IM sweep's figures over a window of each run: the developed regime, once the first minutes are over.

    python bench/sweep_window.py [--seeds 10] [--first-seed 1] [--minutes 60] [--from-min 30]
                                 [--health pool] [--p-post post] [--progress-min 0.1] [--configs A,B] [--out F.json]

`tinydsm sweep` averages f, H and N_max over the whole run (docs/paper-notes.md, "Time averages
are over simulated time"). This bench runs the same six configurations of Table im_configs
(the built-in robot, `im.progress_min` set when given) for --minutes and averages each step's
figures over simulated time from --from-min to the end only, N_max floored as the sweep floors
it (metrics.NMAX_FLOOR). Per configuration it writes the mean and sd over seeds of f̄, H̄, N̄max
and the IM Score, and the score's standard error; the ranking, and the leader's paired lead over
the runner-up with its standard error (resolved beyond two).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np

from tinydsm.cli.commands.sweep_stats import paired_against, rank
from tinydsm.config.experiment import ExperimentConfig
from tinydsm.config.robot import load_robot
from tinydsm.experiments.development import develop
from tinydsm.experiments.jobs import Job, run_jobs
from tinydsm.experiments.metrics import NMAX_FLOOR, im_score, time_average
from tinydsm.experiments.paper import IM_CONFIG_NAMES, with_im_config
from tinydsm.model.fixed import q16_from_float


def window_metrics(job: Job, start_ms: float) -> dict[str, float]:
    rows = list(develop(job.robot, job.experiment))
    t_end, until = [r["t_end_ms"] for r in rows], job.experiment.minutes * 60_000
    avg = lambda vals: time_average(vals, t_end, until, start=start_ms)  # noqa: E731
    f, h = avg([r["f_mean"] for r in rows]), avg([r["H"] for r in rows])
    n = avg([max(r["N_max"], NMAX_FLOOR) for r in rows])
    return {"config": job.label, "seed": job.experiment.seed, "f": f, "H": h, "Nmax": n, "score": im_score(f, n, h)}


def _run(item: tuple[Job, float]) -> dict[str, float]:
    return window_metrics(*item)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--minutes", type=float, default=60.0)
    ap.add_argument("--from-min", type=float, default=30.0)
    ap.add_argument("--health", default="pool")
    ap.add_argument("--p-post", default="post")
    ap.add_argument("--progress-min", type=float, default=None, help="im.progress_min (default: the robot's, off)")
    ap.add_argument("--configs", default=",".join(IM_CONFIG_NAMES), help="IM configurations (default: all six)")
    ap.add_argument("--out", default="out/sweep-window.json")
    args = ap.parse_args()
    base = load_robot()
    if args.progress_min is not None:
        base = dataclasses.replace(base, im=dataclasses.replace(base.im, progress_min=q16_from_float(args.progress_min)))
    names = args.configs.split(",")
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    jobs = [Job(c, with_im_config(base, c, args.p_post), ExperimentConfig(minutes=args.minutes, seed=s, health=args.health))
            for c in names for s in seeds]
    from concurrent.futures import ProcessPoolExecutor
    with ProcessPoolExecutor() as ex:
        runs = list(ex.map(_run, [(j, args.from_min * 60_000) for j in jobs]))
    by = {c: {r["seed"]: r for r in runs if r["config"] == c} for c in names}
    configs = {}
    for c, rs in by.items():
        cols = {k: np.array([r[k] for r in rs.values()]) for k in ("f", "H", "Nmax", "score")}
        configs[c] = {k: {"mean": float(v.mean()), "sd": float(v.std(ddof=1))} for k, v in cols.items()}
        configs[c]["score"]["se"] = float(cols["score"].std(ddof=1) / np.sqrt(len(rs)))
    ranking = rank(configs)
    lead = None
    if len(ranking) > 1:  # the leader's paired lead over the runner-up, seed by seed, as the sweep pairs them
        top = {c: {s: r["score"] for s, r in by[c].items()} for c in ranking[:2]}
        d = paired_against(top, ranking[1])[ranking[0]]
        lead = {"over": ranking[1], "mean": d["mean"], "se": d["se"], "resolved": d["resolved"]}
    out = {"seeds": args.seeds, "first_seed": args.first_seed, "minutes": args.minutes, "from_min": args.from_min,
           "health": args.health, "p_post": args.p_post, "progress_min": args.progress_min, "configs": configs,
           "ranking": ranking, "lead": lead, "runs": runs}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    for c in ranking:
        s = configs[c]
        print(f"{c:<15} f {s['f']['mean']:.3f}  H {s['H']['mean']:.3f}  Nmax {s['Nmax']['mean']:.2f}  "
              f"score {s['score']['mean']:.3f} ± {s['score']['se']:.3f} (SE)")
    if lead:
        print(f"{ranking[0]} leads {lead['over']} by {lead['mean']:+.3f} ± {lead['se']:.3f} (paired SE)")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
