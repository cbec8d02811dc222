"""``tinydsm budget``: the RAM budget report of a robot config, per module.

Prints requested vs used bytes per module (Agent, Skills, Learners, SAS,
Scheduler), the allocators' metadata (MM), the total against the budget
(264 KiB SRAM minus the SDK reservation), the headroom and how many more skills
of a kind fit. Exit 0 when the plan fits; a budget too small for the config is
refused with exit 2 after the report (its last line names the region that
overflows), as are bad settings.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from typing import Sequence, TextIO

from ..errors import BudgetError, UsageError
from ..memory import (
    POLICIES,
    BudgetReport,
    MemoryConfig,
    MemoryMap,
    Request,
    format_table,
    to_json,
)

__all__ = ["add_arguments", "run", "budget_report", "emit", "DEFAULT_CAPACITY_SKILL", "OVER_BUDGET"]

#: The skill kind capacity is counted for, as in Sec. V-D (the linear move).
DEFAULT_CAPACITY_SKILL = "ML"
#: Exit status of a config that does not fit its budget: refused, like any bad input.
OVER_BUDGET = 2


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="F", default=None,
                   help="robot config (TOML); default: the built-in millirobot")
    p.add_argument("--policy", choices=POLICIES, default=None,
                   help="allocation policy; default: the config's memory.policy (compact)")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--budget", metavar="BYTES", type=int, default=None,
                   help="budget in bytes; default: memory.sram_bytes - memory.sdk_reserved_bytes")
    p.add_argument("--sdk-reserved", metavar="BYTES", type=int, default=None,
                   help="bytes kept for the Pico SDK; default: memory.sdk_reserved_bytes (16384)")
    p.add_argument("--capacity-skill", metavar="NAME", default=None,
                   help=f"count how many more skills of this kind fit "
                        f"(default: {DEFAULT_CAPACITY_SKILL})")


def budget_report(plan: Sequence[Request], memory: MemoryConfig, *, budget: int | None = None,
                  capacity_skill: str | None = None) -> BudgetReport:
    """Build the report of ``plan`` under ``memory`` (the command without the I/O).

    ``capacity_skill`` None means the default kind when the plan has it, else
    no capacity line. Raises BudgetError for a budget that is not positive or
    cannot hold the startup, UsageError for an unknown capacity skill.
    """
    if budget is not None and budget <= 0:
        raise BudgetError("--budget", budget, "must be a positive number of bytes")
    name = capacity_skill or DEFAULT_CAPACITY_SKILL
    instance = [r for r in plan if r.phase == f"skill:{name}"]
    if not instance and capacity_skill is not None:
        known = sorted({r.skill for r in plan if r.skill is not None})
        raise UsageError("--capacity-skill", capacity_skill,
                         f"no such skill in the plan (known: {', '.join(known) or 'none'})")
    try:
        return MemoryMap(plan, memory).report(instance or None, budget_bytes=budget)
    except BudgetError as exc:
        if exc.key == "budget_bytes":
            raise BudgetError("--budget", exc.value, exc.problem) from None
        raise


def emit(report: BudgetReport, as_json: bool, out: TextIO | None = None,
         err: TextIO | None = None) -> int:
    """Print the report (default: stdout); return the exit status: 0 fits, 2 over budget.

    Over budget, the table's last line names the region that does not fit;
    with --json that line goes to stderr so stdout stays pure JSON.
    """
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err
    if as_json:
        out.write(json.dumps(to_json(report), indent=2) + "\n")
        line = report.overflow_line()
        if line is not None:
            err.write(f"tinydsm budget: {line}\n")
    else:
        out.write(format_table(report))
    return 0 if report.fits else OVER_BUDGET


def run(args: argparse.Namespace) -> int:
    # The robot side (config loader, agent plan) is imported here so that the
    # report half of this command stands on its own.
    from ..agent import plan_allocations
    from ..config import load_robot

    robot = load_robot(args.config)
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
    plan = plan_allocations(robot)
    report = budget_report(plan, memory, budget=args.budget, capacity_skill=args.capacity_skill)
    return emit(report, args.json)
