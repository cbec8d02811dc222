"""``tinydsm verify`` over whole runs: every case of tinydsm.experiments.verify_cases, 10 seeds each.

    python bench/bench_verify.py [--seeds 10] [--cases NAME,NAME]

Prints, per case, the steps compared and whether every image, result and action was
identical; then the total. 15-minute runs (the 1,000-skill robot: 5 minutes).
"""

from __future__ import annotations

import argparse
import time

from tinydsm.toolchain.native import module_for
from tinydsm.toolchain.verify import lockstep
from tinydsm.experiments.verify_cases import CASES


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--cases", default=None, help="comma-separated case names (default: all)")
    args = ap.parse_args()
    chosen = [c for c in CASES if args.cases is None or c.name in args.cases.split(",")]
    total = runs = 0
    t0 = time.perf_counter()
    for case in chosen:
        robot = case.robot()
        module = module_for(robot)
        steps, bad = 0, []
        for seed in range(1, args.seeds + 1):
            r = lockstep(robot, seed, case.minutes, case.events, module=module)
            steps += r.steps
            runs += 1
            if r.divergence is not None:
                bad.append(f"seed {seed}: {r.divergence.line()}")
        total += steps
        print(f"{case.name:22s} {args.seeds} seeds x {case.minutes:g} min: {steps:7,} steps "
              + ("identical" if not bad else "DIVERGED " + "; ".join(bad)), flush=True)
    print(f"total: {total:,} steps in {runs} runs, {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
