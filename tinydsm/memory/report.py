"""The RAM budget report: requested vs used per module, total, headroom, capacity.

It reads like TFLM's "requested vs used" arena report or Zephyr's ram_report:
one row per paper module (Agent, Skills, Learners, SAS, Scheduler), then MM
(the allocators' own metadata), then what is reserved but never allocated, a
total, the budget, the headroom and how many more skills of a kind would fit.
``MemoryMap.report`` builds it; this module only holds and formats it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["ModuleRow", "RegionSpan", "Capacity", "BudgetReport", "format_table", "to_json"]


@dataclass(frozen=True, kw_only=True)
class ModuleRow:
    """One line of the table: a paper module, or MM."""

    name: str  #: "Agent", "Skills", "Learners", "SAS", "Scheduler" or "MM"
    requested_bytes: int  #: sum of the layout sizes (MM: sum of the metadata structs)
    used_bytes: int  #: as allocated: block rounding / alignment padding included
    count: int  #: number of allocations (MM: number of metadata structs)
    share: float  #: used_bytes as a percentage of the total


@dataclass(frozen=True, kw_only=True)
class RegionSpan:
    """One region of the simulated SRAM, laid out from address 0."""

    name: str  #: e.g. "Learners", "Heap", "MM"
    base: int  #: first byte address
    size: int  #: bytes reserved
    allocator: str  #: "arena", "buddy" or "metadata"
    modules: tuple[str, ...]  #: the modules whose records live here

    @property
    def end(self) -> int:
        """One past the last byte."""
        return self.base + self.size


@dataclass(frozen=True, kw_only=True)
class Capacity:
    """How many more instances of one skill kind fit in the headroom."""

    skill: str  #: the skill kind, e.g. "ML"
    count: int  #: additional instances that still fit (simulated, not divided)
    instance_bytes: int  #: what one more instance costs as allocated, every per-skill byte counted
    limited_by: str = "memory"  #: "memory" (the budget), or what the representation caps


@dataclass(frozen=True, kw_only=True)
class BudgetReport:
    """The whole report; ``format_table`` and ``to_json`` render the same content."""

    policy: str  #: "paper" or "compact"
    rows: tuple[ModuleRow, ...]  #: Agent, Skills, Learners, SAS, Scheduler, MM
    unallocated_bytes: int  #: reserved but never allocated (free buddy heap, padding)
    total_bytes: int  #: SRAM the plan reserves: rows + unallocated
    budget_bytes: int  #: what the plan may use
    budget_source: str  #: where the budget comes from, in words
    regions: tuple[RegionSpan, ...]  #: address order
    capacity: Capacity | None  #: None when no skill kind was asked for
    resource_balancing: bool  #: learner records are released at the threshold
    releasable_bytes: int  #: learner bytes that balancing can give back
    overflow: RegionSpan | None  #: the first region that crosses the budget

    @property
    def headroom_bytes(self) -> int:
        """budget - total; negative when over budget."""
        return self.budget_bytes - self.total_bytes

    @property
    def fits(self) -> bool:
        return self.total_bytes <= self.budget_bytes

    def overflow_line(self) -> str | None:
        """One line naming the region that does not fit, or None when it all fits."""
        r = self.overflow
        if r is None:
            return None
        return (f"does not fit: region {r.name} [{r.base:#07x}, {r.end:#07x}) ends "
                f"{r.end - self.budget_bytes:,} B past the {self.budget_bytes:,} B budget")


_POLICY_WORDS = {
    "compact": "one exact-fit arena per module",
    "paper": "buddy heap (Agent, Learners, SAS, Scheduler) + arena (Skills), as in the paper",
}


def format_table(report: BudgetReport) -> str:
    """The report as an aligned text table (one trailing line per summary item)."""
    head = ("Module", "Requested", "Used", "Count", "Share")
    rule = ("-" * 13, "-" * 10, "-" * 10, "-" * 6, "-" * 7)

    def line(cells: tuple[str, ...]) -> str:
        return f"{cells[0]:<13} {cells[1]:>10} {cells[2]:>10} {cells[3]:>6} {cells[4]:>7}".rstrip()

    out = [f"RAM budget, policy {report.policy} ({_POLICY_WORDS.get(report.policy, '?')})",
           line(head), line(rule)]
    for row in report.rows:
        out.append(line((row.name, f"{row.requested_bytes:,}", f"{row.used_bytes:,}",
                         f"{row.count}", f"{row.share:.1f}%")))
    if report.unallocated_bytes:
        share = 100.0 * report.unallocated_bytes / report.total_bytes
        out.append(line(("(unallocated)", "-", f"{report.unallocated_bytes:,}", "-",
                         f"{share:.1f}%")))
    out.append(line(rule))
    requested = sum(r.requested_bytes for r in report.rows)
    count = sum(r.count for r in report.rows)
    out.append(line(("Total", f"{requested:,}", f"{report.total_bytes:,}", f"{count}", "100.0%")))
    out.append(f"{'Budget':<13} {'':>10} {report.budget_bytes:>10,}  {report.budget_source}")
    pct = 100.0 * report.headroom_bytes / report.budget_bytes if report.budget_bytes else 0.0
    out.append(f"{'Headroom':<13} {'':>10} {report.headroom_bytes:>10,}  {pct:.1f}% of the budget")
    if report.releasable_bytes:
        n = f"{report.releasable_bytes:,} B of learner"
        if not report.resource_balancing:
            what = f"{n} records, held for good (resource balancing off)"
        elif report.policy == "paper":
            what = f"{n} blocks go back to the heap once every skill reaches its threshold"
        else:
            what = f"{n} slots fall idle once every skill reaches its threshold (still reserved)"
        out.append(f"{'Balancing':<13} {what}")
    if report.capacity is not None:
        c = report.capacity
        out.append(f"{'Capacity':<13} {c.count:,} more {c.skill} skill(s) fit "
                   f"({c.instance_bytes:,} B each as allocated)")
    overflow = report.overflow_line()
    if overflow is not None:
        out.append(overflow[0].upper() + overflow[1:])
    return "\n".join(out) + "\n"


def to_json(report: BudgetReport) -> dict[str, Any]:
    """The report as plain JSON-ready data (the same content as the table)."""
    return {
        "policy": report.policy,
        "modules": [vars(r).copy() for r in report.rows],
        "unallocated_bytes": report.unallocated_bytes,
        "total_bytes": report.total_bytes,
        "budget_bytes": report.budget_bytes,
        "budget_source": report.budget_source,
        "headroom_bytes": report.headroom_bytes,
        "fits": report.fits,
        "resource_balancing": report.resource_balancing,
        "releasable_bytes": report.releasable_bytes,
        "capacity": None if report.capacity is None else vars(report.capacity).copy(),
        "regions": [dict(vars(r), modules=list(r.modules)) for r in report.regions],
        "overflow_region": None if report.overflow is None else report.overflow.name,
        "overflow_bytes": 0 if report.overflow is None
        else report.overflow.end - report.budget_bytes,
    }
