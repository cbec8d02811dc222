"""Speed of the development loop (world and agent, in process): simulated time per CPU second.

    python bench/bench_run.py [--minutes 15] [--seeds 1,2,3] [--agents python,native]

Target: >= 3,000x real time in CPU time, i.e. 15 simulated minutes in <= 0.3 CPU-s. CPU time
(resource.getrusage), as other loads on the machine inflate wall time; the build of the
native runtime and the imports are outside the measured span. bench/bench_speed.py measures
it side by side with another checkout, with the whole commands.
"""

from __future__ import annotations

import argparse
import resource
import statistics
import time

from tinydsm.config.experiment import ExperimentConfig
from tinydsm.config.robot import load_robot
from tinydsm.experiments.development import Development

TARGET = 3000.0


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=15.0)
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--agents", default="python,native")
    args = ap.parse_args()
    robot = load_robot()
    for agent in args.agents.split(","):
        Development(robot, ExperimentConfig(minutes=0.1, seed=1), agent)  # builds what a first use builds
        speeds = []
        for seed in (int(s) for s in args.seeds.split(",")):
            dev = Development(robot, ExperimentConfig(minutes=args.minutes, seed=seed), agent)
            c0, t0 = _cpu(), time.perf_counter()
            rows = list(dev.rows())
            cpu, wall = _cpu() - c0, time.perf_counter() - t0
            sim = rows[-1]["t_end_ms"] / 1000
            speeds.append(sim / cpu)
            print(f"{agent} seed {seed}: {sim:6.1f} simulated s in {cpu:.3f} CPU-s ({wall:.3f} wall-s) = "
                  f"{sim / cpu:6,.0f}x real time in CPU ({len(rows)} steps)")
        print(f"{agent}: min {min(speeds):,.0f}x, median {statistics.median(speeds):,.0f}x real time in CPU; "
              f"target >= {TARGET:,.0f}x: {'met' if min(speeds) >= TARGET else 'NOT met'}")


if __name__ == "__main__":
    main()
