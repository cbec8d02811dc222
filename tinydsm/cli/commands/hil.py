"""``tinydsm hil``: the generated firmware run closed loop in an emulated RP2040 against the
world, compared with the model after every step (tinydsm/hil/)."""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

from tinydsm.config.experiment import DEFAULT_MINUTES, DEFAULT_SEED, MAX_MINUTES, load_experiment
from tinydsm.experiments.development import has_masterable_skills, step_row
from tinydsm.experiments.metrics import SelectionTracker
from tinydsm.experiments.paper import figures
from tinydsm.experiments.plots import plot_development
from tinydsm.experiments.summary import format_summary, summarise
from tinydsm.hil.faults import LinkFaults
from tinydsm.model.errors import UsageError
from tinydsm.model.fixed import q16_to_float
from tinydsm.sim.defaults import DEFAULT_RATE_HZ

from .common import add_config, add_learner, add_out, check_counts, check_frame_rate, check_out, output_folder, progress, \
    robot_from, write_json, write_jsonl

__all__ = ["add_arguments", "run", "FILES"]


#: Every file the command may write into --out (commands/common.py output_folder).
FILES = ("trace.jsonl", "summary.json", "development.png")


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_config(p)
    add_learner(p)
    p.add_argument("--seed", type=int, metavar="N",
                   help=f"random seed, 0 to 2**64 - 1 (default {DEFAULT_SEED}); the firmware is built with it")
    p.add_argument("--minutes", type=float, metavar="M",
                   help=f"emulated minutes, at most {MAX_MINUTES:g} (default {DEFAULT_MINUTES:g})")
    fw = p.add_mutually_exclusive_group()
    fw.add_argument("--firmware", metavar="DIR",
                    help="a built firmware: its ELF, or the folder it is in (default: build the config's with "
                         "PICO_SDK_PATH, cached)")
    fw.add_argument("--test-firmware", action="store_true",
                    help="the bare test firmware (tinydsm/toolchain/testfw/: no SDK, no bootrom)")
    p.add_argument("--bootrom", metavar="F",
                   help="the RP2040 B1 bootrom, raw 16 KiB or rp2040js's demo/bootrom.ts (default: RP2040_BOOTROM)")
    p.add_argument("--rate", type=int, default=DEFAULT_RATE_HZ, metavar="HZ",
                   help=f"camera frames per second (default {DEFAULT_RATE_HZ})")
    p.add_argument("--link-faults", type=float, default=LinkFaults.rate, metavar="RATE",  # faults.py is light
                   help=f"per byte, each of noise, a bit flip and a drop, in [0, 0.5) (e.g. 0.01; default: "
                        f"{LinkFaults.rate:g}, a clean link)")
    p.add_argument("--link-silence", metavar="AT,SECONDS", help="the link carries nothing from AT s for SECONDS")
    p.add_argument("--link-burst", type=float, metavar="AT", help="an unpaced burst of noise at AT s (FIFO overrun)")
    p.add_argument("--model-only", action="store_true",
                   help="compare with the Python model only (default: also the host C++ and the unicorn image)")
    add_out(p, "out/hil")


def _elf_of(path: str) -> Path:
    if not path:  # Path("") is the current folder, searched for ELFs: refused, as every empty path is
        raise UsageError("--firmware", path, "must name a firmware ELF or the folder it is in")
    p = Path(path)
    if p.is_dir():
        elves = sorted(p.rglob("*_firmware.elf")) or sorted(p.rglob("*.elf"))
        if not elves:
            raise UsageError("--firmware", path, "holds no .elf: build the generated project first")
        if len(elves) > 1:  # another robot's build beside it: which one runs must not be a guess
            shown = ", ".join(str(e.relative_to(p)) for e in elves[:4]) + (", ..." if len(elves) > 4 else "")
            raise UsageError("--firmware", path, f"holds {len(elves)} firmware ELFs ({shown}): name the one to run")
        return elves[0]
    if not p.exists():
        raise UsageError("--firmware", path, "does not exist")
    if not p.is_file():  # a FIFO or a device: no ELF, and it would be waited on or read forever
        raise UsageError("--firmware", path, "is not a regular file (the build's *_firmware.elf)")
    return p


def _silence(text: str | None, run_s: float) -> tuple[float, float] | None:
    if text is None:
        return None
    try:
        at, length = (float(v) for v in text.split(","))
    except ValueError:
        raise UsageError("--link-silence", text, "must be AT,SECONDS (two numbers)") from None
    if not (at >= 0 and length > 0):
        raise UsageError("--link-silence", text, "needs AT >= 0 and SECONDS > 0")
    if not at < run_s:  # a fault asked for must happen: past the run's end it would not
        raise UsageError("--link-silence", text, f"starts at or after the run's end ({run_s:g} emulated s)")
    return at, length


def _burst(at: float | None, run_s: float) -> float | None:
    if at is not None and not 0 <= at < run_s:  # nan too: it would burst at once
        raise UsageError("--link-burst", at, f"must be in [0, {run_s:g}) emulated s: within the run")
    return at


def _awake_text(steps: list[dict], ns_per_cycle: int) -> str:
    """The core's awake time per step (what the firmware computed: step line to step line, its
    sleeps left out), in ms and cycles, beside the paper's time of a learning step."""
    low, high = figures()["results"]["step_time_ms"]
    awake_ns = [r["firmware"]["awake_us"] * 1e3 for r in steps]
    if not awake_ns:  # the first step diverged before it completed
        return "no step completed, so no awake time per step"
    median, top = statistics.median(awake_ns), max(awake_ns)
    return (f"awake per step {median / 1e6:.3f} ms median, {top / 1e6:.3f} ms max ({median / ns_per_cycle:,.0f} and "
            f"{top / ns_per_cycle:,.0f} cycles at {1e3 / ns_per_cycle:g} MHz), against the paper's {low} to {high} ms "
            "a learning step")


def _corrupt_text(count: int, step: int, got, sent) -> str:
    """The frames the firmware's parser accepted that the camera never sent (docs/hil.md: the
    count must stay 0), and the first of them."""
    was = "the camera sent no frame of that seq" if sent is None else \
        f"the camera sent (x, y, psi) = ({sent.x}, {sent.y}, {sent.psi})"
    return (f"corrupt frames accepted: {count:,} (must be 0: the link let a pose the camera did not send reach "
            f"the DSM); the first in step {step}: seq {got.seq}, (x, y, psi) = ({got.x}, {got.y}, {got.psi}), {was}")


def run(args: argparse.Namespace) -> int:
    from tinydsm.toolchain import testfw
    from tinydsm.hil.bridge import load_bootrom, why_unavailable
    from tinydsm.hil.lockstep import Hil
    from tinydsm.toolchain.sdk_build import build
    from tinydsm.link.session import timeout_row
    from tinydsm.toolchain.verify import HOST, TARGET

    check_counts(args)
    if args.test_firmware and args.bootrom is not None:  # it would do nothing: refused, not ignored
        raise UsageError("--bootrom", args.bootrom, "goes with the SDK firmware only: --test-firmware runs without one")
    robot = robot_from(args, develops=True)
    experiment = load_experiment(None, minutes=args.minutes, seed=args.seed)
    if not 0.0 <= args.link_faults < 0.5:
        raise UsageError("--link-faults", args.link_faults, "must be in [0, 0.5)")
    check_frame_rate(args.rate, robot.pins.baud)
    run_s = experiment.duration_ms / 1000
    faults = LinkFaults(args.link_faults, experiment.seed, _silence(args.link_silence, run_s),
                        _burst(args.link_burst, run_s))
    check_out(args.out, files=FILES)  # before the firmware is built, not after the run
    why = why_unavailable()
    if why is not None:  # node or rp2040js (or the variable naming it): no option the user gave
        raise UsageError("emulator", None, why)
    if args.test_firmware:
        from tinydsm.toolchain.native_build import build_errors

        with build_errors():  # no ARM compiler: one line, as the target image's build says it
            elf = testfw.build(robot, experiment.seed)
        bootrom, entry = None, "vectors"
    else:
        # an empty --bootrom is refused by load_bootrom, not taken for no --bootrom; an empty variable is unset
        rom = args.bootrom if args.bootrom is not None else os.environ.get("RP2040_BOOTROM") or None
        if rom is None:
            raise UsageError("--bootrom", None, "the SDK firmware needs the RP2040 B1 bootrom: give --bootrom F or "
                                                "set RP2040_BOOTROM (docs/hil.md says where it is published)")
        bootrom = load_bootrom(rom, "--bootrom" if args.bootrom is not None else "RP2040_BOOTROM")
        elf = _elf_of(args.firmware) if args.firmware is not None else build(robot, experiment.seed)
        entry = "boot2"
    sides = () if args.model_only else (HOST, TARGET)
    rows: list[dict] = []
    wall0 = time.perf_counter()
    with Hil(robot, experiment, elf, bootrom=bootrom, entry=entry, faults=faults, rate_hz=args.rate,
             sides=sides) as run, output_folder(args.out, "hil", FILES) as stage:
        tracker = SelectionTracker(run.agent.kg.n, experiment.health)
        thresholds = [q16_to_float(s.f_threshold) for s in robot.skills]
        with progress(experiment.minutes, f"hil seed {experiment.seed}") as bar:
            for st in run.steps():
                bar.update(st.t_end_ns / 60e9 - bar.n)
                fw = {"line": st.line.tag, "t_ns": st.t0_ns, "t_end_ns": st.t_end_ns, "awake_us": st.awake_ns / 1e3,
                      "accepted": len(st.accepted), "pins": st.motions}
                if st.result is None:
                    rows.append({**timeout_row(st.line["step"], st.t0_ns // 1_000_000, st.t_end_ns // 1_000_000,
                                               len(st.accepted), st.events), "firmware": fw})
                    continue
                row = step_row(run.agent, tracker, thresholds, st.result, t0=st.t0_ns // 1_000_000,
                               t_end=st.t_end_ns // 1_000_000, events=st.events,
                               true_pose=list(run.camera.world.true_pose()), payload_g=run.camera.world.payload_g)
                row["firmware"] = fw
                rows.append(row)
        wall = time.perf_counter() - wall0
        steps = [r for r in rows if "selected" in r]
        if not steps and run.divergence is None:
            # a run that compared nothing proves nothing: a result, not bad input (exit 1, as
            # `tinydsm link` ends a silent link); nothing staged: nothing written
            timeouts = run.counts["timeouts"]
            why = (f", only {timeouts} timeout line{'s' if timeouts != 1 else ''} (no pose within its "
                   f"{robot.firmware.link_timeout_ms:,} ms link timeout)") if timeouts else ""
            print(f"tinydsm hil: no step completed in {run.now_ns / 1e9:.1f} emulated s (--minutes "
                  f"{experiment.minutes:g}): the firmware printed no step line{why}; nothing was compared, "
                  "nothing written", file=sys.stderr)
            return 1
        write_jsonl(stage / "trace.jsonl", rows)
        summary = summarise(robot, steps, seed=experiment.seed, minutes=experiment.minutes, health=experiment.health)
        per_skill: dict[str, list[float]] = {}
        for r in steps:
            per_skill.setdefault(r["selected"], []).append(r["firmware"]["awake_us"] / 1e3)
        report = {
            "identical": run.divergence is None, "steps": len(steps), "timeouts": run.counts["timeouts"],
            "sides": ["Python", *sides, "firmware"], "firmware": str(elf), "emulated_s": run.now_ns / 1e9,
            "wall_s": wall, "emulated_per_wall": run.now_ns / 1e9 / wall if wall else None,
            "asleep_share": run.asleep_share, "link": run.counts, "faults": faults.counts,
            "awake_ms_per_step": {k: {"steps": len(v), "median": statistics.median(v), "max": max(v)}
                                  for k, v in sorted(per_skill.items())},
            "divergence": None if run.divergence is None else run.divergence.line(),
        }
        write_json(stage / "summary.json", {**summary.to_json(), "hil": report})
        if steps:
            plot_development(steps, [s.name for s in robot.skills], stage / "development.png",
                             f"{robot.name} in the loop: {robot.learner.kind}, seed {experiment.seed}",
                             f_threshold=q16_to_float(robot.im.f_threshold))
    print(format_summary(summary, "hil", clock="emulated"))
    # the conversions the light world answered, for a body with a sensor on an ADC pin
    adc = f", ADC reads {run.counts['adc_reads']:,}" if run.camera.adc_sensor else ""
    print(f"emulated {run.now_ns / 1e9:.1f} s in {wall:.1f} s wall ({report['emulated_per_wall']:.1f}x), core asleep "
          f"{100 * run.asleep_share:.2f} %; frames sent {run.counts['frames_sent']:,}, accepted "
          f"{run.counts['frames_accepted']:,}, corrupt accepted {run.counts['corrupt_accepted']:,}, link timeouts "
          f"{run.counts['timeouts']:,}, FIFO overruns {run.counts['rx_dropped']:,} B, reversed stop pulses "
          f"{run.counts['reversed_tails']:,}{adc}")
    what = ("the bare test firmware" if args.test_firmware else "--firmware" if args.firmware is not None
            else f"the Pico SDK build of {robot.name}, seed {experiment.seed}")
    print(f"firmware: {elf} ({what}); {_awake_text(steps, run.bridge.ns_per_cycle)}")
    if run.divergence is not None:
        print(run.divergence.line())
        return 1
    if run.first_corrupt is not None:  # a corrupt pose reached the DSM: every side agreeing on it proves nothing
        print(_corrupt_text(run.counts["corrupt_accepted"], *run.first_corrupt))
        return 1
    print(f"identical: {len(steps):,} steps ({' = '.join(report['sides'])}), {run.image_bytes:,}-byte image")
    return 0
