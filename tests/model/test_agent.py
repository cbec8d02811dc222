"""The agent loop against an ideal, noise-free world (Sec. III-D)."""

from __future__ import annotations

import dataclasses
import math

from tinydsm.model.agent import Agent, plan_allocations
from tinydsm.config.robot import load_robot
from tinydsm.model.fixed import Q16_ONE, q16_from_float, q16_wrap_deg
from tinydsm.model.sas import FORCE_MAX, Action, PosePacket

TRACK_MM = 26.0
SPEED_MM_S = 100.0  # at full force, no dead zone, equal wheels


class IdealWorld:
    """Differential drive without noise, slip or inertia: exact arcs from the commands."""

    def __init__(self) -> None:
        self.x, self.y, self.psi = 440.0, 290.0, 0.0
        self.seq = 0
        self.executed: list[Action] = []

    def read_pose(self) -> PosePacket:
        self.seq += 1
        return PosePacket(q16_from_float(self.x), q16_from_float(self.y),
                          q16_wrap_deg(q16_from_float(self.psi)), self.seq)

    def execute(self, action: Action) -> None:
        self.executed.append(action)
        c1, c2 = action
        d1 = c1.value / FORCE_MAX * SPEED_MM_S * c1.tau_ms / 1000
        d2 = c2.value / FORCE_MAX * SPEED_MM_S * c2.tau_ms / 1000
        dpsi = (d2 - d1) / TRACK_MM
        h = math.radians(self.psi)
        d = (d1 + d2) / 2
        self.x += d * math.cos(h + dpsi / 2)
        self.y += d * math.sin(h + dpsi / 2)
        self.psi += math.degrees(dpsi)


def _robot():
    return load_robot()


def test_the_first_step_creates_the_atomic_skills_and_breaks_their_tie_with_one_draw():
    agent = Agent(_robot(), seed=5)
    res = agent.step(IdealWorld())
    assert sorted(e for e in res.events if e.startswith("discovered")) == ["discovered:AMA", "discovered:AML"]
    assert agent.kg.names[res.selected] in ("AML", "AMA") and res.learning
    chosen = {Agent(_robot(), seed=s).step(IdealWorld()).selected for s in range(12)}
    assert len(chosen) == 2  # both tied skills are reachable


def test_allocation_follows_the_plan_and_happens_only_at_startup_and_creation():
    agent = Agent(_robot(), seed=1)
    world = IdealWorld()
    startup = sum(r.layout.size for r in plan_allocations(agent.robot) if r.phase == "startup")
    before = agent.memory.in_use_bytes()
    assert before >= startup
    agent.step(world)  # creates AML and AMA
    created = agent.memory.in_use_bytes()
    assert created > before
    for _ in range(3):
        res = agent.step(world)
        if not any(e.startswith(("discovered", "reacquired")) for e in res.events):
            assert agent.memory.in_use_bytes() <= created


def _learned(agent: Agent, name: str, fitness: int = Q16_ONE) -> None:
    """Mark a created skill as learned with an exact A for the ideal world."""
    i = agent.kg.names.index(name)
    slot = agent.slots[i]
    assert slot is not None
    straight = {"AML": [Q16_ONE // 2, Q16_ONE // 2], "AMA": [-Q16_ONE // 2, Q16_ONE // 2]}
    # ideal world: 50 mm at 50 mm/s takes 1000 ms; 90 deg at +-50 mm/s on a 26 mm track
    taus = {"ML": [1000], "MA": [round(math.radians(90) * TRACK_MM / 2 / 50 * 1000)]}
    for j, v in enumerate((straight | taus)[name]):
        slot.state.set("params", v, j)
    slot.state.set("fitness", fitness)


def test_a_learned_skill_is_exploited_assessed_and_its_learner_released():
    robot = _robot()
    atomic = dataclasses.replace(robot, skills=robot.skills[:2])  # AML, AMA only
    agent = Agent(atomic, seed=2)
    world = IdealWorld()
    agent.step(world)
    for name in ("AML", "AMA"):  # learned, but not perfect: (1 - f) * p_post > 0 keeps them selectable
        _learned(agent, name, fitness=q16_from_float(0.96))
    res = agent.step(world)
    assert not res.learning and res.f_new > q16_from_float(0.95)  # exploitation, still assessed
    name = agent.kg.names[res.selected]
    assert f"released:{name}" in res.events and agent.slots[res.selected].learner is None
    other = agent.step(world)
    assert other.selected != res.selected  # its novelty fell: the other learned skill is next


def _selections_of_a_perfect_skill(im_changes: dict, steps: int = 60) -> int:
    """AML and AMA learned; AMA assessed at exactly f = 1 in the ideal world (pure rotation)."""
    robot = _robot()
    atomic = dataclasses.replace(robot, skills=robot.skills[:2], im=dataclasses.replace(robot.im, **im_changes))
    agent = Agent(atomic, seed=2)
    world = IdealWorld()
    agent.step(world)
    _learned(agent, "AML", fitness=q16_from_float(0.96))
    agent.slots[agent.kg.names.index("AML")].state.set("params", Q16_ONE // 2 + 300, 1)  # a slight curve
    _learned(agent, "AMA", fitness=Q16_ONE)
    aml, ama = agent.kg.names.index("AML"), agent.kg.names.index("AMA")
    selected = [agent.step(world).selected for _ in range(steps)]
    assert Q16_ONE > agent.fitness_of(aml) >= agent.slots[aml].spec.f_threshold  # learned, not perfect
    return selected.count(ama)


def test_a_perfectly_assessed_skill_is_never_selected_again_unless_progress_has_a_floor():
    # (1 - f) * p_post = 0 at f = 1, so m = 0 and novelty cannot help (docs/paper-notes.md)
    assert _selections_of_a_perfect_skill({}) == 0
    assert _selections_of_a_perfect_skill({"progress_min": q16_from_float(0.1)}) > 0


def test_the_move_skills_are_discovered_once_their_base_skills_are_learned():
    agent = Agent(_robot(), seed=2)
    world = IdealWorld()
    agent.step(world)
    _learned(agent, "AML")
    _learned(agent, "AMA")
    res = agent.step(world)
    assert {"discovered:ML", "discovered:MA"} <= set(res.events)


def _with_ms(world) -> Agent:
    """The agent (seed 3) once its square exists: AML and AMA, then ML and MA, set learned."""
    agent = Agent(_robot(), seed=3)
    agent.step(world)
    for name in ("AML", "AMA"):
        _learned(agent, name)
    agent.step(world)
    for name in ("ML", "MA"):
        _learned(agent, name)
    agent.step(world)  # creates MS
    return agent


def test_a_sequence_monitors_each_step_skill_and_counts_it_as_executed():
    world = IdealWorld()
    agent = _with_ms(world)
    ms = agent.slots[agent.kg.names.index("MS")]
    assert ms is not None
    ml = agent.slots[agent.kg.names.index("ML")]
    runs_before = ml.state.get("executions")
    world.executed.clear()
    res = agent.perform("MS", world)
    assert len(world.executed) == 8  # (ML, MA) x 4
    assert ml.state.get("executions") == runs_before + 4
    assert res.executed == sum(1 << agent.kg.names.index(n) for n in ("ML", "MA", "MS"))
    assert res.f_new > q16_from_float(0.95)  # the ideal square closes
    assert ml.fitness > q16_from_float(0.95)


def test_a_step_skill_after_a_refused_reading_is_not_assessed_from_it():
    """MS's first segment (ML) ends on a refused packet: ML is not assessed, and neither is the
    MA after it, whose start would be that refused row; the six segments after are."""
    world = CorruptCamera(bad_at=0)
    agent = _with_ms(world)
    ml, ma = (agent.slots[agent.kg.names.index(n)] for n in ("ML", "MA"))
    before = ml.state.get("executions"), ma.state.get("executions")
    world.bad_at = world.seq + 2  # the start reading, then the one after ML
    agent.perform("MS", world)
    assert agent.state.get("bad_poses") == 1
    assert (ml.state.get("executions") - before[0], ma.state.get("executions") - before[1]) == (3, 3)


def test_a_skill_whose_prerequisite_regresses_leaves_the_pool():
    robot = dataclasses.replace(_robot(), initial_action="empty")
    agent = Agent(robot, seed=4)
    world = IdealWorld()
    agent.step(world)
    _learned(agent, "AML")
    agent.step(world)
    ml = agent.kg.names.index("ML")
    assert agent.slots[ml] is not None
    agent.slots[agent.kg.names.index("AML")].state.set("fitness", 0)
    res = agent.step(world)
    assert not res.pool >> ml & 1


class CorruptCamera(IdealWorld):
    """An ideal world whose camera sends one packet outside the pose domain."""

    def __init__(self, bad_at: int) -> None:
        super().__init__()
        self.bad_at = bad_at

    def read_pose(self) -> PosePacket:
        p = super().read_pose()
        return PosePacket(1 << 30, p.y, p.psi, p.seq) if p.seq == self.bad_at else p


def test_a_packet_outside_the_pose_domain_makes_no_decision_and_is_counted():
    good, bad = Agent(_robot(), seed=2), Agent(_robot(), seed=2)
    good.step(IdealWorld())
    res = bad.step(CorruptCamera(bad_at=2))  # the step's end reading
    assert "bad_pose:" + bad.kg.names[res.selected] in res.events
    assert not res.accepted and res.f_new == 0 == bad.fitness_of(res.selected)
    assert bad.state.get("bad_poses") == 1 and bad.pose_buf.get("valid", 2) == 0
    assert bad.slots[res.selected].learner.get("temperature") == bad.robot.learner.sa.T_start
    sa = good.robot.learner.sa  # the same step on good packets did update the learner
    assert good.slots[res.selected].learner.get("temperature") == sa.T_start - sa.T_step
    res = bad.step(IdealWorld())  # and the next reading is used again
    assert not any(e.startswith("bad_pose") for e in res.events)
