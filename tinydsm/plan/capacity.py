"""How many more skills fit: found by planning the robot that has them, not by estimating.

Each skill costs its own records (state, fitness vectors, scheduler entry,
learner) and grows records of the whole agent: its KG row and edges, its
skill table entry, a bit in every skill set, a slot in the KG work buffer.
So the capacity for more skills like ``template`` is the largest k for which
the plan of ``with_copies(robot, template, k)`` fits the budget, and at most
what the representation holds (MAX_SKILLS skills in all; under ``paper``, a
buddy heap of at most 2^15 minimum blocks, or of the config's ``memory.buddy_heap_bytes``).
The search evaluates O(log k) whole plans, each O(n + k).

The plan reads no robot field of UNPLANNED: robots that differ only there (another world, IM
or name) have the same capacity, found once per process and then reused, as a config sweep
or fuzz budgets many of them. tests/plan/test_capacity.py poisons those fields to show that
no plan reads them.
"""

from __future__ import annotations

import dataclasses

from tinydsm.model.agent import plan_allocations
from tinydsm.model.errors import BudgetError
from tinydsm.model.kg import MAX_SKILLS
from tinydsm.model.memory.buddy import MAX_LEAVES
from tinydsm.model.memory.requests import MemoryConfig
from tinydsm.model.memory.sizing import place_plan
from tinydsm.model.params import RobotConfig

from .report import Capacity
from .scale import copies

__all__ = ["UNPLANNED", "skill_capacity", "search", "plan_total"]

#: The RobotConfig fields no plan reads (tinydsm.model.agent.plan_allocations).
UNPLANNED = frozenset({"name", "im", "world", "initial_action", "pins", "firmware", "pose_samples", "persist"})
#: The capacities found in this process, by everything else (at most _KEPT of them).
_FOUND: dict[tuple, Capacity] = {}
#: The plans' totals placed in this process, by robot, template and memory: a search for
#: another budget (the firmware's RAM beside the [memory] budget) starts from them.
_TOTALS: dict[tuple, dict[int, int | None]] = {}
_KEPT = 64


def plan_total(robot: RobotConfig, memory: MemoryConfig) -> int | None:
    """Bytes of the robot's whole image under ``memory``; None if the buddy heap cannot hold it."""
    try:
        return place_plan(plan_allocations(robot), memory).total
    except BudgetError as exc:
        if exc.key == "memory.buddy_heap_bytes":
            return None
        raise


def skill_capacity(robot: RobotConfig, template: str, memory: MemoryConfig, budget: int) -> Capacity:
    """More skills like ``template`` that fit ``budget`` bytes, and what limits them."""
    planned = tuple(getattr(robot, f.name) for f in dataclasses.fields(robot) if f.name not in UNPLANNED)
    key = (planned, template, memory, budget)
    if key not in _FOUND:
        if len(_FOUND) >= _KEPT:
            _FOUND.clear()
            _TOTALS.clear()
        _FOUND[key] = search(robot, template, memory, budget, _TOTALS.setdefault(key[:3], {}))
    return _FOUND[key]


def search(robot: RobotConfig, template: str, memory: MemoryConfig, budget: int,
           totals: dict[int, int | None] | None = None) -> Capacity:
    """skill_capacity without the cache: the search itself. ``totals`` holds the plans placed
    so far for this robot, template and memory (k more skills: the total, or None), and gains
    this search's."""
    totals = {} if totals is None else totals
    made: tuple = ()  # the most copies made so far: a plan of k copies takes the first k

    def total(k: int) -> int | None:
        nonlocal made
        if k not in totals:
            if k > len(made):
                made = copies(robot, template, k)
            # with_copies(robot, template, k), its copies made once per search, not once per plan
            totals[k] = plan_total(dataclasses.replace(robot, skills=robot.skills + made[:k]), memory)
        return totals[k]

    def fits(k: int) -> bool:
        t = total(k)
        return t is not None and t <= budget

    def unit(k: int) -> int:
        """Mean bytes per added skill over the first k (ceil); 0 when the heap cannot hold k."""
        t = total(k)
        return 0 if t is None else -(-(t - t0) // k)

    kmax = MAX_SKILLS - len(robot.skills)
    t0 = total(0)
    assert t0 is not None  # the robot's own plan was placed before capacity is asked for
    probe = min(kmax, 64)
    t_probe = total(probe)
    if t_probe is None:  # a heap of fixed size (memory.buddy_heap_bytes) full before: the count is below
        guess, base = probe, 0
    else:
        reach = budget
        if memory.policy == "paper":  # the heap is at most 2^15 minimum blocks: start the search below that
            reach = min(budget, t0 + MAX_LEAVES * memory.buddy_min_block)
        # extrapolate from the largest plan placed: the probe, or a plan near this answer that a
        # search for another budget placed (the gallop's first step is then small)
        base = max(k for k, t in totals.items() if t is not None)
        guess = max(0, min(kmax, (reach - t0) * base // max(1, totals[base] - t0))) if base else 0
    # the gallop's first step: a 64th of the way the guess extrapolated; from the probe, no more
    # than the guess moves when extrapolated from half the probe (a small plan), an estimate of
    # its error: a few skills where each costs about the same
    step0, half = max(1, abs(guess - base) // 64), probe // 2
    if base == probe > 1 and total(half) is not None:
        step0 = max(1, min(step0, abs(guess - (reach - t0) * half // max(1, total(half) - t0))))
    lo = max((k for k in totals if fits(k)), default=0)
    hi = min((k for k in totals if k > lo and not fits(k)), default=None)
    if hi is not None and fits(lo) and hi - lo <= max(1, lo // 64):
        pass  # plans already placed on both sides of the answer, close: bisect between them
    # gallop from the guess to a bracket lo (fits) < hi (does not), then bisect
    elif fits(guess):
        lo, step = guess, step0
        hi = min(kmax, lo + step)
        while hi > lo and fits(hi):
            lo, step = hi, step * 2
            hi = min(kmax, lo + step)
        if hi == lo:  # everything up to kmax fits
            return Capacity(skill=template, count=kmax, instance_bytes=unit(kmax),
                            limited_by=f"representation: at most {MAX_SKILLS:,} skills (uint16 indices)")
    else:
        hi, step = guess, step0
        lo = max(0, hi - step)
        while lo > 0 and not fits(lo):
            hi, step = lo, step * 2
            lo = max(0, hi - step)
        if lo == 0 and not fits(0):
            return Capacity(skill=template, count=0, instance_bytes=unit(1), limited_by="memory")
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if fits(mid) else (lo, mid)
    limited = "memory" if total(hi) is not None else _heap_limit(memory)
    return Capacity(skill=template, count=lo, instance_bytes=unit(max(lo, 1)), limited_by=limited)


def _heap_limit(memory: MemoryConfig) -> str:
    """What caps the buddy heap that could not hold more: the config's fixed size, or the 2^15 blocks."""
    if memory.buddy_heap_bytes is not None:
        return f"memory.buddy_heap_bytes: a heap of {memory.buddy_heap_bytes:,} B"
    return "the buddy heap: at most 2^15 minimum blocks"
