"""Wall time of the IM sweep: 6 configurations x 10 seeds of 30 simulated minutes (the sweep default).

    python bench/bench_sweep.py [--seeds 10] [--workers N]

Target: <= 2 minutes on a 2-core machine.
"""

from __future__ import annotations

import argparse
import os
import time

from tinydsm.config import ExperimentConfig, load_robot
from tinydsm.experiments import Job, run_jobs
from tinydsm.paper import IM_CONFIG_NAMES, with_im_config


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--minutes", type=float, default=30.0)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    robot = load_robot()
    jobs = [Job(c, with_im_config(robot, c), ExperimentConfig(minutes=args.minutes, seed=s))
            for c in IM_CONFIG_NAMES for s in range(1, args.seeds + 1)]
    t0 = time.perf_counter()
    run_jobs(jobs, args.workers)
    wall = time.perf_counter() - t0
    print(f"sweep: {len(jobs)} runs of {args.minutes:g} simulated min on {args.workers} workers "
          f"in {wall:.1f} s wall ({wall / len(jobs):.2f} s per run)")


if __name__ == "__main__":
    main()
