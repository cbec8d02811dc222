"""dsm_check_image is the model's check_image: the same images accepted, the same refused.

Hypothesis corrupts images saved along a run (byte flips, word writes, and values aimed at
every scalar field of every record the image holds: the startup records, each created
skill's records and learner, the allocators' metadata), at domain edges and at offsets
into the image. Python (``Agent.from_image``) and C++ (``dsm_check_image``) must both accept
or both refuse; the model refuses with an ImageError of one line naming the record. An
accepted image must then run, in both agents, without an exception, and give the same steps
(the C++ agent replays the model's packets and must hold the model's image after each).
"""

from __future__ import annotations

import dataclasses
import functools
import os
import re
import shutil
from typing import Iterator

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tinydsm.sim.world import World
from tinydsm.model import image_check
from tinydsm.model.agent import NO_RECORD, Agent
from tinydsm.model.params import RobotConfig
from tinydsm.config.robot import load_robot
from tinydsm.model.errors import ImageError
from tinydsm.model.fixed import Q16_ONE
from tinydsm.model.layout import CType, Layout, Record
from tinydsm.model.sas import FORCE_MAX, POSE_XY_MAX, PSI_MAX, PSI_MIN, TAU_MAX_MS
from tinydsm.model import bitset, skills
from tinydsm.model.learners import qlearning
from tinydsm.plan.report import budget_report
from tinydsm.plan.scale import with_copies

from tests.csrc.conftest import NATIVE_SO
from tests.csrc.test_agent_equality import CAgent, module_for

pytestmark = pytest.mark.skipif(shutil.which("g++") is None and not os.environ.get(NATIVE_SO),
                                reason="g++ is not installed (scripts/toolchain installs it)")

SEED = 5
#: the steps at which the run's image is saved: fresh, first creations, learning, balancing
SAVED = (0, 1, 30, 90, 200)
#: compact + SA is the built-in robot (the sanitizer rerun's build); paper + Q has buddy
#: blocks, released learners without a record, and a Q-table
CASES = ("compact-sa", "paper-q")


@functools.cache  # agree() asks for every edit: reading the config each time was half the edge test
def robot_of(case: str) -> RobotConfig:
    policy, learner = case.split("-")
    r = load_robot()
    if (policy, learner) == ("compact", r.learner.kind) and r.memory.policy == "compact":
        return r
    r = r.with_learner(learner)
    return dataclasses.replace(r, memory=dataclasses.replace(r.memory, policy=policy))


@functools.cache
def saved(case: str) -> tuple[bytes, ...]:
    robot = robot_of(case)
    agent, world = Agent(robot, SEED), World(robot.world, SEED)
    images = []
    for k in range(max(SAVED) + 1):
        if k in SAVED:
            images.append(bytes(agent.memory.sram))
        agent.step(world)
        world.reset_if_near_wall()
    return tuple(images)


def _scalars(layout: Layout, base: int, name: str) -> Iterator[tuple[str, CType, int]]:
    """Every element of every scalar field of ``layout`` at ``base``, nested structs included."""
    for f in layout:
        for j in range(f.count):
            at = base + f.offset + j * f.type.size
            label = f"{name}.{f.name}" + (f"[{j}]" if f.count > 1 else "")
            if isinstance(f.type, Layout):
                yield from _scalars(f.type, at, label)
            else:
                yield label, f.type, at


@functools.cache
def targets(case: str, k: int) -> tuple[tuple[str, CType, int], ...]:
    """Every scalar of every record image ``k`` of ``case`` holds, where it holds it."""
    robot, image = robot_of(case), saved(case)[k]
    agent = Agent.from_image(robot, image)
    records = [(tag, rec) for tag, rec in (("agent/state", agent.state), ("agent/kg", agent.kg_rec),
                                           ("agent/kg_work", agent.kg_work), ("agent/skills", agent.table),
                                           ("sas/pose", agent.pose_buf), ("sas/command", agent.cmd_buf))]
    for slot in agent.slots:
        if slot is None:
            continue
        for part in ("state", "fit", "sched", "steps", "learner"):
            rec = getattr(slot, part)
            if rec is not None:
                records.append((f"{slot.spec.name}/{part}", rec))
    out = [t for tag, rec in records for t in _scalars(rec.layout, rec.base, tag)]
    for what, layout, addr in agent.memory.placement.meta:
        out.extend(_scalars(layout, addr, f"mm/{what}"))
    return tuple(out)


def edges(robot: RobotConfig) -> list[int]:
    """Values at and next to every domain edge the check knows."""
    im, sa, q = robot.im, robot.learner.sa, robot.learner.q
    bounds = [0, Q16_ONE, -Q16_ONE, FORCE_MAX, -FORCE_MAX, TAU_MAX_MS, POSE_XY_MAX, -POSE_XY_MAX, PSI_MIN, PSI_MAX,
              image_check.PROGRESS_MIN, image_check.PROGRESS_MAX, image_check.DIFFICULTY_MIN,
              image_check.DIFFICULTY_MAX, image_check.MOTIVATION_MAX, -image_check.MOTIVATION_MAX,
              image_check.novelty_max(im), sa.T_start, sa.T_end, q.eps_start, q.eps_end, 255, 0xFFFF, NO_RECORD,
              len(robot.skills), *(qlearning.n_actions(k) for k in (1, 2))]  # a Q record's action, rejections
    for s in robot.skills:
        bounds += [s.tau_min_ms, s.tau_max_ms, s.repeat, s.f_threshold]
    return sorted({b + d for b in bounds for d in (-1, 0, 1)})


def _put(image: bytearray, t: CType, at: int, value: int) -> None:
    bits = 8 * t.size
    image[at:at + t.size] = (value % (1 << bits)).to_bytes(t.size, "little")


def aimed(case: str):
    """A saved image's index and edits of its scalars: domain edges, small steps from the value
    it holds, any value of the type, an offset into the image."""
    robot = robot_of(case)
    n_images = len(SAVED)

    @st.composite
    def strategy(draw):
        k = draw(st.integers(0, n_images - 1))
        image = bytearray(saved(case)[k])
        cands = targets(case, k)
        for _ in range(draw(st.integers(1, 3))):
            label, t, at = draw(st.sampled_from(cands))
            was = int.from_bytes(image[at:at + t.size], "little", signed=t.min < 0)
            value = draw(st.one_of(st.sampled_from(edges(robot)), st.integers(-3, 3).map(lambda d: was + d),
                                        st.integers(t.min, t.max), st.integers(0, len(image))))
            _put(image, t, at, value)
        return bytes(image)

    return strategy()


def flipped(case: str):
    @st.composite
    def strategy(draw):
        k = draw(st.integers(0, len(SAVED) - 1))
        image = bytearray(saved(case)[k])
        for at, x in draw(st.lists(st.tuples(st.integers(0, len(image) - 1), st.integers(1, 255)),
                                        min_size=1, max_size=4)):
            image[at] ^= x
        return bytes(image)

    return strategy()


def words(case: str):
    robot = robot_of(case)

    @st.composite
    def strategy(draw):
        k = draw(st.integers(0, len(SAVED) - 1))
        image = bytearray(saved(case)[k])
        for _ in range(draw(st.integers(1, 3))):
            w = draw(st.integers(0, len(image) // 4 - 1))
            value = draw(st.one_of(st.sampled_from(edges(robot)), st.integers(0, len(image)),
                                        st.integers(0, 2**32 - 1)))
            image[4 * w:4 * w + 4] = (value % 2**32).to_bytes(4, "little")
        return bytes(image)

    return strategy()


@pytest.fixture(scope="module", autouse=True)
def _plans_placed_once():
    """``Agent.from_image`` sizes the robot's whole plan before it reads the image
    (agent.memory_map): the same plan for every image of a case, and most of the cost of
    judging one (the domain-edge test judges 14,000). A placement is a pure function of the
    plan's records and the [memory] settings (tests/model/memory holds it to them), frozen and
    only read: each one is placed once here; everything else from_image does runs as it is."""
    from tinydsm.model import agent as agent_mod

    place, placed = agent_mod.place_plan, {}

    def place_once(plan, cfg):
        key = (cfg, tuple((r.module, r.tag, r.phase, r.releasable, r.layout.name, r.layout.size, r.layout.align)
                          for r in plan))
        if key not in placed:
            placed[key] = place(plan, cfg)
        return placed[key]

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(agent_mod, "place_plan", place_once)
        yield


@pytest.fixture(scope="module")
def runtimes(native):
    return {case: module_for(robot_of(case), native) for case in CASES
            if robot_of(case) == load_robot() or not os.environ.get(NATIVE_SO)}


def agree(runtimes, case: str, image: bytes, steps: int = 2) -> None:
    """Both refuse ``image``, or both accept it and run ``steps`` identical steps on it."""
    if case not in runtimes:
        pytest.skip("the sanitizer rerun covers the built-in robot's build")
    robot, native = robot_of(case), runtimes[case]
    c = CAgent(native, 0)
    c.image[:] = image
    rc = c.lib.dsm_check_image(c.buf, len(c.image))
    try:
        agent = Agent.from_image(robot, image)
    except ImageError as exc:
        assert rc != 0, f"the model refuses ({exc}), the runtime accepts"
        assert "\n" not in str(exc) and str(exc).startswith("image")
        return
    assert rc == 0, f"the model accepts, the runtime refuses with code {rc}"
    world = World(robot.world, SEED)
    for k in range(steps):
        res = agent.step(world)
        world.reset_if_near_wall()
        assert c.replay(res.poses) == 0, f"step {k} after resuming"
        assert bytes(c.image) == bytes(agent.memory.sram), f"step {k}: the images differ"
        assert (c.info.selected, c.info.f_new, c.events()) == (res.selected, res.f_new, list(res.codes))
    agent.memory.check_invariants()


def test_every_saved_image_is_accepted_by_both(runtimes):
    for case in runtimes:
        for image in saved(case):
            agree(runtimes, case, image)


def test_the_saved_images_hold_what_the_corruptions_aim_at():
    """Created skills, a held and a released learner (paper: without a record)."""
    for case in CASES:
        agent = Agent.from_image(robot_of(case), saved(case)[-1])
        assert sum(s is not None for s in agent.slots) >= 3
        assert any(s is not None and s.learner is None and s.learner_request for s in agent.slots), case


@pytest.mark.parametrize("case", CASES)
@given(data=st.data())
def test_aimed_edits_are_judged_alike(runtimes, case, data):
    agree(runtimes, case, data.draw(aimed(case)))


@pytest.mark.parametrize("case", CASES)
@given(data=st.data())
def test_byte_flips_are_judged_alike(runtimes, case, data):
    agree(runtimes, case, data.draw(flipped(case)))


@pytest.mark.parametrize("case", CASES)
@given(data=st.data())
def test_word_writes_are_judged_alike(runtimes, case, data):
    agree(runtimes, case, data.draw(words(case)))


@pytest.mark.parametrize("case", CASES)
def test_every_domain_edge_of_every_field_is_judged_alike(runtimes, case):
    """Each scalar of the last saved image set to each edge value in turn: the bounds of the
    two checks are the same numbers. Of an array (or a field of each record of a table), its
    first and its last element: one rule for all, but a loop over them may stop one short.
    The last image's learners are mostly released (paper: all of them), so the records it
    lacks are taken from the image at step 90, which holds some."""
    robot, values = robot_of(case), edges(robot_of(case))
    seen: set[str] = set()
    for k in (len(SAVED) - 1, SAVED.index(90)):
        base = saved(case)[k]
        by_rule: dict[str, list[tuple[str, CType, int]]] = {}
        for label, t, at in targets(case, k):
            by_rule.setdefault(re.sub(r"\[\d+\]", "[]", label), []).append((label, t, at))
        for rule, elements in by_rule.items():
            if rule in seen:
                continue
            seen.add(rule)
            for label, t, at in elements[:1] + elements[1:][-1:]:
                for v in values:
                    if t.min <= v <= t.max or (v >= 0 and v < 1 << 8 * t.size):
                        image = bytearray(base)
                        _put(image, t, at, v)
                        try:
                            agree(runtimes, case, bytes(image), steps=0)
                        except AssertionError as exc:
                            raise AssertionError(f"image {k}, {label} = {v}: {exc}") from None
    held = {"sa": "/learner.temperature", "q": "/learner.q[]"}[robot.learner.kind]
    assert any(rule.endswith(held) for rule in seen), "no held learner's fields were set"


@pytest.mark.parametrize("case", CASES)
def test_the_prng_is_refused_only_when_all_four_words_are_zero(runtimes, case):
    """Rule 2: a PRNG state of one nonzero word, whichever, is a state both checks accept (the
    aimed edits change at most three words, so they never leave a single one); all four zero,
    both refuse."""
    robot, image = robot_of(case), saved(case)[-1]
    rng = Agent.from_image(robot, image).state
    at = rng.base + rng.layout.field("rng").offset
    for j in range(5):  # j = 4: every word zero
        bad = bytearray(image)
        bad[at:at + 16] = b"".join(int(i == j).to_bytes(4, "little") for i in range(4))
        agree(runtimes, case, bytes(bad), steps=1)
        if j == 4:
            with pytest.raises(ImageError, match=r"agent/state\.rng"):
                Agent.from_image(robot, bytes(bad))
        else:
            Agent.from_image(robot, bytes(bad))


def test_skill_sets_that_fill_their_last_word_are_accepted_by_both(native):
    """32 skills: the skill sets' one word has no bit past n, and the check's mask of it is all
    ones (no 1 << 32). A run's image, with skill 31 created, is accepted by both checks;
    ``selected`` = 32, the first index past the skills, is refused by both."""
    robot = with_copies(load_robot(), "ML", 27)
    assert len(robot.skills) == 32
    agent, world = Agent(robot, 2), World(robot.world, 2)
    while not bitset.load(agent.state, "created") >> 31 & 1:
        agent.step(world)
        world.reset_if_near_wall()
    c = CAgent(module_for(robot, native), 0)
    c.image[:] = agent.memory.sram
    assert c.lib.dsm_check_image(c.buf, len(c.image)) == 0
    Agent.from_image(robot, bytes(agent.memory.sram))
    agent.state.set("selected", 32)
    c.image[:] = agent.memory.sram
    assert c.lib.dsm_check_image(c.buf, len(c.image)) != 0
    with pytest.raises(ImageError, match=r"agent/state\.selected"):
        Agent.from_image(robot, bytes(agent.memory.sram))


@pytest.mark.parametrize("case", CASES)
def test_selected_is_refused_unless_a_created_skill(runtimes, case):
    """Rule 2: after the first step ``selected`` names a created skill. Each index of a saved
    image with skills not yet created: the created ones accepted by both checks, the others
    refused by both."""
    robot, image = robot_of(case), saved(case)[SAVED.index(90)]
    state = Agent.from_image(robot, image).state
    created = bitset.load(state, "created")
    assert 0 < created < (1 << len(robot.skills)) - 1
    at = state.base + state.layout.field("selected").offset
    for i in range(len(robot.skills)):
        bad = bytearray(image)
        bad[at:at + 4] = i.to_bytes(4, "little")
        agree(runtimes, case, bytes(bad), steps=1)
        if created >> i & 1:
            Agent.from_image(robot, bytes(bad))
        else:
            with pytest.raises(ImageError, match=r"agent/state\.selected"):
                Agent.from_image(robot, bytes(bad))


def test_a_learner_released_without_resource_balancing_is_refused_by_both(native):
    """Rule 5: without resource balancing nothing releases a learner, so a created skill's
    learner not live is no image a run could have written, even with MemoryStats.in_use
    counting it released; both checks refuse it (CASES balance, so their images never show it)."""
    base = load_robot()
    robot = dataclasses.replace(base, memory=dataclasses.replace(base.memory, resource_balancing=False))
    agent, world = Agent(robot, SEED), World(robot.world, SEED)
    for _ in range(30):
        agent.step(world)
        world.reset_if_near_wall()
    c = CAgent(module_for(robot, native), 0)
    image = bytearray(agent.memory.sram)
    c.image[:] = image
    assert c.lib.dsm_check_image(c.buf, len(c.image)) == 0
    slot = next(s for s in agent.slots if s is not None and s.learner is not None)
    at = slot.state.base + slot.state.layout.field("flags").offset
    image[at] &= ~skills.FLAG_LEARNER_LIVE & 0xFF
    used = next(r.allocated_bytes for r in budget_report(agent.memory).records
                if r.tag == f"skill:{slot.spec.name}/learner")
    stats = next(addr for what, _, addr in agent.memory.placement.meta if what == "memory stats")
    in_use = int.from_bytes(image[stats:stats + 4], "little") - used  # as a release would leave it
    image[stats:stats + 4] = in_use.to_bytes(4, "little")
    c.image[:] = image
    assert c.lib.dsm_check_image(c.buf, len(c.image)) != 0
    with pytest.raises(ImageError, match=rf"skill:{slot.spec.name}/state\.flags"):
        Agent.from_image(robot, bytes(image))


@pytest.mark.parametrize("window", [4, 32])
def test_the_assessment_records_are_judged_alike_at_their_edges(native, window):
    """Rule 5 under [assessment]: the mastery history (window 32: every bit of it counts), its
    bits past the window, a learned bit the history does not give (however fit the skill),
    and a move skill's count of failing executions below recheck_base_after = r: both checks
    accept or refuse alike."""
    from tinydsm.model.assessment import AssessmentConfig

    base = load_robot()
    robot = dataclasses.replace(base, assessment=AssessmentConfig(mastery_window=window, mastery_passes=2,
                                                                  recheck_base_after=3))
    agent, world = Agent(robot, SEED), World(robot.world, SEED)
    c = CAgent(module_for(robot, native), 0)

    def judged(image: bytes) -> bool:
        c.image[:] = image
        rc = c.lib.dsm_check_image(c.buf, len(c.image))
        try:
            Agent.from_image(robot, image)
        except ImageError as exc:
            assert rc != 0, f"the model refuses ({exc}), the runtime accepts"
            return False
        assert rc == 0, f"the model accepts, the runtime refuses with code {rc}"
        return True

    def edited(rec: Record, name: str, value: int) -> bytes:
        image = bytearray(agent.memory.sram)
        Record(image, rec.base, rec.layout).set(name, value)
        return bytes(image)

    while not any(s is not None and s.state.get("history") >> 1 for s in agent.slots) or agent.slots[2] is None:
        agent.step(world)
        world.reset_if_near_wall()
    assert judged(bytes(agent.memory.sram))
    slot = next(s for s in agent.slots if s is not None and s.state.get("history"))
    if window < 32:
        assert not judged(edited(slot.state, "history", slot.state.get("history") | 1 << window))
    fails = next(s for s in agent.slots if s is not None and any(f.name == "fails" for f in s.state.layout)).state
    assert judged(edited(fails, "fails", 2)) and not judged(edited(fails, "fails", 3))
    # fit beyond f_thr, learned, on a history of no pass: the history decides, not the fitness
    slot.state.set("fitness", Q16_ONE)
    slot.state.set("history", 0)
    bitset.store(agent.state, "learned", bitset.load(agent.state, "learned") | 1 << slot.state.get("id"))
    assert not judged(bytes(agent.memory.sram))


def judged_alike(runtimes, case: str, image: bytes) -> bool:
    """Whether both checks accept ``image`` (they must agree)."""
    c = CAgent(runtimes[case], 0)
    c.image[:] = image
    rc = c.lib.dsm_check_image(c.buf, len(c.image))
    try:
        Agent.from_image(robot_of(case), image)
    except ImageError as exc:
        assert rc != 0, f"the model refuses ({exc}), the runtime accepts"
        return False
    assert rc == 0, f"the model accepts, the runtime refuses with code {rc}"
    return True


@pytest.mark.parametrize("case", CASES)
def test_a_handle_aliasing_another_record_is_refused_by_both(runtimes, case):
    """Rule 6: each created skill's state, fitness and scheduler handle pointed at every other
    record a skill holds (each a place its allocator could have put it: rule 5 passes); every
    such image has two records overlapping, and both checks refuse it."""
    if case not in runtimes:
        pytest.skip("the sanitizer rerun covers the built-in robot's build")
    robot, image = robot_of(case), saved(case)[-1]
    agent = Agent.from_image(robot, image)
    handles = [agent.table.sub("skill", i) for i, s in enumerate(agent.slots) if s is not None]
    addrs = sorted({h.get(p) for h in handles for p in ("state", "fitness", "sched")})
    for h in handles:
        for part in ("state", "fitness", "sched"):
            for addr in addrs:
                if addr != h.get(part):
                    bad = bytearray(image)
                    Record(bad, h.base, h.layout).set(part, addr)
                    assert not judged_alike(runtimes, case, bytes(bad)), (h.base, part, addr)


def test_a_buddy_block_no_record_holds_is_refused_by_both(runtimes):
    """Rule 6: one more block taken from the buddy heap by the allocator itself (its own
    invariants hold), a USED block that no record is: both checks refuse it. (The arenas are
    planned to the byte: none has a spare block to take.)"""
    case = "paper-q"
    if case not in runtimes:
        pytest.skip("the sanitizer rerun covers the built-in robot's build")
    agent = Agent.from_image(robot_of(case), saved(case)[-1])
    buddy = agent.memory.buddy
    assert buddy is not None and buddy.alloc(8).ok
    buddy.check_invariants()
    assert not judged_alike(runtimes, case, bytes(agent.memory.sram))


def test_a_live_bit_past_the_last_learner_slot_is_refused_by_both(runtimes):
    """Rule 7: LearnerSlots holds no bit past its last slot; each bit of its word past the
    slots set in turn (the first one past them included), both checks refuse it."""
    case = "compact-sa"
    agent = Agent.from_image(robot_of(case), saved(case)[-1])
    at = next(addr for what, _, addr in agent.memory.placement.meta if what == "learner slots")
    n_slots = sum(spec.learner != "none" for spec in robot_of(case).skills)  # one slot a learner
    assert 0 < n_slots < 32
    for bit in range(n_slots, 32):
        bad = bytearray(saved(case)[-1])
        bad[at + bit // 8] |= 1 << bit % 8
        assert not judged_alike(runtimes, case, bytes(bad)), bit


def test_a_released_compact_learner_slot_outside_its_arena_is_refused_by_both(runtimes):
    """Rule 5, compact: a released learner's slot stays reserved where its arena put it. Its
    handle moved past every record (the image's end, the Learners arena's end, a misaligned
    address there): no overlap to catch, and both checks refuse it."""
    case = "compact-sa"
    image = saved(case)[-1]
    agent = Agent.from_image(robot_of(case), image)
    released = [i for i, s in enumerate(agent.slots) if s is not None and s.learner is None and s.learner_request]
    assert released
    arena_end = max(a.base_address + a.top for a in agent.memory.arenas.values())
    for i in released:
        for addr in (len(image), arena_end, arena_end + 1):
            bad = bytearray(image)
            h = agent.table.sub("skill", i)
            Record(bad, h.base, h.layout).set("learner", addr)
            assert not judged_alike(runtimes, case, bytes(bad)), (i, addr)
