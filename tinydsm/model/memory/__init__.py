"""Memory management of the model: allocators that return offsets, per-module regions, the report.

- ``result``: ``AllocError`` codes and the ``Ok``/``Err`` result of every operation;
- ``buddy``: the binary buddy allocator of the paper's MM (64 B minimum block);
- ``arena``: the bump allocator (Skills in the paper, every module in ``compact``);
- ``plan``: the ``Module``s, ``Request`` plans and the ``MemoryConfig`` of a robot;
- ``sizing``: the regions of a plan, sized by allocating it once in scratch allocators;
- ``regions``: the ``MemoryMap`` on simulated SRAM (alloc, release, reacquire, report);
- ``report``: the ``BudgetReport`` and its table / JSON forms;
- ``replay``: a recorded run's in-use bytes, replayed from its trace's memory events;
- ``diff``: the difference of two saved JSON budget reports.
"""

from .arena import ARENA_HEADER, ArenaAllocator
from .buddy import FREE_LINK, BuddyAllocator, Fragmentation
from .plan import (
    HEAP_MODULES,
    PLAN_MODULES,
    POLICIES,
    MemoryConfig,
    Module,
    PlanError,
    Request,
)
from .regions import MemoryMap
from .report import (
    REPORT_KIND,
    SCHEMA_VERSION,
    BudgetReport,
    Capacity,
    ModuleRow,
    PlacedRecord,
    RegionSpan,
    RunUsage,
    format_table,
    to_json,
)
from .result import AllocError, AllocResult, Err, Invariant, InvariantError, Ok

__all__ = [
    "AllocError", "AllocResult", "Ok", "Err", "Invariant", "InvariantError",
    "BuddyAllocator", "Fragmentation", "FREE_LINK",
    "ArenaAllocator", "ARENA_HEADER",
    "Module", "Request", "MemoryConfig", "MemoryMap", "PlanError",
    "POLICIES", "PLAN_MODULES", "HEAP_MODULES",
    "BudgetReport", "ModuleRow", "RegionSpan", "Capacity", "PlacedRecord", "RunUsage",
    "format_table", "to_json", "SCHEMA_VERSION", "REPORT_KIND",
]
