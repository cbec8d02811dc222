"""The cost of a DSM step on the Cortex-M0+, per selected skill, from a replayed run.

``step_costs(robot)`` runs the three-way lockstep (tinydsm.toolchain.verify.lockstep with the
target: every step checked against the model while it is measured) and groups each
``dsm_replay_step`` call's instructions, estimated cycles (tinydsm/toolchain/cycles.py) and
painted stack mark by the skill the step selected. The figures are the target's only
when the run stayed identical; a divergence raises.
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass

from tinydsm.config import rp2040
from tinydsm.model.params import RobotConfig

__all__ = ["SkillCycles", "StepCosts", "step_costs", "skill_cycles", "step_stack_bound", "IO_FUNCTIONS"]

#: The dsm_io implementations an indirect call of a step can reach (csrc/api/agent.cpp,
#: tinydsm/codegen/templates/target/mailbox.cpp.j2), by a fragment of their (mangled) names.
IO_FUNCTIONS = ("replay_read_pose", "replay_execute", "callback_read_pose", "callback_execute",
                "mailbox_read_pose", "mailbox_execute")


@dataclass(frozen=True, kw_only=True)
class SkillCycles:
    """The steps that selected one skill."""

    skill: str
    steps: int
    min: int  #: cycles
    median: int
    max: int
    median_instructions: int

    @property
    def median_us(self) -> float:
        """The median step's time at the firmware's clock (rp2040.SDK_CLOCK_HZ), in µs."""
        return self.median * 1e6 / rp2040.SDK_CLOCK_HZ

    def as_json(self) -> dict:
        return {"skill": self.skill, "steps": self.steps, "cycles_min": self.min, "cycles_median": self.median,
                "cycles_max": self.max, "instructions_median": self.median_instructions,
                "median_us": round(self.median_us, 2)}


@dataclass(frozen=True, kw_only=True)
class StepCosts:
    """A run's step costs: per skill, in the robot's skill order, and the stack's mark."""

    divider: str  #: "libgcc" or "sdk" (tinydsm/toolchain/target.py)
    seeds: tuple[int, ...]
    minutes: float
    steps: int
    skills: tuple[SkillCycles, ...]
    stack_bytes: int  #: the highest painted mark of any step

    def of(self, skill: str) -> SkillCycles | None:
        return next((s for s in self.skills if s.skill == skill), None)


def step_stack_bound(elf, function: str = "dsm_replay_step") -> int | None:
    """The static stack bound of a step (tinydsm.toolchain.stack_bound), its indirect calls resolved:
    the step's only indirect calls are the dsm_io callbacks, so each is taken to reach any
    dsm_io implementation of the image (the callback dsm_io's own, the mailbox's). An
    over-approximation; None when the graph is still unbounded. O(graph)."""
    from tinydsm.toolchain.stack_bound import StackGraph, stack_graph

    graph = stack_graph(elf)
    io = frozenset(f for f in graph.frames if any(k in f for k in IO_FUNCTIONS))
    user = frozenset(f for f in io if "mailbox_" in f)  # what the callback dsm_io's pointers reach

    def reach(f: str) -> frozenset[str]:
        return user if "callback_" in f else io

    calls = {f: frozenset(graph.calls.get(f, ())) | (reach(f) if f in graph.unknown else frozenset())
             for f in set(graph.calls) | set(graph.unknown)}
    return StackGraph(frames=graph.frames, calls=calls, unknown=frozenset()).bound(function)


def step_costs(robot: RobotConfig, *, seeds: tuple[int, ...] = (1,), minutes: float = 3.0, divider: str = "sdk",
               target=None) -> StepCosts:
    """Measure every step of a ``minutes`` run of ``robot`` per seed on its target image
    with ``divider``'s cost model. O(steps * step cost); about 2 ms a step.

    ``target``: a loaded Target to use (e.g. with ``profile`` set), else the cached one.
    Raises RuntimeError when a side diverges from the model (then no figure is valid).
    """
    from tinydsm.toolchain.native import module_for
    from tinydsm.toolchain.verify import lockstep

    from .target_agent import target_for

    tgt = target if target is not None else target_for(robot, divider=divider)
    costs: list = []
    steps = 0
    for seed in seeds:
        run = lockstep(robot, seed, minutes, module=module_for(robot), target=tgt)
        if run.divergence is not None:
            raise RuntimeError(f"seed {seed}: {run.divergence.line()}")
        steps += run.steps
        costs += run.costs
    return StepCosts(divider=tgt.divider, seeds=tuple(seeds), minutes=minutes, steps=steps,
                     skills=skill_cycles(robot, costs), stack_bytes=max((c.stack_bytes for c in costs), default=0))


def skill_cycles(robot: RobotConfig, costs) -> tuple[SkillCycles, ...]:
    """``costs`` (tinydsm.toolchain.verify.StepCost, each target step's) grouped by the skill
    the step selected, in the robot's skill order; a skill no step selected has no row. The
    median is the lower one (a step's cycles, never a mean of two)."""
    by_skill: dict[str, list] = {}
    for c in costs:
        by_skill.setdefault(c.skill, []).append(c)
    rows = []
    for spec in robot.skills:
        cs = by_skill.get(spec.name)
        if not cs:
            continue
        cycles = sorted(c.cycles for c in cs)
        rows.append(SkillCycles(skill=spec.name, steps=len(cs), min=cycles[0], median=int(statistics.median_low(cycles)),
                                max=cycles[-1],
                                median_instructions=int(statistics.median_low(c.instructions for c in cs))))
    return tuple(rows)
