"""Cycles, instructions and stack of one DSM step on the Cortex-M0+, per selected skill.

    python bench/bench_target_step.py [--minutes 15] [--seeds 3] [--learners sa,q] [--top 12] [--check] [--json F]

For each learner, whole runs (seeds 1..N) replayed three ways (tinydsm/toolchain/step_costs.py:
every measured step is checked against the model), each ``dsm_replay_step`` call on the
target image measured: cycles min / median / max with libgcc's division (the bare image)
and with the Pico SDK's hardware divider charged (``sdk``, as on the device), the median
instruction count and the median time at the firmware's 125 MHz (sdk). Then the stack's painted mark
against -fstack-usage and the static bound, the image's flash, the issue's targets
(median <= 13,300 cycles for atomic and move skills, <= 40,000 for a MOVE SQUARE step,
flash <= 24 KB, stack <= 1 KiB) with the margin, and the self-cost profile of the sdk
runs: the functions that dominate a step. With ``--check`` the exit status is 1 when a cycle
median (sdk) or the stack misses its target (the flash target is the DSM core's, measured by
bench/bench_core_flash.py, not this whole image's), so a short run can guard them:
``--seeds 1 --minutes 15 --check``. ``--json F`` writes the figures printed (per learner: each
skill's libgcc and sdk cycles, the stack's mark, the self-cost profile's top) to F, so the docs
that quote them can be checked against a run (tests/test_results_target.py).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from tinydsm.toolchain.step_costs import step_costs, step_stack_bound
from tinydsm.toolchain.target import Target
from tinydsm.toolchain import target_build as tb
from tinydsm.config.robot import load_robot
from tinydsm.toolchain.elf import elf_sizes
from tinydsm.toolchain.stack_bound import stack_graph

CYCLE_TARGET, SEQUENCE_TARGET, FLASH_TARGET, STACK_TARGET = 13_300, 40_000, 24 * 1024, 1024
def _verdict(value: int, limit: int) -> str:
    return f"ok ({limit - value:+,} under)" if value <= limit else f"MISSED by {value - limit:,} ({value / limit:.2f}x)"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=15.0)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--learners", default="sa,q")
    ap.add_argument("--top", type=int, default=12)
    ap.add_argument("--check", action="store_true", help="exit 1 if a cycle median or the stack misses its target")
    ap.add_argument("--json", metavar="F", help="also write the figures to F")
    args = ap.parse_args()
    seeds = tuple(range(1, args.seeds + 1))
    missed: list[str] = []
    report: dict = {"seeds": args.seeds, "minutes": args.minutes, "learners": {}}
    for learner in args.learners.split(","):
        robot = load_robot().with_learner(learner)
        built = tb.build(robot)
        lib = step_costs(robot, seeds=seeds, minutes=args.minutes, divider="libgcc")
        sdk_target = Target(built.elf, divider="sdk")
        sdk_target.profile = {}
        sdk = step_costs(robot, seeds=seeds, minutes=args.minutes, target=sdk_target)
        print(f"\n== {learner}: {sdk.steps} steps ({len(seeds)} seeds x {args.minutes:g} min), every one identical "
              f"three ways ==")
        print(f"{'skill':<8} {'kind':<15} {'steps':>5} {'libgcc min/med/max':>24} {'sdk min/med/max':>24} "
              f"{'instr':>7} {'us@125':>7}  target")
        for spec in robot.skills:
            a, b = lib.of(spec.name), sdk.of(spec.name)
            if b is None:
                print(f"{spec.name:<8} {spec.kind:<15} {0:>5}  (never selected)")
                continue
            limit = SEQUENCE_TARGET if spec.kind == "sequence" else CYCLE_TARGET
            if b.median > limit:
                missed.append(f"{learner} {spec.name} median {b.median:,} > {limit:,}")
            print(f"{spec.name:<8} {spec.kind:<15} {b.steps:>5} {f'{a.min:,}/{a.median:,}/{a.max:,}':>24} "
                  f"{f'{b.min:,}/{b.median:,}/{b.max:,}':>24} {b.median_instructions:>7,} {b.median_us:>7.1f}  "
                  f"<= {limit:,}: {_verdict(b.median, limit)}")
        if sdk.stack_bytes > STACK_TARGET:
            missed.append(f"{learner} stack {sdk.stack_bytes} B > {STACK_TARGET} B")
        graph = stack_graph(built.elf)
        frames = tb.stack_usage(built)
        chain = ("dsm_replay_step", "{anonymous}::step_with", "tinydsm::agent_step")
        print(f"stack: painted mark {sdk.stack_bytes} B (<= {STACK_TARGET}: {_verdict(sdk.stack_bytes, STACK_TARGET)}); "
              f"static bound through dsm_io {step_stack_bound(built.elf)} B "
              f"(plain: {graph.bound('dsm_replay_step')}, indirect calls); -fstack-usage frames "
              + ", ".join(f"{n} {frames.get(n, '?')}" for n in chain))
        sizes = elf_sizes(built.elf)
        print(f"flash: {sizes.flash:,} B (text {sizes.text:,} + rodata {sizes.rodata:,} + data {sizes.data:,}; "
              f"the whole image, startup and mailbox included) <= {FLASH_TARGET:,}: {_verdict(sizes.flash, FLASH_TARGET)}")
        total = sum(c for _, c in sdk_target.profile.values())
        print(f"self cycles (sdk), top {args.top} of {total:,} over {sdk.steps} steps:")
        top = sorted(sdk_target.profile.items(), key=lambda kv: -kv[1][1])[:args.top]
        for name, (ins, cyc) in top:
            print(f"  {cyc / total:6.1%} {cyc // max(sdk.steps, 1):>7,} cyc/step {ins // max(sdk.steps, 1):>7,} "
                  f"instr/step  {name}")
        report["learners"][learner] = {
            "steps": sdk.steps, "stack_bytes": sdk.stack_bytes, "flash_bytes": sizes.flash,
            "skills": [{"kind": spec.kind, "libgcc": lib.of(spec.name).as_json(), "sdk": sdk.of(spec.name).as_json()}
                       for spec in robot.skills if sdk.of(spec.name) is not None],
            "profile_cycles": total,
            "profile_top": [{"function": n, "cycles": cyc, "instructions": ins} for n, (ins, cyc) in top]}
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(report, indent=1) + "\n")
    if args.check:
        print("check: " + ("; ".join(missed) if missed else "every cycle median and the stack within target"))
        return 1 if missed else 0
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
