"""Memory management of the model: allocators that return offsets, and per-module regions.

- ``result``: ``AllocError`` codes and the ``Ok``/``Err`` result of every operation;
- ``buddy``: the binary buddy allocator of the paper's MM (64 B minimum block);
- ``arena``: the bump allocator (Skills in the paper, every module in ``compact``);
- ``requests``: the ``Module``s, ``Request`` plans and the ``MemoryConfig`` of a robot;
- ``sizing``: the regions of a whole plan, sized by allocating it once in scratch allocators;
- ``regions``: the ``MemoryMap`` on simulated SRAM, laid out from the sized plan (alloc,
  release, reacquire).

The host's views of a plan (the budget report, its diff and replay) are ``tinydsm.plan``.
"""

from .arena import ARENA_HEADER, ArenaAllocator
from .buddy import FREE_LINK, BuddyAllocator, Fragmentation
from .regions import MemoryMap
from .requests import HEAP_MODULES, PLAN_MODULES, POLICIES, MemoryConfig, Module, PlanError, Request
from .result import AllocError, AllocResult, Err, Invariant, InvariantError, Ok
from .sizing import Placement, RegionSpan, place_plan

__all__ = [
    "AllocError", "AllocResult", "Ok", "Err", "Invariant", "InvariantError",
    "BuddyAllocator", "Fragmentation", "FREE_LINK",
    "ArenaAllocator", "ARENA_HEADER",
    "Module", "Request", "MemoryConfig", "MemoryMap", "PlanError",
    "POLICIES", "PLAN_MODULES", "HEAP_MODULES",
    "RegionSpan", "Placement", "place_plan",
]
