"""The flash snapshot store's costs and the learning a power cut costs (docs/persistence.md).

    python bench/bench_persist.py [--seeds 10] [--cuts 20] [--wear-seeds 3] [--json]

Prints, for the built-in robot:
- the store: its flash bytes, its code bytes on the Cortex-M0+ and its RAM (dsm_persist and
  the deepest stack of a boot or a save, measured on the unicorn target; skipped without the
  ARM compiler);
- wear, from 60-minute developments with no cut: snapshots, bytes programmed and sectors
  erased per hour, and the years until a sector reaches the W25Q16JV's 100,000 erase cycles at
  one development hour a day (goal: >= 10), and the sizing behind the default 4 sectors: the
  same developments in stores of 2 and 3 sectors;
- the time interrupts are off, from the datasheet's typical 45 ms per sector erase and 0.4 ms
  per page program, and what the pose link's UART FIFO holds meanwhile;
- ``tinydsm run --power-cuts N`` on ``--seeds`` seeds: whether each completes development
  (E = 5), how long past its 15 minutes it went on for its cuts, and the delay against the
  uninterrupted run of the same seed.

It exits with status 1 when a figure misses what the store was sized for: the years to
endurance under WEAR_GOAL_YEARS, a development hour's snapshots over DESIGN_SNAPSHOTS_PER_HOUR,
a power-cut run with fewer cuts than asked, or one that does not complete.
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import json
import statistics
import sys
import time

from tinydsm.model.agent import Agent
from tinydsm.model.params import DESIGN_SNAPSHOTS_PER_HOUR, ERASE_CYCLES, FLASH_BYTES, WEAR_GOAL_YEARS
from tinydsm.config.experiment import ExperimentConfig
from tinydsm.config.robot import load_robot
from tinydsm.experiments.development import Development
from tinydsm.protocol.frame import FRAME_BYTES  # a pose frame on the link, its delimiters included
from tinydsm.model.persist import PAGE, SECTOR, robot_geometry
from tinydsm.experiments.power_cuts import PowerCutRun, completed_ms

#: W25Q16JV datasheet, typical: a 4 KiB sector erase, a 256-byte page program.
ERASE_MS, PROGRAM_MS = 45.0, 0.4
#: RP2040 datasheet 4.2: the UART's RX FIFO is 32 entries deep.
UART_FIFO_BYTES = 32


def store_costs(robot) -> dict:
    image = len(Agent(robot, 1).memory.sram)
    geo = robot_geometry(robot, image)
    out = {"image_bytes": image, "record_bytes": geo.record_bytes, "slot_bytes": geo.slot_bytes,
           "slots": geo.slots, "store_flash_bytes": geo.store_bytes}
    try:
        from tinydsm.toolchain.structs import c_struct
        from tinydsm.toolchain.target import Target
        from tests.csrc.persist_sides import TargetStore
        from tinydsm.toolchain import target_build

        if not target_build.available():
            raise FileNotFoundError(target_build.CXX)
        from tinydsm.toolchain.c_api import unit_hooks

        t = Target(target_build.build(robot).elf)
        hooks = set(unit_hooks())  # the test image's unit hooks (dsm_persist_geometry): no firmware links them
        code = {n: s for n, s in t.sizes.items() if ("persist" in n or "crc32" in n) and s and n in t.symbols
                and t.symbols[n] < 0x2000_0000 and n not in hooks}
        ts = TargetStore(t, geo)
        ts.flash.mem[geo.offset:geo.offset + geo.store_bytes] = b"\xff" * geo.store_bytes
        stacks = {}
        ts.boot()
        stacks["boot_empty"] = t.last.stack_bytes
        img = bytes(Agent(robot, 1).memory.sram)
        ts.save(img)
        stacks["save"], cycles_save = t.last.stack_bytes, t.last.cycles
        ts.boot()
        stacks["boot"], cycles_boot = t.last.stack_bytes, t.last.cycles
        out |= {"code_bytes": sum(code.values()), "code_functions": sorted(code),
                "ram_static_bytes": c_struct("dsm_persist").size, "ram_stack_bytes": max(stacks.values()),
                "save_cycles": cycles_save, "boot_cycles": cycles_boot}
    except FileNotFoundError as exc:
        out["target"] = f"skipped: {exc} is not installed"
    return out


def wear(robot, seeds: list[int]) -> dict:
    per_hour = []
    for seed in seeds:
        run = PowerCutRun(robot, ExperimentConfig(minutes=60.0, seed=seed), cuts=0)
        log: list[tuple[str, int]] = []
        run.flash.log = log
        run.flash.arm(None)
        # PowerCutRun resets the log per write; keep every op instead
        ops: list[tuple[str, int]] = []
        run.flash.on_op = lambda kind, off: ops.append((kind, off))
        run.rows()
        erases = collections.Counter(off for kind, off in ops if kind == "erase")
        per_hour.append({"seed": seed, "snapshots": run.saved, "bytes_programmed": PAGE * sum(k == "program" for k, _ in ops),
                         "sectors_erased": sum(erases.values()), "max_erases_one_sector": max(erases.values(), default=0)})
    worst = max(h["max_erases_one_sector"] for h in per_hour)
    geo = robot_geometry(robot, len(Agent(robot, 1).memory.sram))
    erase_groups = geo.group_bytes // SECTOR
    return {"per_hour": per_hour, "years_to_endurance": ERASE_CYCLES / max(worst, 1) / 365.0,
            "interrupts_off_ms": {"erase_window": ERASE_MS * erase_groups, "page_window": PROGRAM_MS,
                                  "snapshot_with_erase": ERASE_MS * erase_groups + PROGRAM_MS * geo.pages,
                                  "snapshot_without_erase": PROGRAM_MS * geo.pages}}


def with_sectors(robot, sectors: int):
    """``robot`` with a store of ``sectors`` sectors at the end of the flash (its default place)."""
    return dataclasses.replace(robot, persist=dataclasses.replace(robot.persist, sectors=sectors,
                                                                  offset=FLASH_BYTES - sectors * SECTOR))


def sizing(robot, seeds: list[int], sizes: tuple[int, ...] = (2, 3)) -> dict:
    """The store's sizing (docs/persistence.md, "Sizing the store"): the erases of one sector an
    hour the wear goal allows, the fewest sectors that carry the design rate, and for each of the
    smaller ``sizes`` the years the same developments measure and the snapshots an hour it
    would carry within the goal."""
    allowed = ERASE_CYCLES / (WEAR_GOAL_YEARS * 365)  # erases of one sector an hour
    per_sector = robot_geometry(robot, len(Agent(robot, 1).memory.sram)).per_group
    out = {"allowed_erases_per_hour": allowed, "sectors_needed": DESIGN_SNAPSHOTS_PER_HOUR / (per_sector * allowed),
           "sizes": {}}
    for n in sizes:
        out["sizes"][n] = {"years_to_endurance": wear(with_sectors(robot, n), seeds)["years_to_endurance"],
                           "snapshots_per_hour_within_goal": allowed * per_sector * n}
    return out


def link(robot, erase_window_ms: float) -> dict:
    bytes_per_ms = robot.pins.baud / 10 / 1000  # 8N1: ten bits a byte
    return {"baud": robot.pins.baud, "frame_bytes": FRAME_BYTES, "frame_ms": FRAME_BYTES / bytes_per_ms,
            "fifo_bytes": UART_FIFO_BYTES, "fifo_ms": UART_FIFO_BYTES / bytes_per_ms,
            "frames_fifo_holds": UART_FIFO_BYTES // FRAME_BYTES,
            "bytes_arriving_in_erase_window": round(bytes_per_ms * erase_window_ms)}


def power_cuts(robot, seeds: list[int], cuts: int) -> dict:
    rows = []
    for seed in seeds:
        exp = ExperimentConfig(minutes=15.0, seed=seed)
        base = completed_ms(robot, list(Development(robot, exp).rows()))
        run = PowerCutRun(robot, exp, cuts)
        trace = run.rows()
        done = completed_ms(robot, trace)
        # completed: every cut made and E = 5 at the end, with what was kept (not stopped by the cap)
        ok = done is not None and len(run.done) >= cuts and trace[-1]["E"] == len(robot.skills)
        rows.append({"seed": seed, "cuts": len(run.done), "completed": ok,
                     "overtime_min": run.overtime_ms / 60_000, "writes": run.writes,
                     "uninterrupted_min": None if base is None else base / 60_000,
                     "with_cuts_min": None if done is None else done / 60_000,
                     "steps_lost": sum(c.steps_lost for c in run.done),
                     "last_cut_min": run.done[-1].at_ms / 60_000 if run.done else None,
                     # past the minutes only in the step under way at them, as a run without cuts is
                     "overtime_only_last_step": ok and run.end_ms == run.minutes_end_ms,
                     "e_at_minutes": next((r["E"] for r in trace if r["t_end_ms"] == run.minutes_end_ms), None)})
    delays = [r["with_cuts_min"] - r["uninterrupted_min"] for r in rows
              if r["with_cuts_min"] is not None and r["uninterrupted_min"] is not None]
    return {"runs": rows, "completed": sum(r["completed"] for r in rows), "seeds": len(rows),
            "overtime_runs": sum(r["overtime_min"] > 0 for r in rows),
            "overtime_min_max": max((r["overtime_min"] for r in rows), default=0.0),
            "delay_min_median": statistics.median(delays) if delays else None,
            "delay_min_mean": statistics.fmean(delays) if delays else None}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10, help="seeds of the power-cut runs (1 .. N)")
    ap.add_argument("--cuts", type=int, default=20)
    ap.add_argument("--wear-seeds", type=int, default=3, help="60-minute developments for the wear figures")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    robot = load_robot()
    t0 = time.process_time()
    store = store_costs(robot)
    w = wear(robot, list(range(1, args.wear_seeds + 1)))
    size = sizing(robot, list(range(1, args.wear_seeds + 1)))
    ln = link(robot, w["interrupts_off_ms"]["erase_window"])
    pc = power_cuts(robot, list(range(1, args.seeds + 1)), args.cuts)
    report = {"store": store, "wear": w, "sizing": size, "link": ln, "power_cuts": pc, "cpu_s": time.process_time() - t0,
              "misses": misses(w, pc, args.cuts)}
    if args.json:
        print(json.dumps(report, indent=1))
        sys.exit(1 if report["misses"] else 0)
    print(f"store: {store['slots']} slots of {store['slot_bytes']} B ({store['record_bytes']} B snapshot: "
          f"24 B header + {store['image_bytes']} B image) in {store['store_flash_bytes']} B of flash")
    if "code_bytes" in store:
        print(f"  code {store['code_bytes']} B of flash ({len(store['code_functions'])} functions and tables); RAM "
              f"{store['ram_static_bytes']} B static + {store['ram_stack_bytes']} B stack at most; "
              f"save {store['save_cycles']:,} cycles, boot {store['boot_cycles']:,} cycles (CRC and checks)")
    else:
        print(f"  target {store['target']}")
    for h in w["per_hour"]:
        print(f"wear, seed {h['seed']}, one development hour: {h['snapshots']} snapshots, "
              f"{h['bytes_programmed']:,} B programmed, {h['sectors_erased']} sectors erased "
              f"(at most {h['max_erases_one_sector']} on one sector)")
    print(f"  years to {ERASE_CYCLES:,} erase cycles at one development hour a day: "
          f"{w['years_to_endurance']:.1f} (goal >= {WEAR_GOAL_YEARS}; sized for {DESIGN_SNAPSHOTS_PER_HOUR} "
          f"snapshots an hour)")
    print(f"  sizing: at most {size['allowed_erases_per_hour']:.1f} erases of one sector an hour; "
          f"{DESIGN_SNAPSHOTS_PER_HOUR} snapshots an hour need {size['sectors_needed']:.2f} sectors; "
          + "; ".join(f"{n} sectors: {v['years_to_endurance']:.1f} years, within the goal up to "
                      f"{v['snapshots_per_hour_within_goal']:.0f} snapshots an hour" for n, v in size["sizes"].items()))
    off = w["interrupts_off_ms"]
    print(f"interrupts off: {off['erase_window']:.1f} ms per sector erase, {off['page_window']:.1f} ms per page; "
          f"a snapshot {off['snapshot_with_erase']:.1f} ms with its erase, {off['snapshot_without_erase']:.1f} ms "
          f"without")
    print(f"link: {ln['baud']} baud, a {ln['frame_bytes']} B frame every {ln['frame_ms']:.2f} ms at most; the "
          f"{ln['fifo_bytes']} B FIFO holds {ln['frames_fifo_holds']} frame ({ln['fifo_ms']:.2f} ms); "
          f"{ln['bytes_arriving_in_erase_window']} B can arrive during an erase")
    for r in pc["runs"]:
        at = lambda v: "n/a" if v is None else f"{v:.2f}"  # noqa: E731
        print(f"power cuts, seed {r['seed']:2d}: {r['cuts']} cuts in {r['writes']} writes, {r['steps_lost']:3d} steps "
              f"lost, E = 5 at {at(r['with_cuts_min'])} min (uninterrupted {at(r['uninterrupted_min'])} min), "
              f"last cut at {at(r['last_cut_min'])} min, {r['overtime_min']:.2f} min past the 15 min"
              + (" (the step under way at them)" if r["overtime_only_last_step"] else
                 f" (E = {r['e_at_minutes']} at them)"))
    med, mean = pc["delay_min_median"], pc["delay_min_mean"]
    fmt = lambda v: "n/a" if v is None else f"{v:+.2f}"  # noqa: E731
    print(f"  completed {pc['completed']} of {pc['seeds']} ({pc['overtime_runs']} went past their 15 min, "
          f"{pc['overtime_min_max']:.2f} min at most); delay against the uninterrupted run: median "
          f"{fmt(med)} min, mean {fmt(mean)} min")
    print(f"({report['cpu_s']:.0f} CPU s)")
    for m in report["misses"]:
        print(f"MISS: {m}")
    sys.exit(1 if report["misses"] else 0)


def misses(w: dict, pc: dict, cuts: int) -> list[str]:
    """What falls short of the store's design and the acceptance (an empty list: nothing)."""
    out = []
    if w["years_to_endurance"] < WEAR_GOAL_YEARS:
        out.append(f"{w['years_to_endurance']:.1f} years to endurance, under {WEAR_GOAL_YEARS}")
    out += [f"seed {h['seed']}: {h['snapshots']} snapshots an hour, over the {DESIGN_SNAPSHOTS_PER_HOUR} designed for"
            for h in w["per_hour"] if h["snapshots"] > DESIGN_SNAPSHOTS_PER_HOUR]
    out += [f"seed {r['seed']}: {r['cuts']} of {cuts} cuts, {'completed' if r['completed'] else 'did not complete'}"
            for r in pc["runs"] if r["cuts"] < cuts or not r["completed"]]
    return out


if __name__ == "__main__":
    main()
