"""``[assessment]``: a promising candidate re-assessed as the median of k executions, mastery on m
of the last n assessments, and a move skill's base re-assessed after r failing learning executions
(tinydsm/model/assessment.py); all off, the paper's method, by default."""

from __future__ import annotations

import copy
import dataclasses

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tinydsm.sim.world import World
from tinydsm.model import assessment as asm
from tinydsm.model.agent import EV_LEARNED, EV_REGRESSED, Agent, memory_map, plan_hash
from tinydsm.config.robot import load_robot, parse_robot
from tinydsm.model.errors import ConfigError, shown
from tinydsm.model.skills import skill_state_layout
from tinydsm.plan.report import budget_report

from tests.config.test_config import BUILTIN
from tests.model.test_agent import CorruptCamera, IdealWorld


def robot_with(**table) -> object:
    d = copy.deepcopy(BUILTIN)
    d["assessment"] = table
    return parse_robot(d)


def with_rule(robot, **kw):
    return dataclasses.replace(robot, assessment=asm.AssessmentConfig(**kw))


# --- the config -----------------------------------------------------------------------------------


def test_the_default_is_the_papers_method_and_keeps_no_history():
    rule = load_robot().assessment
    assert rule == asm.AssessmentConfig() and rule.is_paper and not rule.keeps_history
    assert robot_with(candidate_executions=3, mastery_passes=1, mastery_window=3).assessment == \
        asm.AssessmentConfig(candidate_executions=3, mastery_passes=1, mastery_window=3)


@pytest.mark.parametrize(("key", "value"), [
    ("candidate_executions", 0), ("candidate_executions", 2), ("candidate_executions", 11),
    ("candidate_executions", 1.5), ("candidate_executions", "3"), ("candidate_executions", True),
    ("mastery_window", 0), ("mastery_window", 33), ("mastery_passes", 0), ("mastery_passes", 2),
    ("recheck_base_after", -1), ("recheck_base_after", 256), ("recheck_base_after", True),
    ("recheck_base_after", 2.5), ("typo", 1),
])
def test_a_bad_value_is_refused_naming_its_key(key, value):
    with pytest.raises(ConfigError) as err:
        robot_with(**{key: value})
    assert err.value.key == f"assessment.{key}" and shown(value) in str(err.value)


def test_the_default_plan_and_hash_are_as_before_the_options_existed():
    base = load_robot()
    plan = list(memory_map(base).requests)
    assert all(r.layout.name != "SkillStateH2" for r in plan)
    assert plan_hash(with_rule(base), plan) == plan_hash(base, plan)
    assert plan_hash(with_rule(base, candidate_executions=3), plan) != plan_hash(base, plan)
    # a config of the other options hashes as before recheck_base_after existed: its repr omits it at 0
    assert repr(asm.AssessmentConfig(mastery_window=3)) == \
        "AssessmentConfig(candidate_executions=1, mastery_passes=1, mastery_window=3)"
    assert repr(asm.AssessmentConfig(recheck_base_after=2)).endswith("mastery_window=1, recheck_base_after=2)")


def test_recheck_base_after_gives_only_the_move_skills_a_count_and_no_byte_more():
    base = load_robot()
    assert robot_with(recheck_base_after=50).assessment == asm.AssessmentConfig(recheck_base_after=50)
    rule = with_rule(base, recheck_base_after=50)
    states = {r.tag.split("/")[0][6:]: r.layout for r in memory_map(rule).requests if r.tag.endswith("/state")}
    assert {n for n, lay in states.items() if "fails" in [f.name for f in lay]} == {"ML", "MA"}  # a base and a learner
    assert states["ML"].name == "SkillStateF1" and skill_state_layout(1, False, True).size == skill_state_layout(1).size
    plan = list(memory_map(rule).requests)
    assert plan_hash(rule, plan) != plan_hash(base, list(memory_map(base).requests))


def test_a_mastery_window_adds_the_history_to_each_skill_state_and_the_budget_bills_it():
    base = load_robot()
    rule = with_rule(base, mastery_passes=1, mastery_window=3)
    assert skill_state_layout(2, True).size == skill_state_layout(2).size + 4
    states = [r for r in memory_map(rule).requests if r.tag.startswith("skill:") and r.tag.endswith("/state")]
    assert states and all(r.layout.name.startswith("SkillStateH") for r in states)
    skills_row = lambda r: next(m for m in budget_report(memory_map(r)).rows if m.name == "Skills")  # noqa: E731
    assert skills_row(rule).requested_bytes == skills_row(base).requested_bytes + 4 * len(states)


# --- the units ------------------------------------------------------------------------------------


@given(st.integers(0, (1 << 32) - 1), st.booleans(), st.integers(1, 32))
def test_the_history_keeps_the_last_n_assessments_newest_first(history, passed, window):
    h = asm.history_push(history, passed, window)
    assert h < 1 << window and h & 1 == passed and h >> 1 == history & ((1 << (window - 1)) - 1)


def test_one_of_three_needs_three_failures_in_a_row_and_two_of_three_two_passes():
    h = 0
    for passed, one_of_3, two_of_3 in [(True, True, False), (False, True, False), (True, True, True),
                                       (False, True, False), (False, True, False), (False, False, False)]:
        h = asm.history_push(h, passed, 3)
        assert (asm.mastered(h, 1), asm.mastered(h, 2)) == (one_of_3, two_of_3)


def test_the_count_of_failing_executions_runs_to_r_resets_on_a_score_and_saturates():
    n = 0
    for f, want in [(0, 1), (0, 2), (5, 0), (0, 1)]:
        n = asm.fails_next(n, f)
        assert n == want
    assert asm.fails_next(asm.RECHECK_AFTER_MAX, 0) == asm.RECHECK_AFTER_MAX
    assert asm.needs_base_recheck(3, 3) and not asm.needs_base_recheck(2, 3)
    assert not asm.needs_base_recheck(asm.RECHECK_AFTER_MAX, 0)  # r = 0: off


def test_only_a_candidate_at_least_as_fit_as_a_is_re_assessed_and_the_median_is_one_of_them():
    assert asm.needs_reassessment(10, 10, 3) and not asm.needs_reassessment(9, 10, 3)
    assert not asm.needs_reassessment(10, 0, 1)
    assert asm.median_fitness([7, 1, 5]) == 5
    with pytest.raises(ValueError):
        asm.median_fitness([1, 2])


# --- the agent ------------------------------------------------------------------------------------


def _develop(robot, seed: int, steps: int):
    agent, world = Agent(robot, seed), World(robot.world, seed)
    for _ in range(steps):
        yield agent, agent.step(world)
        world.reset_if_near_wall()


def test_a_promising_candidate_is_executed_k_times_and_the_learner_sees_their_median():
    robot = with_rule(load_robot(), candidate_executions=3)
    seen = 0
    for agent, res in _develop(robot, 2, 120):
        slot = agent.slots[res.selected]
        if res.learning and slot.steps is None and len(res.actions) == 3:
            seen += 1
            assert len(res.poses) == 4  # start, then one end per execution
            if res.accepted:
                assert slot.fitness == res.f_new
        else:
            assert len(res.actions) == 1 or slot.steps is not None
    assert seen > 10


def test_a_re_execution_whose_reading_is_refused_counts_as_fitness_0():
    # k = 3 on a fresh skill: packets 1, 2 are the execution's, 3 ends the first re-execution
    # (refused), and the second starts from that refused row: the median of (f, 0, 0) is 0
    robot = with_rule(load_robot(), candidate_executions=3)
    clean = Agent(robot, 6).step(IdealWorld())
    assert clean.f_new > 0  # the candidate scores on good packets
    res = Agent(robot, 6).step(CorruptCamera(bad_at=3))
    assert res.selected == clean.selected and res.f_new == 0
    assert res.events.count(f"bad_pose:{res.names[res.selected]}") == 2


def test_with_a_window_a_skill_is_learned_on_its_history_and_the_image_resumes():
    robot = with_rule(load_robot(), mastery_passes=1, mastery_window=3)
    saved = None
    below_but_learned = 0
    for agent, res in _develop(robot, 1, 300):
        for i, slot in enumerate(agent.slots):
            if slot is None:
                continue
            learned = bool(agent.learned_mask() >> i & 1)
            assert learned == asm.mastered(slot.state.get("history"), 1)
            below_but_learned += learned and slot.fitness < slot.spec.f_threshold
        if any(c == EV_REGRESSED for c, _ in res.codes):
            saved = (bytes(agent.memory.sram), agent.learned_mask())
    assert below_but_learned > 0  # one failure is no regression ...
    assert saved is not None  # ... three in a row are
    image, mask = saved
    assert Agent.from_image(robot, image).learned_mask() == mask  # check_image accepts the history


def test_a_skill_at_f_thr_but_not_yet_mastered_is_reassessed_not_learned():
    # 2 of 3: a skill whose fitness reached f_thr waits for a second pass with its accepted A,
    # its learner proposing nothing meanwhile
    robot = with_rule(load_robot(), mastery_passes=2, mastery_window=3)
    agent, world = Agent(robot, 1), World(robot.world, 1)
    confirmations = 0
    for _ in range(300):
        before = [(s.fitness, s.params()) if s is not None else None for s in agent.slots]
        learned = agent.learned_mask()
        res = agent.step(world)
        world.reset_if_near_wall()
        f, params = before[res.selected] or (0, [])
        if f >= robot.skills[res.selected].f_threshold and not learned >> res.selected & 1:
            confirmations += 1
            assert not res.learning and agent.slots[res.selected].params() == params
    assert confirmations > 0


def test_a_window_of_one_is_the_papers_rule():
    base = load_robot()
    plain = [(r.selected, r.f_new, r.codes) for _, r in _develop(base, 4, 150)]
    assert any(c == EV_LEARNED for *_, codes in plain for c, _ in codes)
    same = [(r.selected, r.f_new, r.codes) for _, r in _develop(with_rule(base, mastery_window=1), 4, 150)]
    assert same == plain


def test_r_failing_move_executions_execute_the_base_once_and_a_base_below_f_thr_regresses():
    """Under the first fit's world, whose load brakes 2.5 times its mass's share (where AML's and
    AMA's forces stop the robot, docs/results.md "Why relearning after the load is a step"), +380 g
    after 200 steps: after r f = 0 learning executions in a row, the
    move's step also executes its base's accepted A and assesses it; the base's fitness is that
    assessment's."""
    import json
    from pathlib import Path

    from tinydsm.config.world import WorldParams

    r = 5
    fit = Path(__file__).resolve().parents[2] / "docs/results/calibration/fit-first.json"
    world = WorldParams(**json.loads(fit.read_text())["world_fields"])  # payload_resistance 2.5
    robot = dataclasses.replace(with_rule(load_robot(), recheck_base_after=r), world=world)
    agent, world = Agent(robot, 3), World(robot.world, 3)
    names = agent.kg.names
    fails = {n: 0 for n in ("ML", "MA")}
    rechecks = regressed = 0
    for k in range(450):
        if k == 200:
            world.add_payload(380.0)
        res = agent.step(world)
        world.reset_if_near_wall()
        name = names[res.selected]
        if name not in fails or not res.learning:
            continue
        fails[name] = asm.fails_next(fails[name], res.f_new)
        base = names.index(agent.slots[res.selected].spec.base)
        if fails[name] == r:
            fails[name] = 0
            rechecks += 1
            assert res.executed == 1 << res.selected | 1 << base and len(res.actions) == 2
            assert agent.slots[base].fitness == agent.slots[base].state.get("fitness")
            regressed += (EV_REGRESSED, base) in res.codes
        else:
            assert res.executed == 1 << res.selected and len(res.actions) == 1
        assert agent.slots[res.selected].state.get("fails") == fails[name]
    assert rechecks and regressed
    Agent.from_image(robot, bytes(agent.memory.sram))  # check_image accepts the counts
