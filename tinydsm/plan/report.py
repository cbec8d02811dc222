"""The RAM budget report: requested vs used per module, total, headroom, capacity.

It reads like TFLM's "requested vs used" arena report or Zephyr's ram_report:
one row per paper module (Agent, Skills, Learners, SAS, Scheduler), then MM
(the allocators' own metadata), then what is reserved but never allocated, a
total, the budget, the headroom, the persistent and releasable bytes (Sec.
V-D's resource balancing) and how many more skills of a kind would fit. With
``detail`` it also lists every record where the plan places it, as Zephyr's
ram_report lists symbols. ``budget_report`` builds it from a placed plan (a
``MemoryMap``); ``format_table`` and ``to_json`` render it (``to_json`` is
versioned by ``SCHEMA_VERSION``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from tinydsm.model.errors import BudgetError
from tinydsm.model.memory.regions import MemoryMap
from tinydsm.model.memory.requests import PLAN_MODULES
from tinydsm.model.memory.sizing import RegionSpan, overflow_line, place_plan

__all__ = ["ModuleRow", "Capacity", "PlacedRecord", "RunUsage", "BudgetReport", "budget_report",
           "format_table", "to_json", "SCHEMA_VERSION", "REPORT_KIND"]

#: Version of the JSON form; bumped whenever a field changes meaning or goes away.
SCHEMA_VERSION = 1
#: The ``kind`` of a JSON budget report, so a saved file says what it is.
REPORT_KIND = "tinydsm.budget"


@dataclass(frozen=True, kw_only=True)
class ModuleRow:
    """One line of the table: a paper module, or MM."""

    name: str  #: "Agent", "Skills", "Learners", "SAS", "Scheduler" or "MM"
    requested_bytes: int  #: sum of the layout sizes (MM: sum of the metadata structs)
    used_bytes: int  #: as allocated: block rounding / alignment padding included
    count: int  #: number of allocations (MM: number of metadata structs)
    share: float  #: used_bytes as a percentage of the total


@dataclass(frozen=True, kw_only=True)
class Capacity:
    """How many more instances of one skill kind fit in the headroom."""

    skill: str  #: the skill kind, e.g. "ML"
    count: int  #: additional instances that still fit (simulated, not divided)
    instance_bytes: int  #: what one more instance costs as allocated, every per-skill byte counted
    limited_by: str = "memory"  #: "memory" (the budget), or what the representation caps


@dataclass(frozen=True, kw_only=True)
class PlacedRecord:
    """One record of the plan, or one allocator's metadata struct in MM, where the plan puts it."""

    tag: str  #: the plan's tag ("skill:ML/fitness"); MM structs "mm/<what>" ("mm/buddy-heap")
    layout: str  #: the C layout's name
    module: str  #: the owning module, "MM" for metadata
    region: str  #: the region holding it ("Heap" for buddy records under paper)
    phase: str  #: "startup" or "skill:<name>" (MM: "startup")
    address: int  #: first byte in the SRAM image (regions start at 0)
    requested_bytes: int  #: the layout's size
    allocated_bytes: int  #: as allocated: the block, or up to the next MM struct
    releasable: bool  #: a learner record resource balancing may release (when on)

    @property
    def padding_bytes(self) -> int:
        """Alignment padding / block rounding: allocated - requested."""
        return self.allocated_bytes - self.requested_bytes


@dataclass(frozen=True, kw_only=True)
class RunUsage:
    """What a recorded run (``tinydsm run``'s trace) held, beside the plan's worst case."""

    trace: str  #: the trace file, as given
    steps: int  #: rows of the trace
    policy: str  #: the policy the run allocated with (the robot config's)
    peak_bytes: int  #: highest in-use bytes, replayed event by event under the report's policy
    final_bytes: int  #: in-use bytes after the last step, under the report's policy
    recorded_peak_bytes: int  #: highest ``mem_in_use`` sample of the trace (end of a step)
    recorded_final_bytes: int  #: the last row's ``mem_in_use``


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
    records: tuple[PlacedRecord, ...]  #: every record and MM struct, address order
    startup_bytes: int  #: SRAM the startup allocations alone reserve (placed on their own)
    overflow: RegionSpan | None  #: the first region that crosses the budget
    robot: str | None = None  #: the robot config's name, when the report is of one
    never_developable: tuple[str, ...] = ()  #: skills billed that this body can never develop
    run: RunUsage | None = None  #: a recorded run's peak, when a trace was given

    @property
    def headroom_bytes(self) -> int:
        """budget - total; negative when over budget."""
        return self.budget_bytes - self.total_bytes

    @property
    def fits(self) -> bool:
        return self.total_bytes <= self.budget_bytes

    @property
    def allocated_bytes(self) -> int:
        """Every record and MM as allocated: the in-use bytes of the worst case."""
        return sum(r.used_bytes for r in self.rows)

    @property
    def learner_record_bytes(self) -> int:
        """The learner records marked releasable, whether or not balancing is on."""
        return sum(r.allocated_bytes for r in self.records if r.releasable)

    @property
    def releasable_bytes(self) -> int:
        """What resource balancing may release: the learner records, 0 when it is off."""
        return self.learner_record_bytes if self.resource_balancing else 0

    @property
    def persistent_bytes(self) -> int:
        """Held from allocation to the end: every other record, MM included."""
        return self.allocated_bytes - self.releasable_bytes

    def overflow_line(self) -> str | None:
        """One line naming the region that does not fit, or None when it all fits."""
        if self.overflow is None:
            return None
        return overflow_line(self.overflow, self.budget_bytes, self.startup_bytes, self.total_bytes)


def budget_report(memory: MemoryMap, capacity: Capacity | None = None,
                  budget_bytes: int | None = None) -> BudgetReport:
    """The budget report of the whole plan at its worst case (every learner held).

    ``capacity`` is the capacity line, as ``tinydsm.plan.capacity`` finds it by
    planning a robot with more skills (only a robot knows how it grows).
    A budget below even the startup allocations is an over-budget report
    (``startup_bytes`` says how far). Raises BudgetError when the budget is
    not positive.
    """
    cfg = memory.config
    budget = cfg.budget_bytes if budget_bytes is None else budget_bytes
    key = "memory.sdk_reserved_bytes" if budget_bytes is None else "budget_bytes"
    if not isinstance(budget, int) or budget <= 0:
        raise BudgetError(key, budget, "the budget must be a positive number of bytes")
    startup = place_plan([r for r in memory.requests if r.phase == "startup"], cfg)
    plan = memory.placement
    total = plan.total
    rows = []
    for m in PLAN_MODULES:
        reqs = [r for r in memory.requests if r.module is m]
        used = sum(plan.used[r.tag] for r in reqs)
        rows.append((m.value, sum(r.layout.size for r in reqs), used, len(reqs)))
    mm = plan.regions[-1]
    rows.append(("MM", sum(layout.size for _, layout, _ in plan.meta), mm.size, len(plan.meta)))
    source = ("explicit budget" if budget_bytes is not None else
              f"{cfg.sram_bytes:,} B SRAM - {cfg.sdk_reserved_bytes:,} B SDK reservation")
    return BudgetReport(
        policy=cfg.policy,
        rows=tuple(ModuleRow(name=n, requested_bytes=q, used_bytes=u, count=c,
                             share=100.0 * u / total) for n, q, u, c in rows),
        unallocated_bytes=total - sum(u for _, _, u, _ in rows),
        total_bytes=total, budget_bytes=budget, budget_source=source,
        regions=plan.regions, capacity=capacity,
        resource_balancing=cfg.resource_balancing,
        records=_placed(memory), startup_bytes=startup.total,
        overflow=next((s for s in plan.regions if s.end > budget), None))


def _placed(memory: MemoryMap) -> tuple[PlacedRecord, ...]:
    """Every planned record where allocating the whole plan in order puts it, and MM's
    structs; address order. Allocates in a fresh map of the same plan: O(plan)."""
    probe = MemoryMap(memory.requests, memory.config, memory.placement)
    spans = memory.placement.regions
    region = {m: s.name for s in spans for m in s.modules}
    out = []
    for r in memory.requests:
        rec = probe.alloc(r)
        out.append(PlacedRecord(tag=r.tag, layout=r.layout.name, module=r.module.value,
                                region=region[r.module.value], phase=r.phase,
                                address=rec.base, requested_bytes=r.layout.size,
                                allocated_bytes=memory.placement.used[r.tag],
                                releasable=r.releasable))
    mm = spans[-1]
    ends = [addr for _, _, addr in memory.placement.meta[1:]] + [mm.end]
    for (what, layout, addr), end in zip(memory.placement.meta, ends):
        out.append(PlacedRecord(tag="mm/" + what.lower().replace(" ", "-"), layout=layout.name,
                                module="MM", region=mm.name, phase="startup", address=addr,
                                requested_bytes=layout.size, allocated_bytes=end - addr,
                                releasable=False))
    return tuple(sorted(out, key=lambda p: p.address))


_POLICY_WORDS = {
    "compact": "one exact-fit arena per module",
    "paper": "buddy heap (Agent, Learners, SAS, Scheduler) + arena (Skills), as in the paper",
}


def _pct(part: int, whole: int) -> str:
    return f"{100.0 * part / whole:.1f}%" if whole else "-"


def _summary_line(label: str, value: int | str, words: str) -> str:
    value = f"{value:,}" if isinstance(value, int) else value
    return f"{label:<13} {'':>10} {value:>10}  {words}".rstrip()


def _releasable_words(report: BudgetReport) -> str:
    if not report.resource_balancing:
        return (f"resource balancing off: the {report.learner_record_bytes:,} B of learner "
                f"records are held for good")
    if not report.releasable_bytes:
        return "no learner records"
    if report.policy == "paper":
        return "learner blocks go back to the heap once their skill reaches its threshold"
    return "learner slots fall idle once their skill reaches its threshold (still reserved)"


def _run_lines(report: BudgetReport) -> list[str]:
    run = report.run
    if run is None:
        return []
    worst = report.allocated_bytes
    out = [_summary_line("Run peak", run.peak_bytes,
                         f"in use at the peak of {run.trace} ({run.steps:,} steps), "
                         f"{_pct(run.peak_bytes, worst)} of the worst case {worst:,} B"),
           _summary_line("Run final", run.final_bytes, "in use after the last step")]
    if run.policy != report.policy:
        out.append(f"{'':<13} replayed under policy {report.policy}; the run allocated under "
                   f"{run.policy} (recorded peak {run.recorded_peak_bytes:,} B, "
                   f"final {run.recorded_final_bytes:,} B)")
    return out


def _held(report: BudgetReport, r: PlacedRecord) -> str:
    return "releasable" if r.releasable and report.resource_balancing else "persistent"


def _record_table(report: BudgetReport) -> list[str]:
    """The --detail table: one line per record, address order, and its total."""
    head = ("Address", "Region", "Module", "Tag", "Layout", "Phase", "Held", "Requested",
            "Allocated", "Padding")
    cells = [(f"{r.address:#07x}", r.region, r.module, r.tag, r.layout, r.phase, _held(report, r),
              f"{r.requested_bytes:,}", f"{r.allocated_bytes:,}", f"{r.padding_bytes:,}")
             for r in report.records]
    total = ("", "", "", "Total", "", "", "", f"{sum(r.requested_bytes for r in report.records):,}",
             f"{sum(r.allocated_bytes for r in report.records):,}",
             f"{sum(r.padding_bytes for r in report.records):,}")
    widths = [max(len(c[i]) for c in (head, total, *cells)) for i in range(len(head))]
    numeric = len(head) - 3  # the three byte columns are right-aligned

    def line(row: tuple[str, ...]) -> str:
        return " ".join(c.rjust(w) if i >= numeric else c.ljust(w)
                        for i, (c, w) in enumerate(zip(row, widths))).rstrip()

    rule = line(tuple("-" * w for w in widths))
    return ["", f"Records in address order ({len(cells)})", line(head), rule,
            *(line(c) for c in cells), rule, line(total)]


def format_table(report: BudgetReport, *, detail: bool = False, after_headroom: tuple[str, ...] = (),
                 after_capacity: tuple[str, ...] = ()) -> str:
    """The report as an aligned text table (one trailing line per summary item).

    ``detail`` adds the per-record table. Over budget, the last line names the
    region that does not fit. ``after_headroom``, ``after_capacity``: lines the caller adds
    there (the command's ``Firmware`` lines: codegen's bound, which this layer does not know).
    """
    head = ("Module", "Requested", "Used", "Count", "Share")
    rule = ("-" * 13, "-" * 10, "-" * 10, "-" * 6, "-" * 7)

    def line(cells: tuple[str, ...]) -> str:
        return f"{cells[0]:<13} {cells[1]:>10} {cells[2]:>10} {cells[3]:>6} {cells[4]:>7}".rstrip()

    of = f" of robot {report.robot}" if report.robot else ""
    out = [f"RAM budget{of}, policy {report.policy} ({_POLICY_WORDS.get(report.policy, '?')})",
           line(head), line(rule)]
    for row in report.rows:
        out.append(line((row.name, f"{row.requested_bytes:,}", f"{row.used_bytes:,}",
                         f"{row.count}", f"{row.share:.1f}%")))
    if report.unallocated_bytes:
        out.append(line(("(unallocated)", "-", f"{report.unallocated_bytes:,}", "-",
                         _pct(report.unallocated_bytes, report.total_bytes))))
    out.append(line(rule))
    requested = sum(r.requested_bytes for r in report.rows)
    count = sum(r.count for r in report.rows)
    out.append(line(("Total", f"{requested:,}", f"{report.total_bytes:,}", f"{count}", "100.0%")))
    out.append(_summary_line("Budget", report.budget_bytes, report.budget_source))
    out.append(_summary_line("Headroom", report.headroom_bytes,
                             f"{_pct(report.headroom_bytes, report.budget_bytes)} of the budget"))
    out += after_headroom
    out.append(_summary_line("Persistent", report.persistent_bytes,
                             "held from allocation to the end (MM included)"))
    out.append(_summary_line("Releasable", report.releasable_bytes, _releasable_words(report)))
    out += _run_lines(report)
    if report.capacity is not None:
        c = report.capacity
        each = f"; {c.instance_bytes:,} B each as allocated" if c.instance_bytes else ""
        out.append(f"{'Capacity':<13} {c.count:,} more {c.skill} skills "
                   f"(limited by {c.limited_by}{each})")
        out += after_capacity
    if report.never_developable:
        out.append(f"{'Undevelopable':<13} {', '.join(report.never_developable)}: this body can "
                   f"never develop them (billed all the same: the firmware holds their records)")
    if detail:
        out += _record_table(report)
    overflow = report.overflow_line()
    if overflow is not None:
        out.append(overflow[0].upper() + overflow[1:])
    return "\n".join(out) + "\n"


def _share(value: float) -> float:
    """Shares in JSON are rounded to 0.1 %: the table's precision, stable across machines."""
    return round(value, 1)


def to_json(report: BudgetReport, *, detail: bool = False) -> dict[str, Any]:
    """The report as plain JSON-ready data (the same content as the table).

    Schema ``SCHEMA_VERSION``, field by field in docs/memory.md; ``records``
    only with ``detail``.
    """
    run = report.run
    out: dict[str, Any] = {
        "kind": REPORT_KIND,
        "schema_version": SCHEMA_VERSION,
        "robot": report.robot,
        "policy": report.policy,
        "modules": [dict(vars(r), share=_share(r.share)) for r in report.rows],
        "unallocated_bytes": report.unallocated_bytes,
        "total_bytes": report.total_bytes,
        "allocated_bytes": report.allocated_bytes,
        "startup_bytes": report.startup_bytes,
        "budget_bytes": report.budget_bytes,
        "budget_source": report.budget_source,
        "headroom_bytes": report.headroom_bytes,
        "fits": report.fits,
        "resource_balancing": report.resource_balancing,
        "persistent_bytes": report.persistent_bytes,
        "releasable_bytes": report.releasable_bytes,
        "capacity": None if report.capacity is None else vars(report.capacity).copy(),
        "never_developable": list(report.never_developable),
        "run": None if run is None else vars(run).copy(),
        "regions": [dict(vars(r), modules=list(r.modules)) for r in report.regions],
        "overflow_region": None if report.overflow is None else report.overflow.name,
        "overflow_bytes": 0 if report.overflow is None
        else report.overflow.end - report.budget_bytes,
        "store": None,  # filled by `tinydsm budget` as firmware is: the flash store of [persist]
        "firmware": None,  # filled by `tinydsm budget` (tinydsm/cli/commands/budget.py): codegen's bound
        "target": None,  # filled by `tinydsm budget --target` (tinydsm/cli/commands/budget.py)
    }
    if detail:
        out["records"] = [dict(vars(r), padding_bytes=r.padding_bytes) for r in report.records]
    return out
