"""Skills written in the skill language, Python against C++: drawn written robots in lockstep.

    python bench/bench_verify_written.py [--configs 200] [--minutes 0.5] [--first-seed 1] [--draw written|lighting] [--json F]

Each config is tests/csrc/written_configs.py's draw for one seed (the written millirobot with
its atomic skills' fitness terms, learned ranges, constants and tau drawn, and the move skills'
targets; with --draw lighting, a lighting robot with LB's and DARK's fitness terms over (b, db)
drawn, developed in the test double of an LED, tests/led_world.py), admitted by the config; each is built (one native
runtime per config, with its skills' fitness and A generated as straight-line code, dsm_skills.cpp) and run for
--minutes in lockstep, the images compared after every step. Prints
one line per config that diverges and the totals; ``--json F`` writes each config's steps and
verdict to F (tests/test_results_written.py).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.csrc.written_configs import draw_lighting, draw_written, world_of  # noqa: E402
from tinydsm.toolchain.verify import lockstep  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configs", type=int, default=200)
    ap.add_argument("--minutes", type=float, default=0.5)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--draw", choices=("written", "lighting"), default="written")
    ap.add_argument("--json", metavar="F", help="also write every config's steps to F")
    args = ap.parse_args()
    runs: dict[str, dict] = {}
    draw = draw_written if args.draw == "written" else draw_lighting
    t0, steps, bad = time.monotonic(), 0, 0
    for seed in range(args.first_seed, args.first_seed + args.configs):
        robot = draw(seed)
        run = lockstep(robot, 1, args.minutes, world=world_of(robot, 1))
        steps += run.steps
        runs[str(seed)] = {"steps": run.steps, "identical": run.divergence is None}
        if run.divergence is not None:
            bad += 1
            print(f"config {seed}: diverged: {run.divergence}")
    verdict = "identical" if bad == 0 else f"{bad} diverged"
    print(f"{verdict}: {args.configs} drawn {args.draw} configs (seeds {args.first_seed}..{args.first_seed + args.configs - 1}), "
          f"{steps} steps in all, {args.minutes:g} min each, {time.monotonic() - t0:.0f} s")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps({"draw": args.draw, "configs": args.configs, "first_seed": args.first_seed,
                                               "minutes": args.minutes, "steps": steps, "diverged": bad,
                                               "runs": runs}, indent=1) + "\n")
    return 0 if bad == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
