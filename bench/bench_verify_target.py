"""Three-way lockstep over whole runs: Python, the host build and the Cortex-M0+ image.

    python bench/bench_verify_target.py [--minutes 15] [--seeds 10] [--learners sa,q] [--json F]
    python bench/bench_verify_target.py --configs examples/led-robot.toml,examples/millirobot-led.toml --learners sa

For each learner and seed, ``tinydsm.toolchain.verify.lockstep`` with the target: the Python agent
develops in the world, the host build (cffi) and the target image (unicorn) replay every
step's packets, and all three images, results and actions are compared after every step.
Prints each run's steps and the total steps compared; exits 1 at the first divergence.
``--json F`` writes each learner's steps per seed to F (tests/test_results_target.py).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from tinydsm.toolchain.target_agent import target_for
from tinydsm.config.robot import load_robot
from tinydsm.toolchain.native import module_for
from tinydsm.toolchain.verify import lockstep


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=15.0)
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--learners", default="sa,q")
    ap.add_argument("--configs", default="", help="robot configs, comma-separated (default: the built-in robot)")
    ap.add_argument("--json", metavar="F", help="also write the steps of every run to F")
    args = ap.parse_args()
    total, start = 0, time.perf_counter()
    report: dict = {"minutes": args.minutes, "seeds": args.seeds, "runs": {}}
    configs = [c for c in args.configs.split(",") if c] or [None]
    for config, learner in ((c, k) for c in configs for k in args.learners.split(",")):
        robot = load_robot(config).with_learner(learner)
        if config is not None:
            learner = f"{robot.name} {learner}"
        module, target = module_for(robot), target_for(robot)
        steps, report["runs"][learner] = 0, {}
        for seed in range(1, args.seeds + 1):
            t0 = time.perf_counter()
            run = lockstep(robot, seed, args.minutes, module=module, target=target)
            if run.divergence is not None:
                print(f"{learner} seed {seed}: {run.divergence.line()}", file=sys.stderr)
                return 1
            steps += run.steps
            report["runs"][learner][str(seed)] = run.steps
            print(f"{learner} seed {seed:2d}: identical, {run.steps} steps ({time.perf_counter() - t0:.1f} s)",
                  flush=True)
        print(f"{learner}: {steps} steps identical three ways over {args.seeds} seeds x {args.minutes:g} min")
        total += steps
    print(f"total: {total} steps compared three ways, every image identical "
          f"({time.perf_counter() - start:.0f} s)")
    report["wall_s"] = round(time.perf_counter() - start, 1)
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(report, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
