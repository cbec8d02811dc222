"""``tinydsm budget``: the RAM budget report of a robot config, per module.

Prints requested vs used bytes per module (Agent, Skills, Learners, SAS,
Scheduler), the allocators' metadata (MM), the total against the budget
(264 KiB SRAM minus the SDK reservation), the headroom, the persistent and
releasable bytes and how many more skills of a kind fit; ``--detail`` lists
every record at its address, ``--trace`` sets a recorded run's peak beside the
plan, ``--diff A B`` compares two saved ``--json`` reports, and ``--target`` adds
the Cortex-M0+ image of the config (flash and static RAM from its ELF, the DSM
image's static array checked equal to the report's total, and from a short
replayed run in the emulator the cycles per step of each selected skill and the
stack's high-water mark). The ``Firmware`` line says what the generated Pico SDK firmware (tinydsm
generate) leaves of the RP2040's main SRAM beside the image. Exit 0 when the plan fits; a budget too
small for the config is refused with exit 2 after the report (one line on stderr names the region
that overflows), and so is an image the firmware cannot hold (the line generate refuses it with), as are bad
settings, and ``--target`` for a robot that has no step to measure (no masterable skill).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from tinydsm.config.files import check_depth, read_input, unparsable
from tinydsm.config.robot import MEMORY_INT_MAX
from tinydsm.experiments.development import MAX_TRACE_BYTES
from tinydsm.model.errors import BudgetError, ConfigError, UsageError
from tinydsm.model.memory import POLICIES, MemoryConfig, MemoryMap
from tinydsm.plan.diff import MAX_REPORT_BYTES, NotAReport, check_report, diff_reports, format_diff
from tinydsm.plan.replay import PartialTrace, TraceMismatch, check_whole, replay, trace_skills
from tinydsm.plan.report import BudgetReport, RunUsage, format_table, to_json
from tinydsm.plan.report import budget_report as placed_report  # of a MemoryMap; budget_report here is of a robot

if TYPE_CHECKING:
    from tinydsm.model.params import RobotConfig

__all__ = ["add_arguments", "run", "budget_report", "emit", "never_developable", "run_usage",
           "read_trace", "read_report", "target_figures", "format_target", "firmware_figures",
           "format_firmware", "store_figures", "format_store", "DEFAULT_CAPACITY_SKILL",
           "OVER_BUDGET", "MAX_BUDGET", "IMAGE_MISMATCH", "TARGET_SEED", "TARGET_MINUTES", "MAX_TRACE_BYTES"]

#: The skill kind capacity is counted for, as in Sec. V-D (the linear move).
DEFAULT_CAPACITY_SKILL = "ML"
#: The largest --budget: the largest memory.sram_bytes, as sizes and addresses are uint32 on the target.
MAX_BUDGET = MEMORY_INT_MAX["sram_bytes"]
#: Exit status of a config that does not fit its budget: refused, like any bad input.
OVER_BUDGET = 2
#: Exit status when the target image's DSM array is not the report's total (a defect).
IMAGE_MISMATCH = 1
#: The replayed run ``--target`` measures steps on: seed and simulated minutes.
TARGET_SEED, TARGET_MINUTES = 1, 3.0
#: What a row of ``tinydsm run``'s trace.jsonl must carry for the replay, and its type.
_TRACE_FIELDS = {"step": int, "mem_in_use": int, "events": list, "selected": str,
                 "pool": list, "skills": dict}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="F", default=None,
                   help="robot config (TOML); default: the built-in millirobot")
    p.add_argument("--learner", metavar="sa|q|random", default=None,
                   help="the learner of every learnable skill, as `tinydsm run --learner` sets it "
                        "(default: the config's)")
    p.add_argument("--policy", choices=POLICIES, default=None,
                   help="allocation policy; default: the config's memory.policy (compact)")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--budget", metavar="BYTES", type=int, default=None,
                   help=f"budget in bytes, 1 to {MAX_BUDGET}; default: memory.sram_bytes - "
                        "memory.sdk_reserved_bytes")
    p.add_argument("--sdk-reserved", metavar="BYTES", type=int, default=None,
                   help="bytes kept for the Pico SDK; default: the config's memory.sdk_reserved_bytes "
                        "(built in: 16384, the paper's 16 KB)")
    p.add_argument("--capacity-skill", metavar="NAME", default=None,
                   help=f"count how many more skills of this kind fit "
                        f"(default: {DEFAULT_CAPACITY_SKILL})")
    p.add_argument("--detail", action="store_true",
                   help="list every record and MM struct at its address (JSON: records)")
    p.add_argument("--trace", metavar="F", default=None,
                   help="trace.jsonl of a `tinydsm run` of this config: its peak and final "
                        "in-use bytes beside the worst case")
    p.add_argument("--diff", nargs=2, metavar=("A.json", "B.json"), default=None,
                   help="compare two saved --json reports (B - A) instead of building one")
    p.add_argument("--target", action="store_true",
                   help="add the Cortex-M0+ image: flash and static RAM from its ELF, cycles per step "
                        f"and stack from a {TARGET_MINUTES:g}-minute replayed run (needs arm-none-eabi-g++)")


def budget_report(robot: "RobotConfig", memory: MemoryConfig, *, budget: int | None = None,
                  capacity_skill: str | None = None) -> BudgetReport:
    """Build the report of ``robot``'s plan under ``memory`` (the command without the I/O).

    ``capacity_skill`` None means the default kind when the robot has it, else
    no capacity line. The capacity is found by planning the robot with more
    such skills (``tinydsm.plan.capacity``). Raises BudgetError for a budget that is
    not positive, UsageError for an unknown capacity skill.
    """
    from tinydsm.model.agent import plan_allocations
    from tinydsm.plan.capacity import skill_capacity

    if budget is not None and not 0 < budget <= MAX_BUDGET:  # what a saved report (--diff) can hold
        raise BudgetError("--budget", budget, f"must be a positive number of bytes, at most {MAX_BUDGET} "
                                              "(sizes and addresses are uint32)")
    names = [s.name for s in robot.skills]
    name = DEFAULT_CAPACITY_SKILL if capacity_skill is None else capacity_skill  # "" is no skill: refused
    if name not in names and capacity_skill is not None:
        raise UsageError("--capacity-skill", capacity_skill,
                         f"no such skill in the config (known: {', '.join(names) or 'none'})")
    memory_map = MemoryMap(plan_allocations(robot), memory)
    try:
        limit = memory.budget_bytes if budget is None else budget
        capacity = skill_capacity(robot, name, memory, limit) if name in names else None
        return placed_report(memory_map, capacity, budget_bytes=budget)
    except BudgetError as exc:
        if exc.key == "budget_bytes":
            raise BudgetError("--budget", exc.value, exc.problem) from None
        raise


def never_developable(robot: "RobotConfig") -> tuple[str, ...]:
    """The skills this body can never develop, in config order (tinydsm.experiments.development). O(skills)."""
    from tinydsm.experiments.development import never_developable as never

    return never(robot)


def read_trace(path: str) -> list[dict[str, Any]]:
    """The rows of a ``tinydsm run`` trace.jsonl. O(file).

    Raises UsageError naming --trace for a file that cannot be read, is no regular file
    or larger than MAX_TRACE_BYTES (tinydsm.config.files), is not JSON lines, has no rows, or
    rows without the fields the replay needs.
    """
    raw = read_input("--trace", path, MAX_TRACE_BYTES, "a `tinydsm run` trace")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise UsageError("--trace", path, f"cannot be read ({exc})") from None
    rows = []
    for n, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError as exc:
            raise UsageError("--trace", path, f"line {n} is not JSON ({exc.msg})") from None
        except (RecursionError, ValueError) as exc:
            raise unparsable("--trace", path, exc, f"a `tinydsm run` trace (line {n})") from None
        check_depth("--trace", path, row, f"a `tinydsm run` trace (line {n})")
        bad = next((k for k, t in _TRACE_FIELDS.items() if not isinstance(row, dict)
                    or not isinstance(row.get(k), t) or isinstance(row.get(k), bool)
                    or t is list and not all(isinstance(x, str) for x in row[k])), None)
        if bad is not None:
            kind = "list of strings" if _TRACE_FIELDS[bad] is list else _TRACE_FIELDS[bad].__name__
            raise UsageError("--trace", path, f"line {n} is not a `tinydsm run` trace row "
                                              f"(no {bad!r} that is a {kind})")
        rows.append(row)
    if not rows:
        raise UsageError("--trace", path, "has no rows")
    return rows


def _summary_beside(path: str) -> dict[str, Any]:
    """The summary.json `tinydsm run` writes beside its trace, or {} when there is none
    (or it is no regular file, too large, not JSON: the trace's own checks still hold)."""
    try:
        data = json.loads(read_input("--trace", str(Path(path).with_name("summary.json")),
                                     MAX_REPORT_BYTES, "a run summary"))
    except (UsageError, ValueError, RecursionError):  # ValueError: not JSON, or not UTF-8
        return {}
    return data if isinstance(data, dict) else {}


def run_usage(path: str, robot: "RobotConfig", report: BudgetReport,
              rows: list[dict[str, Any]] | None = None) -> RunUsage:
    """The peak and final in-use bytes of the run traced in ``path``, under the report's policy.

    The trace must be a run of ``robot`` as configured: its skill names, the
    robot and learner of the summary.json beside it, and every row's
    ``mem_in_use`` replayed under the robot's own policy must agree with the
    plan. Raises UsageError naming --trace otherwise. O(trace + plan). ``rows``: the
    trace already read (``read_trace``), else it is read here.
    """
    rows = read_trace(path) if rows is None else rows
    try:  # a trace of this config, but not from its start: said so, not taken for another config's
        check_whole(rows)
    except PartialTrace as exc:
        raise UsageError("--trace", path, str(exc)) from None
    other = f"a trace of another robot config than {robot.name}"
    summary = _summary_beside(path)
    for key, mine in (("robot", robot.name), ("learner", robot.learner.kind)):
        theirs = summary.get(key)
        if isinstance(theirs, str) and theirs != mine:
            hint = f" (a run with --learner {theirs}: budget it with --learner {theirs})" if key == "learner" else ""
            raise UsageError("--trace", path, f"{other}: its summary.json has {key} {theirs}, "
                                              f"the config {mine}{hint}")
    names = {s.name for s in robot.skills}
    unknown = sorted(trace_skills(rows) - names)
    if unknown:
        raise UsageError("--trace", path, f"{other}: skills {', '.join(unknown)} are not in the "
                                          f"config (its skills: {', '.join(sorted(names))})")
    run_policy = robot.memory.policy
    own = report.records
    if run_policy != report.policy:
        from tinydsm.model.agent import plan_allocations

        own = placed_report(MemoryMap(plan_allocations(robot), robot.memory)).records
    balancing = robot.memory.resource_balancing
    try:
        recorded = replay(own, rows, balancing=balancing, check=True)
    except TraceMismatch as exc:
        raise UsageError("--trace", path, f"{other}: {exc}") from None
    here = recorded if run_policy == report.policy else replay(
        report.records, rows, balancing=balancing, check=False)
    return RunUsage(trace=path, steps=len(rows), policy=run_policy, peak_bytes=here.peak_bytes,
                    final_bytes=here.final_bytes, recorded_peak_bytes=recorded.recorded_peak_bytes,
                    recorded_final_bytes=recorded.recorded_final_bytes)


def read_report(path: str) -> dict[str, Any]:
    """A saved ``tinydsm budget --json`` report, checked (tinydsm.plan.diff.check_report).
    Raises UsageError naming --diff. O(file)."""
    raw = read_input("--diff", path, MAX_REPORT_BYTES, "a budget report")
    try:
        data = json.loads(raw.decode("utf-8"))
    except json.JSONDecodeError as exc:
        raise UsageError("--diff", path, f"not JSON (line {exc.lineno}: {exc.msg})") from None
    except UnicodeDecodeError as exc:
        raise UsageError("--diff", path, f"cannot be read ({exc})") from None
    except (RecursionError, ValueError) as exc:
        raise unparsable("--diff", path, exc, "a budget report") from None
    check_depth("--diff", path, data, "a budget report")
    try:
        check_report(data)
    except NotAReport as exc:
        raise UsageError("--diff", path, str(exc)) from None
    return data


def target_figures(robot: "RobotConfig", report: BudgetReport, *, seed: int = TARGET_SEED,
                   minutes: float = TARGET_MINUTES) -> dict[str, Any]:
    """The target image's figures for ``robot`` (whose memory config is the report's), as
    the report's JSON ``target`` object (docs/memory.md). Builds the image (cached), reads
    its ELF and measures every step of a replayed run, three ways checked. About 2 ms a
    step after the build. Raises UsageError when the ARM compiler is missing.
    """
    from tinydsm.toolchain.step_costs import step_costs, step_stack_bound

    from tinydsm.config import rp2040
    from tinydsm.toolchain import target_build as tb
    from tinydsm.toolchain.elf import elf_sizes, elf_symbol_size
    from tinydsm.toolchain.native_build import build_errors

    if not tb.available():
        raise UsageError("--target", "on", f"{tb.CXX} is not installed (scripts/toolchain installs it)")
    with build_errors():
        built = tb.build(robot)
    sizes = elf_sizes(built.elf)
    image = elf_symbol_size(built.elf, "dsm_image")
    costs = step_costs(robot, seeds=(seed,), minutes=minutes, divider="sdk")
    return {
        "elf": str(built.elf), "text_bytes": sizes.text, "rodata_bytes": sizes.rodata, "data_bytes": sizes.data,
        "bss_bytes": sizes.bss, "flash_bytes": sizes.text + sizes.rodata, "static_ram_bytes": sizes.static_ram,
        "dsm_image_bytes": image, "dsm_image_equals_total": image == report.total_bytes,
        "stack_bytes": costs.stack_bytes, "stack_bound_bytes": step_stack_bound(built.elf),
        "clock_hz": rp2040.SDK_CLOCK_HZ, "divider": costs.divider, "seed": seed, "minutes": minutes,
        "steps": costs.steps, "skills": [c.as_json() for c in costs.skills],
    }


def format_target(t: dict[str, Any]) -> str:
    """The human lines of ``target_figures``."""
    same = "= the report's total" if t["dsm_image_equals_total"] else "!= the report's total: a defect"
    lines = [
        "",
        f"Cortex-M0+ target image ({t['elf']})",
        f"  flash {t['flash_bytes']:,} B (text {t['text_bytes']:,} + rodata {t['rodata_bytes']:,}); "
        f"static RAM {t['static_ram_bytes']:,} B (data {t['data_bytes']:,} + bss {t['bss_bytes']:,})",
        f"  DSM image (dsm_image) {t['dsm_image_bytes']:,} B {same}",
        f"  stack of a step: high-water {t['stack_bytes']:,} B painted, static bound "
        f"{'unbounded' if t['stack_bound_bytes'] is None else format(t['stack_bound_bytes'], ',') + ' B'}",
        f"  cycles per step ({t['steps']} steps, seed {t['seed']}, {t['minutes']:g} sim-min; "
        f"{t['divider']} divider; µs at {t['clock_hz'] / 1e6:g} MHz):",
        f"    {'skill':<10} {'steps':>5} {'min':>8} {'median':>8} {'max':>8} {'µs':>7}",
    ]
    for s in t["skills"]:
        lines.append(f"    {s['skill']:<10} {s['steps']:>5} {s['cycles_min']:>8,} {s['cycles_median']:>8,} "
                     f"{s['cycles_max']:>8,} {s['median_us']:>7.1f}")
    return "\n".join(lines) + "\n"


def firmware_figures(robot: "RobotConfig", report: BudgetReport) -> tuple[dict[str, Any], BudgetError | None]:
    """What the generated Pico SDK firmware (``tinydsm generate``) leaves of the RP2040's main
    SRAM beside the report's image, as the report's JSON ``firmware`` object (docs/memory.md),
    and the error generate refuses the image with (None when it links). ``robot``'s memory is
    the report's. The bound is generate's own (tinydsm.codegen.pico.check_ram). ``capacity``
    is the report's capacity count where the firmware's RAM, not the budget, is the tighter
    bound (a search as the report's: O(log k) plans); None when it is the same or there is none."""
    from tinydsm.codegen.pico import FIRMWARE_RAM_BYTES, check_ram, ram_spare
    from tinydsm.config import rp2040
    from tinydsm.plan.capacity import skill_capacity

    spare = ram_spare(robot, report.total_bytes)
    room = rp2040.RAM_BYTES - FIRMWARE_RAM_BYTES[robot.firmware.log]  # the largest image that links
    beside = None
    if report.capacity is not None and room < report.budget_bytes:
        count = skill_capacity(robot, report.capacity.skill, robot.memory, room).count
        beside = count if count < report.capacity.count else None
    figures = {"log": robot.firmware.log, "own_ram_bytes": FIRMWARE_RAM_BYTES[robot.firmware.log],
               "main_sram_bytes": rp2040.RAM_BYTES, "spare_bytes": spare, "fits": spare >= 0,
               "capacity": beside}
    try:
        check_ram(robot, report.total_bytes)
    except BudgetError as exc:
        return figures, exc
    return figures, None


def format_firmware(f: dict[str, Any]) -> str:
    """The human line of ``firmware_figures``, aligned with the report's summary lines."""
    words = (f"{'spare' if f['fits'] else 'short'} in the {f['main_sram_bytes']:,} B main SRAM beside the "
             f"firmware's own {f['own_ram_bytes']:,} B ([firmware] log = '{f['log']}')"
             f"{'' if f['fits'] else ': tinydsm generate refuses the image'}")
    return f"{'Firmware':<13} {'':>10} {f['spare_bytes']:>10,}  {words}"


def format_firmware_capacity(f: dict[str, Any], skill: str) -> str:
    """The line under ``Capacity`` when the firmware holds fewer of them than the budget."""
    return (f"{'':<13} {f['capacity']:,} more {skill} skills beside the generated firmware "
            f"(its own {f['own_ram_bytes']:,} B of the main SRAM with [firmware] log = '{f['log']}')")


def store_figures(robot: "RobotConfig", report: BudgetReport) -> tuple[dict[str, Any] | None, ConfigError | None]:
    """The flash store ``[persist]`` gives the report's image (docs/persistence.md), as the
    report's JSON ``store`` object, and the error generate refuses it with when its sectors
    cannot hold two snapshots (the figures are then None). O(1)."""
    from tinydsm.model import persist

    try:
        geo = persist.robot_geometry(robot, report.total_bytes)
    except ConfigError as exc:
        return None, exc
    return {"sectors": robot.persist.sectors, "offset": geo.offset, "snapshot_bytes": geo.record_bytes,
            "slot_bytes": geo.slot_bytes, "slots": geo.groups * geo.per_group}, None


def format_store(f: dict[str, Any]) -> str:
    """The human line of ``store_figures``, aligned with the report's summary lines."""
    return (f"{'Flash store':<13} {'':>10} {f['slots']:>10,}  slots of {f['slot_bytes']:,} B for the "
            f"{f['snapshot_bytes']:,} B snapshot in [persist] sectors = {f['sectors']} at {f['offset']:#x}")


def emit(report: BudgetReport, as_json: bool, out: TextIO | None = None,
         err: TextIO | None = None, *, detail: bool = False, target: dict[str, Any] | None = None,
         budget_key: tuple[str, object] | None = None,
         firmware: tuple[dict[str, Any], BudgetError | None] | None = None,
         store: tuple[dict[str, Any] | None, ConfigError | None] | None = None) -> int:
    """Print the report (default: stdout); return the exit status: 0 fits, 2 over budget.

    Over budget, the whole report is printed and then, on stderr as every refusal,
    one line naming the region that does not fit (the table leaves it out), after
    ``budget_key``, the setting and value the budget comes from, when given.
    ``firmware`` (``firmware_figures``) adds the firmware's line; a plan within its
    budget whose image the firmware cannot hold is refused the same way, with the
    line generate gives.
    ``store`` (``store_figures``) adds the flash store's line, and a store
    too small for two snapshots is refused as generate refuses it.
    """
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err
    line = report.overflow_line()
    figures, refusal = (None, None) if firmware is None else firmware
    slots, store_refusal = (None, None) if store is None else store
    refusal = refusal or store_refusal
    if as_json:
        data = to_json(report, detail=detail)
        data["firmware"] = figures
        data["store"] = slots
        data["target"] = target
        out.write(json.dumps(data, indent=2) + "\n")
    else:
        # the other rooms the image must fit: the firmware's RAM, the flash store
        room = tuple(([] if figures is None else [format_firmware(figures)])
                     + ([] if slots is None else [format_store(slots)]))
        beside = (() if figures is None or figures["capacity"] is None or report.capacity is None
                  else (format_firmware_capacity(figures, report.capacity.skill),))
        table = format_table(report, detail=detail, after_headroom=room, after_capacity=beside)
        if line is not None:  # format_table ends with the line, capitalised: it goes to stderr alone
            table = table.removesuffix(line[0].upper() + line[1:] + "\n")
        out.write(table)
        if target is not None:
            out.write(format_target(target))
    if line is not None:
        err.write(f"tinydsm budget: error: {line if budget_key is None else BudgetError(*budget_key, line)}\n")
    elif refusal is not None:
        err.write(f"tinydsm budget: error: {refusal}\n")
        return OVER_BUDGET
    if target is not None and not target["dsm_image_equals_total"]:
        err.write(f"tinydsm budget: dsm_image is {target['dsm_image_bytes']} B in the ELF, the report's total "
                  f"{report.total_bytes} B\n")
        return IMAGE_MISMATCH
    return 0 if report.fits else OVER_BUDGET


def _run_diff(args: argparse.Namespace) -> int:
    given = [(flag, v) for flag, v in (("--config", args.config), ("--learner", args.learner),
                                       ("--policy", args.policy),
                                       ("--budget", args.budget), ("--sdk-reserved", args.sdk_reserved),
                                       ("--capacity-skill", args.capacity_skill),
                                       ("--trace", args.trace), ("--detail", "on" if args.detail else None),
                                       ("--target", "on" if args.target else None))
             if v is not None]
    if given:  # the first one given is named, with its value
        raise UsageError(*given[0], "does not apply with --diff, which compares two saved reports")
    a_path, b_path = args.diff
    d = diff_reports(read_report(a_path), read_report(b_path), a_name=a_path, b_name=b_path)
    sys.stdout.write(json.dumps(d, indent=2) + "\n" if args.json else format_diff(d))
    return 0


def run(args: argparse.Namespace) -> int:
    if args.diff is not None:
        return _run_diff(args)
    from tinydsm.config.robot import load_robot
    from tinydsm.experiments.development import has_masterable_skills

    if args.budget is not None and args.sdk_reserved is not None:  # one would be ignored
        raise UsageError("--sdk-reserved", args.sdk_reserved, "does not apply with --budget, which gives the "
                                                              "budget itself (the SRAM less the reservation otherwise)")
    robot = load_robot(args.config)
    if args.learner is not None:
        try:
            robot = robot.with_learner(args.learner)
        except ConfigError as exc:  # an unknown learner: named as the option it came from
            raise UsageError("--learner", args.learner, exc.problem) from None
    if args.target and not has_masterable_skills(robot):
        raise UsageError("--target", "on", f"robot {robot.name} has no masterable skills (its skill pool is "
                                           "empty): the target has no step to measure")
    rows = None if args.trace is None else read_trace(args.trace)  # a bad file is refused before the report
    memory: MemoryConfig = robot.memory
    policy = args.policy or memory.policy
    changes: dict[str, object] = {"policy": policy}
    if args.sdk_reserved is not None:
        changes["sdk_reserved_bytes"] = args.sdk_reserved
    try:
        memory = dataclasses.replace(memory, **changes)
    except BudgetError as exc:
        if exc.key == "memory.sdk_reserved_bytes" and args.sdk_reserved is not None:
            raise BudgetError("--sdk-reserved", exc.value, exc.problem) from None
        raise
    report = budget_report(robot, memory, budget=args.budget, capacity_skill=args.capacity_skill)
    report = dataclasses.replace(report, robot=robot.name,
                                 never_developable=never_developable(robot))
    if args.trace is not None:
        report = dataclasses.replace(report, run=run_usage(args.trace, robot, report, rows))
    budgeted = dataclasses.replace(robot, memory=memory)
    figures, refusal = firmware_figures(budgeted, report)
    if refusal is not None and args.sdk_reserved is not None:  # named as the option it came from
        refusal = BudgetError("--sdk-reserved", refusal.value, refusal.problem)
    store = store_figures(budgeted, report)
    target = None
    if args.target and report.fits and refusal is None and store[1] is None:  # refused before it is built
        target = target_figures(budgeted, report)
    budget_key = (("--budget", args.budget) if args.budget is not None else
                  ("--sdk-reserved", args.sdk_reserved) if args.sdk_reserved is not None else
                  ("memory.sram_bytes", memory.sram_bytes))  # as tinydsm run names an overflow
    return emit(report, args.json, detail=args.detail, target=target, budget_key=budget_key,
                firmware=(figures, refusal), store=store)
