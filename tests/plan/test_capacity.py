"""The capacity's cache (tinydsm/plan/capacity.py): no plan reads a field of UNPLANNED, so
robots that differ only there may share one search."""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import pytest

from tinydsm.config.robot import load_robot
from tinydsm.model.params import RobotConfig
from tinydsm.plan.capacity import UNPLANNED, plan_total, search, skill_capacity
from tinydsm.plan.scale import with_copies

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
ROBOTS = [load_robot(), load_robot(EXAMPLES / "millirobot-written.toml"), load_robot(EXAMPLES / "millirobot-led.toml")]


class _Poison:
    """Stands for a field no plan may read: any use of it fails, naming the field."""

    def __init__(self, name: str) -> None:
        object.__setattr__(self, "name", name)

    def _read(self, *_args):
        raise AssertionError(f"the plan read robot.{object.__getattribute__(self, 'name')}")

    def __getattr__(self, attr):
        self._read()

    __eq__ = __ne__ = __lt__ = __le__ = __gt__ = __ge__ = __hash__ = __bool__ = __len__ = __iter__ = _read
    __int__ = __index__ = __float__ = __contains__ = __getitem__ = __add__ = __radd__ = _read


def _poisoned(robot: RobotConfig) -> RobotConfig:
    out = copy.copy(robot)
    for name in UNPLANNED:
        object.__setattr__(out, name, _Poison(name))
    return out


def test_unplanned_names_fields_of_the_robot():
    assert UNPLANNED < {f.name for f in dataclasses.fields(RobotConfig)}


@pytest.mark.parametrize("robot", ROBOTS, ids=[r.name for r in ROBOTS])
@pytest.mark.parametrize("policy", ["compact", "paper"])
def test_no_plan_reads_an_unplanned_field(robot, policy):
    memory = dataclasses.replace(robot.memory, policy=policy)
    template = robot.skills[-1].name
    for k in (0, 7):
        grown = with_copies(robot, template, k)
        assert plan_total(_poisoned(grown), memory) == plan_total(grown, memory)
    budget = plan_total(robot, memory) + 4000
    assert search(_poisoned(robot), template, memory, budget) == search(robot, template, memory, budget)


def test_a_robot_unlike_in_unplanned_fields_only_shares_the_search_and_others_do_not():
    base = load_robot()
    memory, budget = base.memory, base.memory.budget_bytes
    other_world = dataclasses.replace(base, name="other", im=dataclasses.replace(base.im, beta=2 * base.im.beta),
                                      world=dataclasses.replace(base.world, camera_sigma_mm=2.0))
    assert skill_capacity(other_world, "ML", memory, budget) is skill_capacity(base, "ML", memory, budget)
    fewer = dataclasses.replace(base, skills=base.skills[:-1])
    assert skill_capacity(fewer, "ML", memory, budget) == search(fewer, "ML", memory, budget)
    assert skill_capacity(fewer, "ML", memory, budget) != skill_capacity(base, "ML", memory, budget)
    assert skill_capacity(base, "ML", memory, budget - 1000) == search(base, "ML", memory, budget - 1000)


@pytest.mark.parametrize("heap, count", [(1024, 0), (4096, 19)])
def test_a_buddy_heap_the_config_fixes_is_named_as_the_limit(heap, count):
    """The built-in robot's heap records fill 1 KiB exactly: no more ML fits the fixed heap, and
    it is the config's memory.buddy_heap_bytes that says so, not the heap's 2^15 blocks."""
    robot = load_robot()
    memory = dataclasses.replace(robot.memory, policy="paper", buddy_heap_bytes=heap)
    cap = search(robot, "ML", memory, memory.budget_bytes)
    assert cap.count == count
    assert cap.limited_by == f"memory.buddy_heap_bytes: a heap of {heap:,} B"
    assert plan_total(with_copies(robot, "ML", count), memory) is not None
    assert plan_total(with_copies(robot, "ML", count + 1), memory) is None
    auto = dataclasses.replace(memory, buddy_heap_bytes=None, buddy_min_block=8)  # at most 256 KiB
    # the same search for both heaps (auto drops the heap's size): skill_capacity, the search
    # kept for the process, runs it once (the test above holds it to a fresh search)
    assert skill_capacity(robot, "ML", auto, 1 << 20).limited_by == "the buddy heap: at most 2^15 minimum blocks"


@pytest.mark.parametrize("memory", [{}, {"policy": "paper"}, {"policy": "paper", "buddy_heap_bytes": 4096}],
                         ids=["compact", "paper", "paper-4KiB-heap"])
def test_a_search_that_starts_from_another_budget_s_plans_finds_what_a_fresh_one_finds(memory, monkeypatch):
    """The budget command searches twice (its budget, then the firmware's RAM beside it) over the
    same plans: the answer, its unit and its limit must not depend on which budget came first."""
    import random

    import tinydsm.plan.capacity as capacity

    # Every search here plans the built-in robot with k more ML: each k's total is placed once
    # for the whole test. Which k a search asks for, and so its answer, is its own: a fresh
    # search still starts from no plans (its totals dict is empty), a shared one from others'.
    placed: dict = {}
    real = capacity.plan_total
    monkeypatch.setattr(capacity, "plan_total", lambda r, m: placed[len(r.skills)] if len(r.skills) in placed
                        else placed.setdefault(len(r.skills), real(r, m)))
    robot = load_robot()
    mem = dataclasses.replace(robot.memory, **memory)
    budgets = [253_952, 249_856, 123_457, 50_000, 10_000, 2_000, 1_000, 900]
    fresh = {b: search(robot, "ML", mem, b) for b in budgets}
    rng = random.Random(7)
    for _ in range(3):
        rng.shuffle(budgets)
        shared: dict = {}
        assert {b: search(robot, "ML", mem, b, shared) for b in budgets} == fresh


def test_the_second_search_near_the_first_places_few_plans(monkeypatch):
    """From the plans of the budget's search, the firmware's (4,096 B less) places at most 3."""
    import tinydsm.plan.capacity as capacity

    robot, shared = load_robot(), {}
    search(robot, "ML", robot.memory, 253_952, shared)
    placed = []
    real = capacity.plan_total
    monkeypatch.setattr(capacity, "plan_total", lambda *a: placed.append(1) or real(*a))
    assert search(robot, "ML", robot.memory, 249_856, shared).count == 2_423 and len(placed) <= 3
