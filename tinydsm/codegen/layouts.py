"""Every record layout of a robot's plan, as the C++ structs ``dsm_layouts.hpp`` declares.

The set is derived, never listed: the layouts of ``tinydsm.model.agent.plan_allocations`` (every
record the agent allocates), the MM metadata ``tinydsm.model.memory.sizing.place_plan`` places
(arena headers, the buddy header of the ``paper`` policy, the learner slots) and, when a
buddy heap exists, the free-list link its free blocks hold; and every learner's state record
for each parameter count a skill kind has (``LEARNER_SHAPES``), whatever the robot's learners,
since the runtime's learners are compiled against all of them; and the flash snapshot's header
(tinydsm/model/persist.py), which the runtime's store reads by its offsets. Nested layouts come before the
structs that use them; otherwise the order is the plan's.
"""

from __future__ import annotations

from dataclasses import dataclass

from tinydsm.config.naming import c_identifier
from tinydsm.model.agent import plan_allocations
from tinydsm.model.layout import CType, Layout
from tinydsm.model.learners import annealing, qlearning, random
from tinydsm.model.memory.buddy import FREE_LINK
from tinydsm.model.memory.regions import MemoryMap
from tinydsm.model.memory.sizing import Placement, place_plan
from tinydsm.model.params import SKILL_KINDS, RobotConfig
from tinydsm.model.persist import SNAPSHOT_HEADER

__all__ = ["StructField", "Struct", "LEARNER_SHAPES", "learner_layouts", "robot_layouts", "structs_of"]

#: The parameter counts k of the learnable skill kinds: the learner records the runtime uses.
LEARNER_SHAPES = tuple(sorted({k for k in SKILL_KINDS.values() if k > 0}))


@dataclass(frozen=True, kw_only=True)
class StructField:
    """One member as the template writes it."""

    name: str  #: the C identifier
    ctype: str  #: a <stdint.h> type or a struct of the same header
    count: int  #: array length; 1 is a plain member
    offset: int  #: offsetof, bytes


@dataclass(frozen=True, kw_only=True)
class Struct:
    """One C struct and the numbers its static_asserts pin."""

    name: str
    size: int
    align: int
    fields: tuple[StructField, ...]


def _signature(layout: Layout) -> tuple:
    """What makes two layouts the same C struct: name, and every field, nested ones too."""
    return (layout.name, tuple(
        (f.name, f.type.name if isinstance(f.type, CType) else _signature(f.type), f.count, f.offset)
        for f in layout.fields))


def learner_layouts(robot: RobotConfig) -> tuple[Layout, ...]:
    """SaState{k}, QState{k} and RandomState{k} for every k of LEARNER_SHAPES, from the learners'
    own layout functions with the robot's parameters. O(1)."""
    return tuple(module.layout(k, params) for module, params in (
        (annealing, robot.learner.sa), (qlearning, robot.learner.q), (random, None)) for k in LEARNER_SHAPES)


def robot_layouts(robot: RobotConfig, memory: MemoryMap | None = None) -> tuple[tuple[Layout, ...], Placement]:
    """The distinct layouts of the robot's whole plan, dependencies first, and its placement
    (``memory``'s, the robot's placed plan, when the caller has it; else planned here).

    O(records). Raises ValueError when two different layouts share a name (a model bug:
    the C header could not declare both).
    """
    if memory is None:
        requests = plan_allocations(robot)
        placement = place_plan(requests, robot.memory)
    else:
        requests, placement = list(memory.requests), memory.placement
    roots = [r.layout for r in requests] + [layout for _, layout, _ in placement.meta]
    if placement.heap_bytes is not None:
        roots.append(FREE_LINK)
    roots.extend(learner_layouts(robot))
    roots.append(SNAPSHOT_HEADER)  # the flash snapshot's header (tinydsm/model/persist.py)
    seen: dict[str, tuple] = {}
    ordered: list[Layout] = []

    def visit(layout: Layout) -> None:
        sig = _signature(layout)
        if layout.name in seen:
            if seen[layout.name] != sig:
                raise ValueError(f"two different layouts are named {layout.name}")
            return
        for f in layout.fields:
            if isinstance(f.type, Layout):
                visit(f.type)
        seen[layout.name] = sig
        ordered.append(layout)

    for layout in roots:
        visit(layout)
    return tuple(ordered), placement


def structs_of(layouts: tuple[Layout, ...]) -> tuple[Struct, ...]:
    """The template's view of ``layouts``; every name passes the one naming rule."""
    return tuple(Struct(
        name=c_identifier(f"layout {layout.name}", layout.name), size=layout.size, align=layout.align,
        fields=tuple(StructField(name=c_identifier(f"layout {layout.name}.{f.name}", f.name),
                                 ctype=f.type.name, count=f.count, offset=f.offset)
                     for f in layout.fields))
        for layout in layouts)
