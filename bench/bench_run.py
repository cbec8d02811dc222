"""Speed of the default development run: simulated seconds per wall second.

    python bench/bench_run.py [--minutes 15] [--seeds 1,2,3]

Target: >= 300x real time, i.e. 15 simulated minutes in <= 3 s.
"""

from __future__ import annotations

import argparse
import time

from tinydsm.config import ExperimentConfig, load_robot
from tinydsm.development import develop


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=15.0)
    ap.add_argument("--seeds", default="1,2,3")
    args = ap.parse_args()
    robot = load_robot()
    for seed in (int(s) for s in args.seeds.split(",")):
        t0 = time.perf_counter()
        rows = list(develop(robot, ExperimentConfig(minutes=args.minutes, seed=seed)))
        wall = time.perf_counter() - t0
        sim = rows[-1]["t_end_ms"] / 1000
        print(f"seed {seed}: {sim:7.1f} simulated s in {wall:5.2f} wall s = {sim / wall:6.0f}x real time "
              f"({len(rows)} interactions, {1000 * wall / len(rows):.2f} ms each)")


if __name__ == "__main__":
    main()
