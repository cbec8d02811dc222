"""The generated firmware in the loop: whole developments in rp2040js, compared four ways.

    PICO_SDK_PATH=... RP2040_BOOTROM=... .venv/bin/python bench/bench_hil.py [--minutes 15]
        [--seeds 3] [--learners sa,q] [--configs F,F] [--workers 2] [--test-firmware] [--model-only]
        [--json F]

For each config, learner and seed, ``tinydsm hil``'s lockstep (tinydsm/hil/lockstep.py): the
Pico SDK build of the robot (the built-in one by default; ``--configs`` the lighting robots
of examples/, say, whose ADC reads the light world answers) (or, with --test-firmware or without an SDK and a bootrom, the
bare test firmware) runs in the emulated RP2040 against the world, and after every step its
DSM image, decisions and pins are compared with the Python model's, the host C++ build's and
the unicorn Cortex-M0+ image's. Prints per run: the steps compared, identical or the first
divergence, E reached and when, the emulated-to-wall ratio, the share of emulated time the core
sleeps and the link's counts; then per learner and skill the firmware's loop time per step on
the emulated clock (the core awake from one step line to the next: the DSM step, the SDK's
divider and ROM routines, the log lines and the link's interrupts). Wall times are the machine's:
other load slows them; the CPU time (this process and its Node emulator) does not depend on it.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from tinydsm.hil import bridge
from tinydsm.toolchain import testfw  # noqa: E402
from tinydsm.hil.lockstep import Hil  # noqa: E402
from tinydsm.config.experiment import ExperimentConfig  # noqa: E402
from tinydsm.config.robot import load_robot  # noqa: E402
from tinydsm.model.fixed import q16_to_float  # noqa: E402
from tinydsm.experiments.metrics import experience  # noqa: E402
from tinydsm.toolchain.verify import HOST, TARGET  # noqa: E402


def one(job: tuple[str, int, float, bool, bool, str | None]) -> dict:
    learner, seed, minutes, sdk, model_only, config = job
    robot = load_robot(config).with_learner(learner)
    exp = ExperimentConfig(minutes=minutes, seed=seed)
    if sdk:
        from tinydsm.toolchain.sdk_build import build

        elf, rom, entry = build(robot, seed), bridge.load_bootrom(os.environ["RP2040_BOOTROM"]), "boot2"
    else:
        elf, rom, entry = testfw.build(robot, seed), None, "vectors"
    thresholds = [q16_to_float(s.f_threshold) for s in robot.skills]
    t0, cpu0 = time.perf_counter(), time.process_time()
    node0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    awake: dict[str, list[float]] = {}
    steps, e_max, e5_at, scalars = 0, 0, None, 0
    with Hil(robot, exp, elf, bootrom=rom, entry=entry, sides=() if model_only else (HOST, TARGET)) as h:
        for st in h.steps():
            if st.result is None:
                continue
            steps += 1
            scalars += len(st.scalars)
            name = h.agent.kg.names[st.result.selected]
            awake.setdefault(name, []).append(st.awake_ns / 1e6)
            pool = h.agent.kg.members(st.result.pool)
            fit = [q16_to_float(h.agent.fitness_of(i)) for i in range(h.agent.kg.n)]
            e = experience(fit, thresholds, pool)
            e_max = max(e_max, e)
            if e == len(robot.skills) and e5_at is None:
                e5_at = st.t_end_ns / 60e9
    node = resource.getrusage(resource.RUSAGE_CHILDREN)  # the emulator, reaped when Hil closed it
    wall = time.perf_counter() - t0
    cpu = time.process_time() - cpu0 + (node.ru_utime - node0.ru_utime) + (node.ru_stime - node0.ru_stime)
    # step_scalars: the scalar packets the steps with a result took (a timed-out step's are left out);
    # link.adc_reads: every ADC conversion the light world answered, the figure docs/hil.md quotes
    return {"robot": robot.name, "config": config, "skills": len(robot.skills), "step_scalars": scalars,
            "learner": learner, "seed": seed, "steps": steps, "identical": h.divergence is None,
            "divergence": None if h.divergence is None else h.divergence.line(), "E": e_max, "E5_min": e5_at,
            "emulated_s": h.now_ns / 1e9, "wall_s": wall, "cpu_s": cpu, "asleep": h.asleep_share, "link": h.counts,
            "awake_ms": awake, "firmware": "sdk" if sdk else "test"}


#: docs/target.md's order of the skills in the loop-time table.
SKILL_ORDER = ("AML", "AMA", "ML", "MA", "MS")


def run_row(r: dict) -> str:
    """A run's row of docs/hil.md's bench table (tests/hil/test_bench_docs.py checks them)."""
    e5 = "-" if r["E5_min"] is None else f"{r['E5_min']:.2f} min"
    return (f"| {r['learner'].upper()}, seed {r['seed']} | {r['steps']:,} | {'yes' if r['identical'] else 'no'} "
            f"| {r['E']} | {e5} | {r['emulated_s']:.0f} | {r['wall_s']:.0f} | {r['emulated_s'] / r['wall_s']:.1f} "
            f"| {r['cpu_s']:.0f} | {r['emulated_s'] / r['cpu_s']:.1f} | {100 * r['asleep']:.3f} % "
            f"| {r['link']['frames_accepted']:,} | {r['link']['timeouts']} |")


def light_row(r: dict) -> str:
    """A run's row of docs/hil.md's table of the lighting robots (test_bench_docs.py checks them)."""
    e_all = "-" if r["E5_min"] is None else f"{r['E5_min']:.2f} min"
    return (f"| {r['robot']}, {r['learner'].upper()}, seed {r['seed']} | {r['steps']:,} "
            f"| {'yes' if r['identical'] else 'no'} | {r['E']} of {r['skills']} | {e_all} | {r['emulated_s']:.0f} "
            f"| {r['wall_s']:.0f} | {r['emulated_s'] / r['wall_s']:.1f} | {r['cpu_s']:.0f} "
            f"| {100 * r['asleep']:.3f} % | {r['link']['adc_reads']:,} | {r['link']['frames_accepted']:,} "
            f"| {r['link']['timeouts']} |")


def loop_rows(runs: list[dict]) -> list[str]:
    """docs/target.md's loop-time rows, up to its last column (the DSM step alone, bench_target_step)."""
    rows = []
    for lr in dict.fromkeys(r["learner"] for r in runs):
        merged: dict[str, list[float]] = {}
        for r in runs:
            if r["learner"] == lr:
                for k, v in r["awake_ms"].items():
                    merged.setdefault(k, []).extend(v)
        for k in sorted(merged, key=lambda n: SKILL_ORDER.index(n) if n in SKILL_ORDER else len(SKILL_ORDER)):
            v = merged[k]
            rows.append(f"| {lr.upper()} | {k} | {len(v):,} | {min(v):.3f} / {statistics.median(v):.3f} / {max(v):.3f} |")
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=15.0)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--learners", default="sa,q")
    ap.add_argument("--configs", help="robot configs, comma-separated (default: the built-in robot)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--test-firmware", action="store_true")
    ap.add_argument("--model-only", action="store_true", help="compare with the Python model only")
    ap.add_argument("--json", metavar="F", help="write the runs as JSON too")
    args = ap.parse_args()
    why = bridge.why_unavailable()
    if why is not None:
        sys.exit(f"bench_hil: {why}")
    sdk = not args.test_firmware and bool(os.environ.get("PICO_SDK_PATH")) and bool(os.environ.get("RP2040_BOOTROM"))
    print(f"firmware: {'the Pico SDK build' if sdk else 'the bare test firmware'}; compared with "
          f"{'the model' if args.model_only else 'the model, the host C++ and the unicorn image'}")
    configs = args.configs.split(",") if args.configs else [None]
    jobs = [(lr, s, args.minutes, sdk, args.model_only, c) for c in configs for lr in args.learners.split(",")
            for s in range(1, args.seeds + 1)]
    if sdk:  # build each seed's firmware once, before the workers race for it
        from tinydsm.toolchain.sdk_build import build

        for lr, s, *_, c in jobs:
            build(load_robot(c).with_learner(lr), s)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as ex:
        runs = list(ex.map(one, jobs))
    total = time.perf_counter() - t0
    print(f"{'robot':<16} {'run':<8} {'steps':>5} {'same':>5} {'E':>5} {'E=all at':>8} {'emu s':>6} {'wall s':>7} "
          f"{'emu/wall':>8} {'cpu s':>6} {'emu/cpu':>7} {'asleep':>8} {'adc':>6} {'frames':>7} {'timeouts':>8}")
    for r in runs:
        e5 = "-" if r["E5_min"] is None else f"{r['E5_min']:.2f}"
        print(f"{r['robot']:<16} {r['learner']} s{r['seed']:<4} {r['steps']:>5} {'yes' if r['identical'] else 'NO':>5} "
              f"{r['E']:>2}/{r['skills']:<2} {e5:>8} {r['emulated_s']:>6.0f} {r['wall_s']:>7.0f} "
              f"{r['emulated_s'] / r['wall_s']:>8.2f} {r['cpu_s']:>6.0f} {r['emulated_s'] / r['cpu_s']:>7.2f} "
              f"{100 * r['asleep']:>7.3f}% {r['link']['adc_reads']:>6} {r['link']['frames_accepted']:>7} "
              f"{r['link']['timeouts']:>8}")
        if r["divergence"]:
            print("   ", r["divergence"])
    print(f"all {len(runs)} runs in {total:.0f} s wall on {args.workers} workers; "
          f"{sum(r['steps'] for r in runs)} steps, {'every one identical' if all(r['identical'] for r in runs) else 'DIVERGED'}")
    print("\nthe firmware's loop time per step, emulated clock (ms awake from step line to step line):")
    print(f"{'robot':<16} {'learner':<7} {'skill':<5} {'steps':>5} {'min':>7} {'median':>7} {'max':>7}")
    for rb in dict.fromkeys(r["robot"] for r in runs):
        for lr in args.learners.split(","):
            merged: dict[str, list[float]] = {}
            for r in runs:
                if r["learner"] == lr and r["robot"] == rb:
                    for k, v in r["awake_ms"].items():
                        merged.setdefault(k, []).extend(v)
            for k, v in merged.items():
                print(f"{rb:<16} {lr:<7} {k:<5} {len(v):>5} {min(v):>7.3f} {statistics.median(v):>7.3f} "
                      f"{max(v):>7.3f}")
    if args.json:
        Path(args.json).write_text(json.dumps(runs, indent=1))


if __name__ == "__main__":
    main()
