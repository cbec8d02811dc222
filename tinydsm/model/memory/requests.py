"""What the model will allocate: the modules, the requests of a plan, and the [memory] settings.

A plan is the list of every ``Request`` the agent makes at startup and at each
skill's creation (``tinydsm.model.agent.plan_allocations``); the regions are sized
from it before the first step (``sizing.py``) and placed by ``MemoryMap``.
"""

from __future__ import annotations

import enum
import re
from dataclasses import dataclass

from ..errors import BudgetError
from ..layout import Layout
from .buddy import BuddyAllocator

__all__ = ["Module", "Request", "MemoryConfig", "PlanError", "POLICIES", "PLAN_MODULES", "HEAP_MODULES"]

#: The allocation policies.
POLICIES = ("paper", "compact")


class Module(enum.Enum):
    """The modules of Table memory-usage; MM is the allocators' metadata."""

    AGENT = "Agent"
    SKILLS = "Skills"
    LEARNERS = "Learners"
    SAS = "SAS"
    SCHEDULER = "Scheduler"
    MM = "MM"


#: Modules a plan allocates records in, in table (and compact address) order.
PLAN_MODULES = (Module.AGENT, Module.SKILLS, Module.LEARNERS, Module.SAS, Module.SCHEDULER)
#: Modules that share the buddy heap under the ``paper`` policy.
HEAP_MODULES = (Module.AGENT, Module.LEARNERS, Module.SAS, Module.SCHEDULER)

_PHASE = re.compile(r"startup|skill:\S+")


class PlanError(RuntimeError):
    """The model asked for memory outside its plan: a bug in the model, not user error."""


@dataclass(frozen=True)
class Request:
    """One record the model will allocate: which module, what layout, when."""

    module: Module  #: the owning module (never MM)
    layout: Layout  #: the record's C layout; its size is what is requested
    tag: str  #: unique in the plan, e.g. "skill:ML/fitness"
    phase: str  #: "startup" or "skill:<name>" (allocated when that skill is created)
    releasable: bool = False  #: a learner record resource balancing may release

    def __post_init__(self) -> None:
        if not isinstance(self.module, Module) or not isinstance(self.layout, Layout):
            raise ValueError(f"request {self.tag!r}: module/layout of the wrong type")
        if not self.tag:
            raise ValueError("request with an empty tag")
        if not _PHASE.fullmatch(self.phase):
            raise ValueError(f"request {self.tag!r}: phase {self.phase!r} is not "
                             f"'startup' or 'skill:<name>'")
        if self.releasable and self.module is not Module.LEARNERS:
            raise ValueError(f"request {self.tag!r}: only Learners records are releasable")

    @property
    def skill(self) -> str | None:
        """The skill whose creation allocates this record, or None at startup."""
        return self.phase[6:] if self.phase.startswith("skill:") else None


def _check_int(key: str, value: object, lo: int) -> None:
    if not isinstance(value, int) or isinstance(value, bool) or value < lo:
        raise BudgetError(key, value, f"must be an integer >= {lo}")


@dataclass(frozen=True, kw_only=True)
class MemoryConfig:
    """The ``[memory]`` table of a robot config."""

    policy: str = "compact"  #: "paper" (buddy heap + Skills arena) or "compact" (arenas)
    buddy_min_block: int = 64  #: the buddy allocator's smallest block, bytes (power of two)
    buddy_heap_bytes: int | None = None  #: buddy heap size; None = smallest that holds the plan
    alignment: int = 8  #: allocation granularity, bytes (power of two)
    sram_bytes: int = 270_336  #: RP2040 SRAM: 264 KiB
    sdk_reserved_bytes: int = 16_384  #: kept for the Pico SDK (stack, heap, .data/.bss)
    resource_balancing: bool = True  #: release learner records at the fitness threshold

    def __post_init__(self) -> None:
        if self.policy not in POLICIES:
            raise BudgetError("memory.policy", self.policy, f"must be one of {', '.join(POLICIES)}")
        _check_int("memory.alignment", self.alignment, 1)
        _check_int("memory.buddy_min_block", self.buddy_min_block, 1)
        if self.buddy_heap_bytes is not None:
            _check_int("memory.buddy_heap_bytes", self.buddy_heap_bytes, 1)
        for key, value in (("memory.alignment", self.alignment),
                           ("memory.buddy_min_block", self.buddy_min_block),
                           ("memory.buddy_heap_bytes", self.buddy_heap_bytes)):
            if value is not None and value & (value - 1):
                raise BudgetError(key, value, "must be a power of two")
        if self.policy == "paper":  # the buddy's own checks (min block >= alignment, ...)
            BuddyAllocator.layout_for(self.buddy_heap_bytes or self.buddy_min_block,
                                      self.buddy_min_block, self.alignment)
        _check_int("memory.sram_bytes", self.sram_bytes, 1)
        _check_int("memory.sdk_reserved_bytes", self.sdk_reserved_bytes, 0)
        if self.sdk_reserved_bytes >= self.sram_bytes:
            raise BudgetError("memory.sdk_reserved_bytes", self.sdk_reserved_bytes,
                              f"leaves nothing of the {self.sram_bytes} B SRAM")
        if self.policy == "paper" and self.buddy_heap_bytes is not None and self.buddy_heap_bytes > self.sram_bytes:
            # it could never fit, and sizing it would allocate its every byte (the scratch heap, the image)
            raise BudgetError("memory.buddy_heap_bytes", self.buddy_heap_bytes,
                              f"is larger than the {self.sram_bytes} B SRAM (memory.sram_bytes) the heap lies in")
        if not isinstance(self.resource_balancing, bool):
            raise BudgetError("memory.resource_balancing", self.resource_balancing,
                              "must be true or false")

    @property
    def budget_bytes(self) -> int:
        """SRAM left to the DSM: sram_bytes - sdk_reserved_bytes."""
        return self.sram_bytes - self.sdk_reserved_bytes


