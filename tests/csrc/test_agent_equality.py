"""The C++ agent is the model, image for image: the Python Agent runs in the world while the
runtime built for the same config replays each step's recorded packets (dsm_replay_step);
after every step the whole SRAM image, the step's results and its actions must be equal.

Also: dsm_init writes the model's fresh image, dsm_check_image refuses what Agent.from_image
refuses, and random byte flips of a mid-run image give a code or a step, never a crash (the
sanitizer rerun, test_sanitized.py, runs this file on the ASan/UBSan build)."""

from __future__ import annotations

import dataclasses
import os
import shutil

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tinydsm.sim.world import World
from tinydsm.model.agent import Agent
from tinydsm.model.errors import ImageError
from tinydsm.model.params import RobotConfig
from tinydsm.config.robot import load_robot
from tinydsm.plan.scale import with_copies
from tinydsm.plan.report import budget_report

from tests.csrc.conftest import NATIVE_SO

pytestmark = pytest.mark.skipif(shutil.which("g++") is None and not os.environ.get(NATIVE_SO),
                                reason="g++ is not installed (scripts/toolchain installs it)")

#: Agent codes of tinydsm.h (DSM_E_*; csrc/src/result.hpp, StepError).
REPLAY_EXHAUSTED, ACTIONS_FULL, IMAGE_SIZE, IMAGE_MAGIC, IMAGE_VERSION, PLAN_HASH = 65, 66, 67, 68, 69, 70
BOOKKEEPING, ARGUMENT, CORRUPT, POOL_EMPTY = 74, 73, 72, 71
MAX_ACTIONS = 128
#: The bytes CAgent keeps after its dsm_step_info, which no step may write.
GUARD = bytes(range(0xA0, 0xC0))


def robot_of(policy: str = "compact", learner: str = "sa"):
    r = load_robot().with_learner(learner)
    return dataclasses.replace(r, memory=dataclasses.replace(r.memory, policy=policy))


def module_for(robot, native):
    """The built runtime of ``robot``: the session's own for the built-in robot (the sanitizer
    build in the rerun), else a plain build of its own (skipped in the rerun)."""
    if robot == load_robot():
        return native
    if os.environ.get(NATIVE_SO):
        pytest.skip("the sanitizer rerun covers the built-in robot's build")
    from tinydsm.toolchain import native_build

    return native_build.load(robot)


class CAgent:
    """The runtime's agent on its own image."""

    def __init__(self, native, seed: int) -> None:
        self.ffi, self.lib = native.ffi, native.lib
        self.image = bytearray(self.lib.dsm_image_bytes())
        self.buf = self.ffi.from_buffer("uint8_t[]", self.image)
        # the step info with a guard after it: no step writes past its DSM_MAX_EVENTS events
        size = self.ffi.sizeof("dsm_step_info")
        self._info = self.ffi.new("uint8_t[]", size + len(GUARD))
        self.ffi.memmove(self._info + size, GUARD, len(GUARD))
        self.info = self.ffi.cast("dsm_step_info *", self._info)
        self.actions = self.ffi.new("dsm_command[]", 2 * MAX_ACTIONS)
        self.rc_init = self.lib.dsm_init(self.buf, len(self.image), seed)

    def replay(self, packets, max_actions: int = MAX_ACTIONS) -> int:
        poses = self.ffi.new("dsm_pose[]", [(p.x, p.y, p.psi, p.seq) for p in packets] or 1)
        return self.lib.dsm_replay_step(self.buf, len(self.image), poses, len(packets), self.ffi.NULL, 0,
                                        self.actions, max_actions, self.info)

    def guard_intact(self) -> bool:
        return bytes(self.ffi.buffer(self._info))[-len(GUARD):] == GUARD

    def events(self) -> list[tuple[int, int]]:
        return [(self.info.events[j].code, self.info.events[j].skill) for j in range(min(self.info.n_events, 64))]

    def executed(self) -> list[tuple[tuple[int, int], tuple[int, int]]]:
        a = self.actions
        return [((a[2 * j].value, a[2 * j].tau_ms), (a[2 * j + 1].value, a[2 * j + 1].tau_ms))
                for j in range(self.info.n_actions)]


def where(agent: Agent, offset: int) -> str:
    """The record holding image byte ``offset``, as the budget report places it."""
    for rec in budget_report(agent.memory).records:
        if rec.address <= offset < rec.address + rec.allocated_bytes:
            return f"{rec.tag} ({rec.layout}) + {offset - rec.address}"
    return "no record"


def first_difference(py: bytes, c: bytes) -> int | None:
    if py == c:
        return None
    return next(i for i, (x, y) in enumerate(zip(py, c)) if x != y)


def replay_alike(c, agent: Agent, res, k: int) -> None:
    """Step ``k``'s packets replayed into the runtime: its return code, its whole image, its
    step info, events and executed actions are the model's."""
    rc = c.replay(res.poses)
    assert rc == 0, f"step {k}: the runtime returned {rc}"
    d = first_difference(bytes(agent.memory.sram), bytes(c.image))
    assert d is None, (f"step {k}: images differ first at byte {d}, {where(agent, d)}: "
                       f"Python {agent.memory.sram[d]}, C++ {c.image[d]}")
    info = c.info
    assert (info.step, info.selected, info.f_new, bool(info.learning), bool(info.accepted), info.n_poses,
            info.pool_count) == (res.step, res.selected, res.f_new, res.learning, res.accepted,
                                 len(res.poses), bin(res.pool).count("1")), f"step {k}"
    assert info.n_events == len(res.codes) and c.events() == list(res.codes)[:64], f"step {k}"
    assert c.executed() == [tuple((m.value, m.tau_ms) for m in a) for a in res.actions], f"step {k}"
    assert c.guard_intact(), f"step {k}: the step wrote past its dsm_step_info ({info.n_events} events)"


def lockstep(native, robot, seed: int, steps: int, payload: tuple[int, float] | None = None) -> dict:
    """Run both agents for ``steps`` steps; fail at the first difference. Returns the count of
    each event code, and under ("selected", i) how often skill i was selected.

    ``payload`` = (step, grams) adds a load to the robot before that step (a load-change
    experiment, Sec. V-B): the packets change, the runtime only ever sees them."""
    agent = Agent(robot, seed)
    world = World(robot.world, seed)
    c = CAgent(native, seed)
    assert c.rc_init == 0
    assert first_difference(bytes(agent.memory.sram), bytes(c.image)) is None
    seen: dict = {}
    for k in range(steps):
        if payload is not None and k == payload[0]:
            world.add_payload(payload[1])
        res = agent.step(world)
        world.reset_if_near_wall()
        replay_alike(c, agent, res, k)
        for code, _ in res.codes:
            seen[code] = seen.get(code, 0) + 1
        seen["selected", res.selected] = seen.get(("selected", res.selected), 0) + 1
        seen["most events"] = max(seen.get("most events", 0), len(res.codes))
    assert c.lib.dsm_check_image(c.buf, len(c.image)) == 0
    return seen


def test_a_fresh_image_is_the_models(native):
    robot = load_robot()
    for seed in (0, 1, 2**64 - 1):
        c = CAgent(native, seed)
        assert c.rc_init == 0 and bytes(c.image) == bytes(Agent(robot, seed).memory.sram)
    assert native.lib.dsm_image_bytes() == len(Agent(robot, 0).memory.sram)


@pytest.mark.parametrize("policy, learner", [("compact", "sa"), ("paper", "sa"), ("paper", "q"),
                                             ("compact", "random")])
def test_the_runtime_holds_the_models_image_after_every_step(native, policy, learner):
    robot = robot_of(policy, learner)
    seen = lockstep(module_for(robot, native), robot, seed=7, steps=150)
    assert seen.get(1, 0) >= 2  # at least both atomic skills were discovered: the run went somewhere


def test_resource_balancing_releases_and_reacquires_alike(native):
    robot = robot_of("paper", "sa")
    seen = lockstep(module_for(robot, native), robot, seed=3, steps=400, payload=(200, 380.0))
    assert seen.get(4) and seen.get(3) and seen.get(5), "the run released, regressed and reacquired nothing"


def test_a_robot_with_only_atomic_skills(native):
    base = load_robot()
    robot = dataclasses.replace(base, name="atomics", skills=base.skills[:2])
    lockstep(module_for(robot, native), robot, seed=5, steps=100)


def test_prerequisites_reached_by_several_paths_run_alike(native):
    """ML requiring AML, AMA and MA, MS all four: pred(MS)'s walk meets AML, AMA and MA twice
    each, and its stack of n entries must still hold it (kg.query_pred) on both sides."""
    base = load_robot()
    requires = {"ML": ("AML", "AMA", "MA"), "MS": ("AML", "AMA", "MA", "ML")}
    robot = dataclasses.replace(base, name="redundant", skills=tuple(
        dataclasses.replace(s, requires=requires.get(s.name, s.requires)) for s in base.skills))
    seen = lockstep(module_for(robot, native), robot, seed=2, steps=80)
    assert seen.get(1) == 5  # every skill discovered: MS was scored, its pred walked, in the pool


def test_counters_at_the_uint32_top_stay_there_alike(native):
    """The step count, each created skill's executions and scheduler count at 2^32 - 1 (136
    years of steps at 1 Hz): a step leaves them there (agent._sat_inc), on both sides."""
    robot, top = load_robot(), 0xFFFF_FFFF
    agent, world = Agent(robot, 11), World(robot.world, 11)
    for _ in range(20):
        agent.step(world)
        world.reset_if_near_wall()
    agent.state.set("step", top)
    for slot in agent.slots:
        if slot is not None:
            slot.state.set("executions", top)
            slot.sched.set("count", top)
    agent = Agent.from_image(robot, bytes(agent.memory.sram))  # the image check accepts it
    c = CAgent(native, 0)
    c.image[:] = agent.memory.sram
    res = agent.step(world)
    replay_alike(c, agent, res, 0)
    slot = agent.slots[res.selected]
    assert (agent.step_count, slot.state.get("executions"), slot.sched.get("count")) == (top, top, top)


def test_the_thousand_skill_robot(native):
    robot = with_copies(load_robot(), "ML", 995)
    assert len(robot.skills) == 1000
    seen = lockstep(module_for(robot, native), robot, seed=2, steps=200)
    assert seen.get(1, 0) > 900  # ML was learned and its copies entered the pool
    assert seen["most events"] > 64  # a step with more events than dsm_step_info stores (its guard held)


def test_changed_parameters_change_the_runtime_as_they_change_the_model(native):
    """Another IM parameter, a random initial A and a sequence that reads no pose between its
    steps: the generated tables change, and the runtime built from them follows the model step
    for step (a run that differs from the built-in robot's from the first step on)."""
    base = load_robot()
    skills = tuple(dataclasses.replace(s, monitor_steps=False, repeat=2) if s.kind == "sequence" else s
                   for s in base.skills)
    robot = dataclasses.replace(base, initial_action="random", skills=skills,
                                im=dataclasses.replace(base.im, beta=2 * base.im.beta))
    seen = lockstep(module_for(robot, native), robot, seed=7, steps=300)
    assert seen.get(("selected", len(robot.skills) - 1)), "the sequence was never executed"
    a, b = Agent(base, 7), Agent(robot, 7)
    assert bytes(a.memory.sram) != bytes(b.memory.sram)  # the plan hash differs
    wa, wb = World(base.world, 7), World(robot.world, 7)
    assert a.step(wa).actions != b.step(wb).actions  # random A from the first creation on


class TurnedCamera:
    """The world seen by a camera turned by 180 deg (x, y negated, psi + 180: a rigid change of
    frame, so the robot develops as before but starts at psi = -180), with every ``every``-th
    packet's heading put outside the pose domain."""

    def __init__(self, world: World, every: int) -> None:
        self.world, self.every, self.n = world, every, 0

    def read_pose(self):
        from tinydsm.model.fixed import DEG_180, q16_wrap_deg
        from tinydsm.model.sas import PSI_MAX, PosePacket

        p = self.world.read_pose()
        self.n += 1
        psi = PSI_MAX + 1 if self.n % self.every == 0 else q16_wrap_deg(p.psi + DEG_180)
        return PosePacket(-p.x, -p.y, psi, p.seq)

    def execute(self, action) -> None:
        self.world.execute(action)

    def reset_if_near_wall(self) -> bool:
        return self.world.reset_if_near_wall()


def test_the_pose_median_runs_alike(native):
    """pose_samples = 5 on a noisy camera, with a refused packet now and then: every reading
    takes five packets, and the runtime keeps the model's medians (psi across +-180 deg too)."""
    base = load_robot()
    robot = dataclasses.replace(base, pose_samples=5,
                                world=dataclasses.replace(base.world, camera_sigma_mm=2.0, camera_sigma_deg=2.0))
    seed = 7
    agent, world = Agent(robot, seed), TurnedCamera(World(robot.world, seed), every=97)
    c = CAgent(module_for(robot, native), seed)
    assert c.rc_init == 0 and bytes(c.image) == bytes(agent.memory.sram)
    bad = straddled = 0
    for k in range(150):
        res = agent.step(world)
        world.reset_if_near_wall()
        assert len(res.poses) % 5 == 0
        for j in range(0, len(res.poses), 5):
            psis = [p.psi for p in res.poses[j:j + 5]]
            straddled += max(psis) > (170 << 16) and min(psis) < -(170 << 16)
        replay_alike(c, agent, res, k)
        assert c.events() == list(res.codes), f"step {k}"
        bad += any(code == 6 for code, _ in res.codes)
    assert bad and agent.state.get("bad_poses") >= bad  # refusals happened, counted once a reading
    assert straddled, "no reading crossed +-180 deg: the wrap went untested"


@pytest.mark.parametrize("rule", [dict(candidate_executions=3, mastery_passes=1, mastery_window=3),
                                  dict(candidate_executions=5, mastery_passes=3, mastery_window=4)])
def test_the_assessment_options_run_alike(native, rule):
    """[assessment] on a noisy camera with a refused packet now and then: promising candidates
    executed k times (a refusal among them counts 0), the mastery history in every skill state,
    learned and regressed on m of n; the runtime's image, results and events are the model's."""
    from tinydsm.model.assessment import AssessmentConfig

    base = load_robot()
    robot = dataclasses.replace(base, assessment=AssessmentConfig(**rule),
                                world=dataclasses.replace(base.world, camera_sigma_mm=0.5, camera_sigma_deg=0.5))
    seed = 1
    agent, world = Agent(robot, seed), TurnedCamera(World(robot.world, seed), every=61)
    c = CAgent(module_for(robot, native), seed)
    assert c.rc_init == 0 and bytes(c.image) == bytes(agent.memory.sram)
    again = regressed = 0
    for k in range(300):
        res = agent.step(world)
        world.reset_if_near_wall()
        replay_alike(c, agent, res, k)
        assert c.info.n_actions == len(res.actions) and c.events() == list(res.codes), f"step {k}"
        again += res.learning and len(res.actions) == rule["candidate_executions"]
        regressed += any(code == 3 for code, _ in res.codes)
    assert again and regressed, (again, regressed)


@pytest.mark.parametrize("rule", [dict(recheck_base_after=1),
                                  dict(recheck_base_after=3, candidate_executions=3, mastery_passes=3, mastery_window=3)])
def test_the_base_recheck_runs_alike(native, rule):
    """[assessment] recheck_base_after under the first fit's world with +380 g after 200 steps, the
    load braking 2.5 times its mass's share (where it stops the robot):
    the move skills' failing executions counted in their states, the base skill executed and
    assessed after r of them, regressing and reacquiring its learner; the runtime's image,
    results and events are the model's, alone and with the other assessment options."""
    import json
    from pathlib import Path

    from tinydsm.config.world import WorldParams
    from tinydsm.model.assessment import AssessmentConfig

    fit = Path(__file__).resolve().parents[2] / "docs/results/calibration/fit-first.json"
    robot = dataclasses.replace(load_robot(), assessment=AssessmentConfig(**rule),
                                world=WorldParams(**json.loads(fit.read_text())["world_fields"]))
    seed = 3
    agent, world = Agent(robot, seed), World(robot.world, seed)
    c = CAgent(module_for(robot, native), seed)
    assert c.rc_init == 0 and bytes(c.image) == bytes(agent.memory.sram)
    moves = {agent.kg.names.index(n) for n in ("ML", "MA")}
    rechecked = base_regressed = 0
    for k in range(450):
        if k == 200:
            world.add_payload(380.0)
        res = agent.step(world)
        world.reset_if_near_wall()
        replay_alike(c, agent, res, k)
        assert c.info.n_actions == len(res.actions) and c.events() == list(res.codes), f"step {k}"
        if res.selected in moves and res.learning and res.executed & ~(1 << res.selected):
            rechecked += 1
            base_regressed += any(code == 3 and i != res.selected for code, i in res.codes)
    assert rechecked and base_regressed, (rechecked, base_regressed)


def test_a_refused_reading_leaves_the_failing_count_alike(native):
    """recheck_base_after = 1 with a refused packet now and then: a move skill's execution whose
    reading is refused is not assessed, so it neither counts as failing nor re-assesses the base,
    even at f = 0. Every step starts from the image with each move skill not learned at f = 0,
    in both agents; the runtime's image and events are the model's."""
    import json
    from pathlib import Path

    from tinydsm.config.world import WorldParams
    from tinydsm.model.assessment import AssessmentConfig

    fit = Path(__file__).resolve().parents[2] / "docs/results/calibration/fit-first.json"
    robot = dataclasses.replace(load_robot(), assessment=AssessmentConfig(recheck_base_after=1),
                                world=WorldParams(**json.loads(fit.read_text())["world_fields"]))
    seed = 3
    agent, world = Agent(robot, seed), TurnedCamera(World(robot.world, seed), every=23)
    c = CAgent(module_for(robot, native), seed)
    moves = {agent.kg.names.index(n) for n in ("ML", "MA")}
    refused = 0
    for k in range(300):
        image = bytearray(agent.memory.sram)
        learned = agent.learned_mask()
        for i in moves:
            s = agent.slots[i]
            if s is not None and not learned >> i & 1:
                at = s.state.base + s.state.layout.field("fitness").offset
                image[at:at + 4] = bytes(4)
        agent = Agent.from_image(robot, bytes(image))
        c.image[:] = image
        res = agent.step(world)
        world.reset_if_near_wall()
        replay_alike(c, agent, res, k)
        refused += res.selected in moves and res.learning and (6, res.selected) in res.codes
    assert refused, "no refused reading of a learning move skill: the count's guard went untested"


def test_a_skill_at_f_thr_not_yet_mastered_executes_its_a_alike(native):
    """m of n: a skill whose fitness is f_thr exactly but whose history has fewer than m passes
    executes its accepted A, its learner idle (a skill learns while f < f_thr). Every step
    starts from the image with each created skill not learned set to f_thr, in both agents."""
    robot = _mastered_on_history()
    seed = 1
    agent, world = Agent(robot, seed), World(robot.world, seed)
    c = CAgent(module_for(robot, native), seed)
    at_thr = 0
    for k in range(120):
        image = bytearray(agent.memory.sram)
        learned = agent.learned_mask()
        edited = set()
        for i, s in enumerate(agent.slots):
            if s is not None and s.learner is not None and not learned >> i & 1:
                at = s.state.base + s.state.layout.field("fitness").offset
                image[at:at + 4] = robot.skills[i].f_threshold.to_bytes(4, "little", signed=True)
                edited.add(i)
        agent = Agent.from_image(robot, bytes(image))
        c.image[:] = image
        res = agent.step(world)
        world.reset_if_near_wall()
        replay_alike(c, agent, res, k)
        at_thr += res.selected in edited and not res.learning
    assert at_thr, "no step selected a skill at f_thr that was not learned"


def test_without_resource_balancing_no_learner_is_released_alike(native):
    """resource_balancing = false: a learned skill keeps its learner's records; the runtime's
    image and events are the model's through learning and regressing."""
    base = load_robot()
    robot = dataclasses.replace(base, memory=dataclasses.replace(base.memory, resource_balancing=False))
    seen = lockstep(module_for(robot, native), robot, seed=3, steps=150)
    assert seen.get(2) and not seen.get(4), "nothing was learned, or a learner was released"


# --- refusals ------------------------------------------------------------------------------


def test_the_image_check_refuses_what_from_image_refuses(native):
    lib, ffi = native.lib, native.ffi
    c = CAgent(native, 1)
    assert lib.dsm_check_image(c.buf, len(c.image)) == 0
    assert lib.dsm_check_image(c.buf, len(c.image) - 1) == IMAGE_SIZE
    for offset, code in ((0, IMAGE_MAGIC), (4, IMAGE_VERSION), (8, IMAGE_SIZE), (12, PLAN_HASH)):
        bad = bytearray(c.image)
        bad[offset] ^= 0x01
        assert lib.dsm_check_image(ffi.from_buffer("uint8_t[]", bad), len(bad)) == code
        assert lib.dsm_replay_step(ffi.from_buffer("uint8_t[]", bad), len(bad), ffi.NULL, 0, ffi.NULL, 0, c.actions, 1,
                                   c.info) == code
    assert lib.dsm_init(c.buf, len(c.image) + 8, 1) == IMAGE_SIZE


def test_a_step_whose_pool_is_empty_stops_with_pool_empty_in_both(native):
    """No skill available in the image's KG (its available words zeroed): the model's step raises
    that the pool is empty, and the runtime's stops with POOL_EMPTY, scoring and selecting none."""
    robot = load_robot()
    agent, c = Agent(robot, 2), CAgent(native, 2)
    at = agent.kg_rec.base + agent.kg_rec.layout.offset("available")
    n = 4 * agent.kg_rec.layout.field("available").count
    agent.memory.sram[at:at + n] = bytes(n)
    c.image[at:at + n] = bytes(n)
    with pytest.raises(RuntimeError, match="the skill pool is empty"):
        agent.step(World(robot.world, 2))
    assert c.replay([]) == POOL_EMPTY
    assert (c.info.pool_count, c.info.selected, c.info.n_poses) == (0, -1, 0)


def test_a_misaligned_image_is_refused_and_left_as_it_is(native):
    """The runtime reads the image's words as words (one LDR on the M0+, where a misaligned
    one faults): an image whose address is not 4-aligned is an ARGUMENT error."""
    lib, ffi = native.lib, native.ffi
    c = CAgent(native, 1)
    n = len(c.image)
    spare = ffi.new("uint8_t[]", n + 8)
    for shift in (1, 2, 3):
        at = ffi.cast("uint8_t *", spare) + shift
        ffi.memmove(at, bytes(c.image), n)
        before = bytes(ffi.buffer(spare))
        assert lib.dsm_init(at, n, 1) == ARGUMENT
        assert lib.dsm_check_image(at, n) == ARGUMENT
        assert lib.dsm_replay_step(at, n, ffi.NULL, 0, ffi.NULL, 0, c.actions, 1, c.info) == ARGUMENT
        assert bytes(ffi.buffer(spare)) == before
    at = ffi.cast("uint8_t *", spare) + 4  # 4-aligned is enough
    ffi.memmove(at, bytes(c.image), n)
    assert lib.dsm_check_image(at, n) == 0


def test_a_replay_that_runs_short_says_so(native):
    robot = load_robot()
    agent, world = Agent(robot, 4), World(robot.world, 4)
    res = agent.step(world)
    c = CAgent(native, 4)
    assert c.replay(res.poses[:-1]) == REPLAY_EXHAUSTED
    c = CAgent(native, 4)
    assert c.replay(res.poses, max_actions=len(res.actions) - 1) == ACTIONS_FULL


def test_a_step_that_runs_short_keeps_its_draws_in_the_image_alike(native):
    """The PRNG is the image's four words (the model's Agent.rng is a view of them): a learning
    step stopped by a replay one packet short has drawn its candidate, and the image keeps
    those draws, in the runtime as in the model (agent.cpp stores the words on every return)."""
    from tinydsm.experiments.replay import ReplayError, replay_step

    robot = load_robot()
    agent, world = Agent(robot, 4), World(robot.world, 4)
    for _ in range(100):
        image = bytes(agent.memory.sram)
        res = agent.step(world)
        world.reset_if_near_wall()
        if res.learning and len(res.poses) > 1:
            break
    assert res.learning, "no step learned"
    model = Agent.from_image(robot, image)
    with pytest.raises(ReplayError):
        replay_step(model, res.poses[:-1])
    c = CAgent(native, 0)
    c.image[:] = image
    assert c.replay(res.poses[:-1]) == REPLAY_EXHAUSTED
    rng = model.state.base + model.state.layout.offset("rng")
    words = slice(rng, rng + 16)
    assert image[words] != bytes(model.memory.sram[words]), "the step drew nothing"
    assert bytes(c.image[words]) == bytes(model.memory.sram[words])


def test_a_replay_of_scalars_that_runs_short_says_so(native):
    """The replay dsm_io hands back the recorded scalar packets and no more (api/agent.cpp,
    replay_read_scalar): one short, the step stops with REPLAY_EXHAUSTED."""
    from pathlib import Path

    from tests.led_world import LedWorld

    robot = load_robot(Path(__file__).resolve().parents[2] / "examples" / "led-robot.toml")
    agent, world = Agent(robot, 4), LedWorld(robot, 4)
    res = agent.step(world)
    assert res.scalars
    c = CAgent(module_for(robot, native), 4)
    sc = c.ffi.new("dsm_scalar[]", [(p.value, p.seq) for p in res.scalars[:-1]] + [(0, 0)])  # a spare slot
    assert c.lib.dsm_replay_step(c.buf, len(c.image), c.ffi.NULL, 0, sc, len(res.scalars) - 1, c.actions,
                                 MAX_ACTIONS, c.info) == REPLAY_EXHAUSTED


def test_a_replay_of_scalars_counts_each_packet_it_reads(native):
    """dsm_step_info.n_scalars is the scalar packets the step read, the model's res.scalars, on
    the LED robot's steps (which read its brightness sensor and, some, poses)."""
    from pathlib import Path

    from tests.led_world import LedWorld

    robot = load_robot(Path(__file__).resolve().parents[2] / "examples" / "led-robot.toml")
    agent, world = Agent(robot, 4), LedWorld(robot, 4)
    c = CAgent(module_for(robot, native), 4)
    counts = set()
    for k in range(20):
        res = agent.step(world)
        sc = c.ffi.new("dsm_scalar[]", [(p.value, p.seq) for p in res.scalars] or 1)
        poses = c.ffi.new("dsm_pose[]", [(p.x, p.y, p.psi, p.seq) for p in res.poses] or 1)
        assert c.lib.dsm_replay_step(c.buf, len(c.image), poses, len(res.poses), sc, len(res.scalars), c.actions,
                                     MAX_ACTIONS, c.info) == 0, f"step {k}"
        assert (c.info.n_scalars, c.info.n_poses) == (len(res.scalars), len(res.poses)), f"step {k}"
        assert bytes(c.image) == bytes(agent.memory.sram), f"step {k}"
        counts.add(len(res.scalars))
    assert max(counts) > 0


@pytest.mark.parametrize("missing", ["read_pose", "execute"])
def test_dsm_step_refuses_a_dsm_io_without_a_callback_it_needs(native, missing):
    """tinydsm.h: dsm_step needs read_pose and execute (read_scalar only for a scalar sensor):
    a dsm_io without one is DSM_E_ARGUMENT before the step starts, the image untouched."""
    ffi, lib = native.ffi, native.lib
    c = CAgent(native, 3)
    before = bytes(c.image)

    @ffi.callback("uint8_t(void *, dsm_pose *)")
    def read_pose(ctx, out):
        return 64

    @ffi.callback("uint8_t(void *, const dsm_command *)")
    def execute(ctx, cmd):
        return 0

    callbacks = dict(ctx=ffi.NULL, read_pose=read_pose, execute=execute)
    callbacks[missing] = ffi.NULL
    io = ffi.new("dsm_io *", callbacks)
    assert lib.dsm_step(c.buf, len(c.image), io, c.info) == ARGUMENT
    assert bytes(c.image) == before


def test_dsm_step_without_read_scalar_on_a_scalar_sensor_is_an_io_error(native):
    """tinydsm.h: read_scalar may be null on a robot without a scalar sensor; the LED robot's
    step, which reads one, then fails with DSM_E_IO (api/agent.cpp, callback_read_scalar)."""
    from pathlib import Path

    robot = load_robot(Path(__file__).resolve().parents[2] / "examples" / "led-robot.toml")
    c = CAgent(module_for(robot, native), 4)
    ffi, poses_read = c.ffi, []

    @ffi.callback("uint8_t(void *, dsm_pose *)")
    def read_pose(ctx, out):
        poses_read.append(1)
        return 64

    @ffi.callback("uint8_t(void *, const dsm_command *)")
    def execute(ctx, cmd):
        return 0

    io = ffi.new("dsm_io *", dict(ctx=ffi.NULL, read_pose=read_pose, read_scalar=ffi.NULL, execute=execute))
    assert c.lib.dsm_step(c.buf, len(c.image), io, c.info) == 64 and not poses_read  # IO, from the scalar read


@pytest.mark.parametrize("rc", [REPLAY_EXHAUSTED, ACTIONS_FULL, 7])
@pytest.mark.parametrize("callback", ["read_pose", "read_scalar", "execute"])
def test_a_callback_s_refusal_ends_the_step_with_its_code_or_io(native, callback, rc):
    """tinydsm.h, dsm_io: a callback's nonzero return ends the step with DSM_E_IO, or with that
    value when it is DSM_E_REPLAY_EXHAUSTED or DSM_E_ACTIONS_FULL, whichever callback returns
    it (the LED robot's first reading is its brightness sensor's; the built-in robot reads
    poses, then executes)."""
    from pathlib import Path

    from tests.led_world import LedWorld

    led = load_robot(Path(__file__).resolve().parents[2] / "examples" / "led-robot.toml")
    robot = led if callback == "read_scalar" else load_robot()
    world = LedWorld(robot, 4) if callback == "read_scalar" else World(robot.world, 4)
    res = Agent(robot, 4).step(world)
    c = CAgent(module_for(robot, native), 4)
    ffi, packets, calls = c.ffi, list(res.poses), {}

    def answer(name: str) -> int:
        calls[name] = calls.get(name, 0) + 1
        return rc if name == callback else 0

    @ffi.callback("uint8_t(void *, dsm_pose *)")
    def read_pose(ctx, out):
        code = answer("read_pose")
        if code == 0:
            p = packets.pop(0)
            out.x, out.y, out.psi, out.seq = p.x, p.y, p.psi, p.seq
        return code

    @ffi.callback("uint8_t(void *, uint8_t, dsm_scalar *)")
    def read_scalar(ctx, sensor, out):
        return answer("read_scalar")

    @ffi.callback("uint8_t(void *, const dsm_command *)")
    def execute(ctx, cmd):
        return answer("execute")

    io = ffi.new("dsm_io *", dict(ctx=ffi.NULL, read_pose=read_pose, read_scalar=read_scalar, execute=execute))
    want = rc if rc in (REPLAY_EXHAUSTED, ACTIONS_FULL) else 64  # IO
    assert c.lib.dsm_step(c.buf, len(c.image), io, c.info) == want
    assert calls.get(callback, 0) >= 1


def test_a_step_that_fails_leaves_no_result_of_an_earlier_step(native):
    """agent_step: a step's results start afresh, so a step refused before it selects reports
    none (selected -1, no event, packet or action) even in the dsm_step_info of a step that did."""
    robot = load_robot()
    agent, world = Agent(robot, 5), World(robot.world, 5)
    c = CAgent(native, 5)
    replay_alike(c, agent, agent.step(world), 0)
    assert c.info.selected >= 0 and c.info.n_poses > 0 and c.info.n_actions > 0 and c.info.n_events > 0
    c.image[agent.state.base + agent.state.layout.offset("magic")] ^= 0xFF
    assert c.replay([]) == IMAGE_MAGIC
    info = c.info
    assert (info.step, info.selected, info.f_new, info.learning, info.accepted, info.n_events, info.n_poses,
            info.n_scalars, info.n_actions, info.pool_count) == (0, -1, 0, 0, 0, 0, 0, 0, 0, 0)


def _mastered_on_history(*, resource_balancing: bool = True) -> RobotConfig:
    """The built-in robot re-assessing each candidate 5 times and mastering a skill on 3 passes of
    its last 4 assessments, on a camera noisy enough (0.5 mm, 0.5°) that its fitness crosses f_thr."""
    from tinydsm.model.assessment import AssessmentConfig

    base = load_robot()
    return dataclasses.replace(base, assessment=AssessmentConfig(candidate_executions=5, mastery_passes=3,
                                                                 mastery_window=4),
                               memory=dataclasses.replace(base.memory, resource_balancing=resource_balancing),
                               world=dataclasses.replace(base.world, camera_sigma_mm=0.5, camera_sigma_deg=0.5))


def _after(seed: int, steps: int) -> tuple[Agent, World, bytes]:
    """The built-in robot's model and world after ``steps`` steps of ``seed``, and its image."""
    robot = load_robot()
    agent, world = Agent(robot, seed), World(robot.world, seed)
    for _ in range(steps):
        agent.step(world)
        world.reset_if_near_wall()
    return agent, world, bytes(agent.memory.sram)


@pytest.fixture(scope="module")
def mid_run(native):
    """A mid-run image of the built-in robot and the packets of its next step."""
    agent, world, image = _after(11, 60)
    return image, agent.step(world).poses


def test_a_released_learner_handle_moved_off_its_alignment_stops_the_reacquiring_step_with_corrupt(native):
    """The built-in robot (compact) at seed 3 regresses skill 2 at step 111 and reacquires its
    released learner slot at the address its SkillHandle kept (MemoryMap.reacquire, which checks
    that the image holds it): that handle 2 bytes off gives CORRUPT before the learner record is
    written (agent.cpp, acquire_learner's placed), where the step is otherwise the model's."""
    agent, world, image = _after(3, 111)
    res = agent.step(world)
    assert (5, 2) in res.codes, "step 111 reacquires skill 2's learner"
    c = CAgent(native, 3)
    c.image[:] = image
    assert c.replay(res.poses) == 0 and bytes(c.image) == bytes(agent.memory.sram)
    handle = agent.table.layout.field("skill").type
    at = agent.table.base + agent.table.layout.offset("skill") + 2 * handle.size + handle.offset("learner")
    bad = bytearray(image)
    bad[at:at + 4] = (int.from_bytes(bad[at:at + 4], "little") + 2).to_bytes(4, "little")
    c.image[:] = bad
    assert c.lib.dsm_check_image(c.buf, len(c.image)) != 0
    assert c.replay(res.poses) == CORRUPT


def test_two_pool_skills_on_one_scheduler_entry_stop_the_step_with_corrupt(native, mid_run):
    """select's second pass looks for the argmax among the m stored in the members' entries:
    when skill 1's handle names skill 0's SchedulerEntry, skill 1's m overwrites skill 0's
    and no member holds the argmax, so the step stops with CORRUPT rather than select anyone."""
    image, poses = mid_run
    agent = Agent.from_image(load_robot(), image)
    assert agent.state.get("pool") & 0b11 == 0b11, "skills 0 and 1 are in the pool"
    handle = agent.table.layout.field("skill").type
    at = [agent.table.base + agent.table.layout.offset("skill") + i * handle.size + handle.offset("sched")
          for i in (0, 1)]
    bad = bytearray(image)
    bad[at[1]:at[1] + 4] = bad[at[0]:at[0] + 4]
    c = CAgent(native, 0)
    c.image[:] = bad
    assert c.replay(poses) == CORRUPT and c.info.selected == -1


def test_a_created_bit_past_the_last_skill_is_refused_by_the_check_and_ignored_by_the_step(native, mid_run):
    """AgentState.created's last word has bits past the n skills: the image check refuses one
    set (Agent.from_image), and a step, which reads no record of it, is the model's step with
    that bit left as it was (agent.cpp, learned_mask skips every bit i >= n)."""
    from tinydsm.experiments.replay import replay_step

    image, poses = mid_run
    robot = load_robot()
    agent = Agent.from_image(robot, image)
    n = len(robot.skills)
    assert n % 32 != 0, "the built-in robot's created set has a spare bit"
    at = agent.state.base + agent.state.layout.offset("created") + n // 8
    bad = bytearray(image)
    bad[at] |= 1 << n % 8
    with pytest.raises(ImageError):
        Agent.from_image(robot, bytes(bad))
    c = CAgent(native, 0)
    c.image[:] = bad
    assert c.lib.dsm_check_image(c.buf, len(c.image)) != 0
    assert c.replay(poses) == 0
    replay_step(agent, poses)
    want = bytearray(agent.memory.sram)
    want[at] |= 1 << n % 8
    assert bytes(c.image) == bytes(want)


@given(flips=st.lists(st.tuples(st.integers(0, 10**6), st.integers(1, 255)), min_size=1, max_size=8))
def test_a_corrupt_image_gives_a_code_or_a_step_never_a_crash(native, mid_run, flips):
    image, poses = mid_run
    c = CAgent(native, 0)
    bad = bytearray(image)
    for at, x in flips:
        bad[at % len(bad)] ^= x
    c.image[:] = bad
    checked = c.lib.dsm_check_image(c.buf, len(c.image))
    rc = c.replay(poses)
    assert 0 <= checked <= 95 and 0 <= rc <= 95
    for _ in range(3):  # and it goes on: every later step is total too
        if c.replay(poses) != 0:
            break


#: Word edits of an image: a word index (taken modulo the image's words) and a value, often an
#: offset inside the image (a handle that points at another record, the table, the header).
WORD_EDITS = st.lists(st.tuples(st.integers(0, 10**6), st.one_of(
    st.integers(0, 2**32 - 1), st.sampled_from([0, 0xFFFFFFFF]),
    st.integers(0, 2**14).map(lambda v: -v - 1), st.integers(0, 2**14))), min_size=1, max_size=6)


@given(edits=WORD_EDITS)
def test_offsets_written_into_an_image_give_a_code_or_a_step_never_a_crash(native, mid_run, edits):
    """A step reads records through handles it checked once (agent.cpp, Slot): records pointed
    at the handles, the skill sets or one another must still give a code, never a stray read."""
    image, poses = mid_run
    c = CAgent(native, 0)
    bad = bytearray(image)
    words = len(bad) // 4
    for at, v in edits:
        value = (len(bad) + v) % len(bad) if v < 0 else v  # negative: an offset from the end
        bad[4 * (at % words):4 * (at % words) + 4] = (value & 0xFFFFFFFF).to_bytes(4, "little")
    c.image[:] = bad
    checked = c.lib.dsm_check_image(c.buf, len(c.image))
    assert 0 <= checked <= 95
    for _ in range(4):
        rc = c.replay(poses)
        assert 0 <= rc <= 95
        if rc != 0:
            break


def test_a_handle_pointed_at_the_table_or_the_skill_sets_gives_a_code_never_a_crash(native, mid_run):
    """The corruptions the once-a-step check must survive (agent.cpp, Slot): a skill's record
    moved onto the SkillTable or AgentState, whose bytes the step would then overwrite with
    the record's values, or onto another startup record."""
    image, poses = mid_run
    agent = Agent(load_robot(), 0)  # the plan's addresses: the same for every seed
    starts = [agent.state.base, agent.table.base, agent.pose_buf.base, agent.kg_rec.base, agent.kg_work.base]
    targets = sorted({t + d for t in starts for d in (0, 4, 8, 16)})
    stride = agent.table.layout.field("skill").type.size
    parts = [f.name for f in agent.table.layout.field("skill").type.fields]
    c = CAgent(native, 0)
    for i in range(len(load_robot().skills)):
        for part in parts:
            at = agent.table.base + i * stride + agent.table.layout.field("skill").type.offset(part)
            for target in targets:
                bad = bytearray(image)
                bad[at:at + 4] = target.to_bytes(4, "little")
                c.image[:] = bad
                assert 0 <= c.lib.dsm_check_image(c.buf, len(c.image)) <= 95
                for _ in range(4):
                    rc = c.replay(poses)
                    assert 0 <= rc <= 95, (i, part, target)
                    if rc != 0:
                        break


@pytest.mark.parametrize("edit", ["past-the-table", "backwards"])
def test_a_corrupt_kg_row_is_refused_by_both_checks_and_by_the_step(native, mid_run, edit):
    """A KG row that ends past the edge table (edge_start[n] = E + 1, the slot there, KgTable's
    padding, holding a valid skill index), or one that starts after it ends (edge_start[1] =
    edge_start[2] + 1). Both image checks refuse it, naming the field; a step on it unchecked
    stops with CORRUPT (kg.cpp row(): lo <= hi <= E) rather than read the padding as an edge or
    take the row as empty."""
    image, poses = mid_run
    agent = Agent.from_image(load_robot(), image)
    kg, n, n_edges = agent.kg_rec, agent.kg.n, agent.kg.n_edges
    bad = bytearray(image)
    if edit == "past-the-table":
        past = kg.base + kg.layout.field("edges").offset + 2 * n_edges  # the u16 after the last edge
        assert past + 2 <= kg.base + kg.layout.size, "the built-in robot's KgTable has padding after its edges"
        bad[past:past + 2] = (n - 1).to_bytes(2, "little")  # the row's own skill
        j, value = n, n_edges + 1
    else:
        j, value = 1, kg.get("edge_start", 2) + 1
        assert value <= n_edges, "row 0 still ends inside the table"
    at = kg.base + kg.layout.field("edge_start").offset + 4 * j
    bad[at:at + 4] = value.to_bytes(4, "little")
    with pytest.raises(ImageError, match=rf"agent/kg\.edge_start\[{j}\]"):
        Agent.from_image(load_robot(), bytes(bad))
    c = CAgent(native, 0)
    c.image[:] = bad
    assert c.lib.dsm_check_image(c.buf, len(c.image)) == CORRUPT
    assert c.replay(poses) == CORRUPT


def test_a_sequence_whose_repeat_is_0_stops_the_step_with_corrupt(native):
    """A sequence's repeat of 0 (both image checks refuse it: the config's repeat is 1..64) gives
    no segment to end on, where the model's segments[-1] fails: the step that selects the
    sequence stops with CORRUPT instead of assessing a reading no execution preceded."""
    robot = load_robot()
    seq = next(i for i, s in enumerate(robot.skills) if s.kind == "sequence")
    agent, world = Agent(robot, 3), World(robot.world, 3)
    c = CAgent(native, 3)
    for k in range(400):
        before = bytearray(agent.memory.sram)
        slot = agent.slots[seq]
        res = agent.step(world)
        world.reset_if_near_wall()
        if res.selected == seq and slot is not None:
            before[slot.steps.base + slot.steps.layout.field("repeat").offset] = 0
            c.image[:] = before
            assert c.lib.dsm_check_image(c.buf, len(c.image)) != 0
            with pytest.raises(ImageError, match="repeat"):
                Agent.from_image(robot, bytes(before))
            assert c.replay(res.poses) == CORRUPT
            return
        replay_alike(c, agent, res, k)
    pytest.fail("the sequence was never selected")


def test_dsm_step_with_python_callbacks_is_the_replay(native):
    """The callback dsm_io (the world in Python) drives the same step as the replay one."""
    robot = load_robot()
    agent, world = Agent(robot, 9), World(robot.world, 9)
    ffi, lib = native.ffi, native.lib
    c = CAgent(native, 9)
    for k in range(40):
        res = agent.step(world)
        world.reset_if_near_wall()
        packets, given = list(res.poses), []

        @ffi.callback("uint8_t(void *, dsm_pose *)")
        def read_pose(ctx, out):
            if not packets:
                return 64
            p = packets.pop(0)
            out.x, out.y, out.psi, out.seq = p.x, p.y, p.psi, p.seq
            return 0

        @ffi.callback("uint8_t(void *, const dsm_command *)")
        def execute(ctx, cmd):
            given.append(((cmd[0].value, cmd[0].tau_ms), (cmd[1].value, cmd[1].tau_ms)))
            return 0

        io = ffi.new("dsm_io *", dict(ctx=ffi.NULL, read_pose=read_pose, execute=execute))
        assert lib.dsm_step(c.buf, len(c.image), io, c.info) == 0, f"step {k}"
        assert bytes(c.image) == bytes(agent.memory.sram), f"step {k}"
        assert given == [tuple((m.value, m.tau_ms) for m in a) for a in res.actions] and not packets
    assert lib.dsm_step(c.buf, len(c.image), ffi.NULL, c.info) == 73  # ARGUMENT


def test_the_image_check_holds_the_maps_bookkeeping(native, mid_run):
    """MemoryMap.check_invariants' own rules: in_use and the learner slots' live bits."""
    lib, ffi = native.lib, native.ffi
    image, _ = mid_run
    meta = {what: addr for what, _, addr in Agent(load_robot(), 0).memory.placement.meta}
    assert lib.dsm_check_image(ffi.from_buffer("uint8_t[]", bytearray(image)), len(image)) == 0
    for addr in (meta["memory stats"], meta["learner slots"]):  # in_use one unit off; a live bit flipped
        bad = bytearray(image)
        bad[addr] ^= 0x01
        assert lib.dsm_check_image(ffi.from_buffer("uint8_t[]", bad), len(bad)) == BOOKKEEPING


INT32 = st.integers(-(2**31), 2**31 - 1)


@given(data=st.data())
def test_packets_outside_the_pose_domain_are_refused_alike(native, mid_run, data):
    """A packet the reasoner may not use: the row is flagged, bad_poses counted, no decision
    made, in both agents (docs/fixed-point.md, "Pose packets")."""
    from tinydsm.experiments.replay import replay_step
    from tinydsm.model.sas import POSE_XY_MAX, PSI_MAX, PSI_MIN, PosePacket

    image, poses = mid_run
    robot = load_robot()
    bad_value = {"x": st.one_of(st.just(POSE_XY_MAX + 1), INT32), "y": st.one_of(st.just(-POSE_XY_MAX - 1), INT32),
                 "psi": st.one_of(st.just(PSI_MAX + 1), st.just(PSI_MIN - 1), INT32)}
    packets = list(poses)
    for j in data.draw(st.lists(st.integers(0, len(packets) - 1), min_size=1, max_size=len(packets), unique=True)):
        name = data.draw(st.sampled_from(sorted(bad_value)))
        packets[j] = dataclasses.replace(packets[j], **{name: data.draw(bad_value[name])})
    agent = Agent.from_image(robot, image)
    res, _ = replay_step(agent, [PosePacket(p.x, p.y, p.psi, p.seq) for p in packets])
    c = CAgent(native, 0)
    c.image[:] = image
    assert c.replay(packets) == 0
    assert bytes(c.image) == bytes(agent.memory.sram)
    assert (c.info.selected, c.info.f_new, bool(c.info.accepted), c.events()) == (
        res.selected, res.f_new, res.accepted, list(res.codes))


def test_a_skill_learned_on_its_history_below_f_thr_keeps_its_learner_idle_alike(native):
    """m of n without resource balancing: a skill learned on its history whose last assessment
    fell below f_thr keeps its learner, which stays idle (a skill learns only while below f_thr
    and not learned); the runtime's image, results and events are the model's."""
    robot = _mastered_on_history(resource_balancing=False)
    seed = 1
    agent, world = Agent(robot, seed), World(robot.world, seed)
    c = CAgent(module_for(robot, native), seed)
    idle = 0
    for k in range(200):
        learned = agent.learned_mask()
        below = {i for i, s in enumerate(robot.skills) if agent.fitness_of(i) < s.f_threshold}
        res = agent.step(world)
        world.reset_if_near_wall()
        replay_alike(c, agent, res, k)
        sel = res.selected
        idle += bool(learned >> sel & 1) and sel in below and agent.slots[sel].learner is not None
    assert idle, "no step selected a learned skill below f_thr"
