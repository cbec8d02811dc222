"""CPU and wall time of the IM sweep: 6 configurations x 10 seeds of 30 simulated minutes (the sweep default).

    python bench/bench_sweep.py [--seeds 10] [--workers N] [--agent python]

Target: <= 40 CPU-s (user + system of this process and its workers, resource.getrusage), so
at most 20 s of wall time on 2 idle cores. CPU time, as other loads on the machine inflate
wall time. This runs the runs alone; bench/bench_speed.py times the whole ``tinydsm sweep``.
"""

from __future__ import annotations

import argparse
import os
import resource
import time

from tinydsm.config.experiment import ExperimentConfig
from tinydsm.config.robot import load_robot
from tinydsm.experiments.jobs import Job, run_jobs
from tinydsm.experiments.paper import IM_CONFIG_NAMES, with_im_config

TARGET_CPU_S = 40.0


def _cpu() -> float:
    return sum(r.ru_utime + r.ru_stime for r in (resource.getrusage(resource.RUSAGE_SELF),
                                                  resource.getrusage(resource.RUSAGE_CHILDREN)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--minutes", type=float, default=30.0)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--agent", default="python")
    args = ap.parse_args()
    robot = load_robot()
    jobs = [Job(c, with_im_config(robot, c), ExperimentConfig(minutes=args.minutes, seed=s), args.agent)
            for c in IM_CONFIG_NAMES for s in range(1, args.seeds + 1)]
    c0, t0 = _cpu(), time.perf_counter()
    run_jobs(jobs, args.workers)
    wall, cpu = time.perf_counter() - t0, _cpu() - c0
    print(f"sweep: {len(jobs)} runs of {args.minutes:g} simulated min on {args.workers} workers in {cpu:.1f} CPU-s "
          f"({wall:.1f} wall-s, {cpu / len(jobs):.2f} CPU-s per run); target <= {TARGET_CPU_S:g} CPU-s: "
          f"{'met' if cpu <= TARGET_CPU_S else 'NOT met'}")


if __name__ == "__main__":
    main()
