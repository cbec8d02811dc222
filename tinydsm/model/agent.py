"""The agent loop of Sec. III-D: query the KG, select by motivation, act, assess, learn.

One ``step`` is one interaction with the world:

1. re-query the skill pool M_O from the learned set (a skill entering it for
   the first time is *created*: its records are allocated, novelty = N_init);
2. compute n, p, d and m for every pool skill and select the argmax;
3. execute the skill's A (a learner's candidate while the skill is below its
   threshold, the accepted A once learned: exploitation keeps being assessed);
4. observe the skill's sensor (its reasoner: the motion, or a scalar's value and change),
   compute the fitness, let the learner decide;
5. resource balancing: release a learned skill's learner, reacquire it on
   regression; update every pool skill's novelty.

All state lives in records placed by the memory map; nothing is allocated in
the step loop (creation happens inside it only when the pool grows).
"""

from __future__ import annotations

import functools
import zlib
from dataclasses import dataclass, field
from typing import Protocol

from . import assessment, bitset, kg as kg_mod, learners, motivation, reasoner, skills
from . import fitness as fitness_mod
from .errors import BudgetError, ImageError
from .image_check import check_image
from .kg import KnowledgeGraph
from .layout import INT32, NO_RECORD, PTR, UINT8, UINT32, Layout, Record
from .memory.regions import MemoryMap
from .memory.requests import Module, Request
from .memory.sizing import overflow_line, place_plan
from .params import WRITTEN, RobotConfig, SkillSpec
from .rng import STREAM_AGENT, Rng
from .sas import Action, PosePacket, ScalarPacket, pose_in_domain, pose_median

__all__ = ["Agent", "memory_map", "SkillSlot", "StepResult", "WorldIO", "plan_allocations",
           "agent_state_layout", "skill_table_layout", "POSE_BUFFER", "command_buffer_layout", "SKILL_HANDLE",
           "NO_RECORD", "IMAGE_MAGIC", "IMAGE_VERSION", "EVENTS", "plan_hash"]

#: The first word of every image ("TDSM" in memory) and the version of its format.
IMAGE_MAGIC = 0x4D53_4454
IMAGE_VERSION = 1
#: Event codes of a step (StepResult.codes), with the skill they concern; 0 is no event.
EVENTS = ("discovered", "learned", "regressed", "released", "reacquired", "bad_pose")
EV_DISCOVERED, EV_LEARNED, EV_REGRESSED, EV_RELEASED, EV_REACQUIRED, EV_BAD_POSE = range(1, 7)
#: PoseBuffer rows: the step's first reading, the latest reading (a sequence's segment), its last.
POSE_START, POSE_LAST, POSE_END = 0, 1, 2
_M32 = 0xFFFF_FFFF


def agent_state_layout(n_skills: int) -> Layout:
    """The agent's own state (Agent region, startup): image header, PRNG words, step, skill sets."""
    w = bitset.words(n_skills)
    return Layout(f"AgentState{w}", [
        ("magic", UINT32), ("version", UINT32), ("image_bytes", UINT32), ("plan_hash", UINT32),
        ("rng", UINT32, 4), ("step", UINT32), ("selected", INT32), ("bad_poses", UINT32),
        ("pool", UINT32, w), ("created", UINT32, w), ("learned", UINT32, w),
    ])


#: Where the records of one created skill are (offsets in the image; NO_RECORD for none).
SKILL_HANDLE = Layout("SkillHandle", [
    ("state", PTR), ("fitness", PTR), ("sched", PTR), ("steps", PTR), ("learner", PTR),
])


def skill_table_layout(n_skills: int) -> Layout:
    """One SkillHandle per skill of the KG (Agent region, startup)."""
    return Layout(f"SkillTable{n_skills}", [("skill", SKILL_HANDLE, max(n_skills, 1))])


#: SAS buffers (SAS region, startup): the readings of an execution, of the sensor the executed
#: skill observes: a pose packet (x, y, psi), or a scalar packet's value in x (y = psi = 0) ...
#: ``valid`` is 0 for a row whose last packet lay outside its domain (sas.pose_in_domain, or
#: the scalar type's range).
POSE_BUFFER = Layout("PoseBuffer", [("x", INT32, 3), ("y", INT32, 3), ("psi", INT32, 3), ("seq", UINT32, 3),
                                    ("valid", UINT8, 3)])


@functools.cache  # a Layout is immutable
def command_buffer_layout(n_actuators: int) -> Layout:
    """... and the last command of each actuator of the SAS (``CommandBuffer`` for two, the millirobot's)."""
    name = "CommandBuffer" if n_actuators == 2 else f"CommandBuffer{n_actuators}"
    return Layout(name, [("value", INT32, max(n_actuators, 1)), ("tau_ms", UINT32, max(n_actuators, 1))])


def _sat_inc(n: int) -> int:
    """A uint32 counter's next value: it saturates at 2^32 - 1 (136 years of steps at 1 Hz)."""
    return n + 1 if n < _M32 else n


class WorldIO(Protocol):
    """What the agent needs from the world: the SAS's sensor and actuators."""

    def read_pose(self) -> PosePacket: ...
    def read_scalar(self, sensor: int) -> ScalarPacket: ...  #: sensor: its ``[sas] sensors`` index
    def execute(self, action: Action) -> None: ...  #: one command per ``[sas] actuators`` entry


def learner_layout(robot: RobotConfig, spec: SkillSpec) -> Layout:
    mod = learners.learner_module(spec.learner)
    return mod.layout(skills.n_params(spec), _learner_params(robot, spec.learner))


def _scalar_range(robot: RobotConfig, spec: SkillSpec) -> tuple[int, int] | None:
    """The packet range of the scalar sensor the skill observes; None for a pose sensor."""
    st = robot.sensor_type(spec.sensors[0]) if spec.sensors else None
    if st is None or st.reasoner != "scalar":
        return None
    return st.packet[0].lo, st.packet[0].hi


def _learner_params(robot: RobotConfig, kind: str) -> object:
    return {"sa": robot.learner.sa, "q": robot.learner.q}.get(kind)


def skill_requests(robot: RobotConfig, spec: SkillSpec) -> list[Request]:
    """The records one skill's creation allocates (its phase's part of the plan)."""
    phase = f"skill:{spec.name}"
    reqs = [
        Request(Module.SKILLS, skills.skill_state_layout(skills.n_params(spec), robot.assessment.keeps_history,
                                                         assessment.counts_fails(robot.assessment, spec)),
                f"{phase}/state", phase),
        Request(Module.SKILLS, skills.fitness_layout(skills.n_observations(spec)), f"{phase}/fitness", phase),
    ]
    if spec.is_sequence:
        reqs.append(Request(Module.SKILLS, skills.sequence_layout(len(spec.steps)), f"{phase}/steps", phase))
    reqs.append(Request(Module.SCHEDULER, motivation.SCHEDULER_ENTRY, f"{phase}/scheduler", phase))
    if spec.learner != "none":
        reqs.append(Request(Module.LEARNERS, learner_layout(robot, spec), f"{phase}/learner", phase,
                            releasable=True))
    return reqs


def plan_allocations(robot: RobotConfig) -> list[Request]:
    """Every record the agent will ever allocate: startup, then each skill's creation.

    The memory policy does not change what is requested, only how the regions place it.
    """
    n = len(robot.skills)
    n_edges = sum(len(s.requires) for s in robot.skills)
    plan = [
        Request(Module.AGENT, agent_state_layout(n), "agent/state", "startup"),
        Request(Module.AGENT, kg_mod.kg_layout(n, n_edges), "agent/kg", "startup"),
        Request(Module.AGENT, kg_mod.kg_work_layout(n), "agent/kg_work", "startup"),
        Request(Module.AGENT, skill_table_layout(n), "agent/skills", "startup"),
        Request(Module.SAS, POSE_BUFFER, "sas/pose", "startup"),
        Request(Module.SAS, command_buffer_layout(len(robot.sas_actuators)), "sas/command", "startup"),
    ]
    for spec in robot.skills:
        plan.extend(skill_requests(robot, spec))
    return plan


def plan_hash(robot: RobotConfig, plan: list[Request]) -> int:
    """CRC-32 of everything an image's meaning depends on: the plan and the DSM's parameters.

    An image is only resumed under the config that wrote it (``Agent.from_image``).
    """
    rows = [(r.tag, r.module.value, r.phase, r.releasable, r.layout.name, r.layout.size) for r in plan]
    dsm = (rows, robot.skills, robot.im, robot.learner, robot.memory, robot.initial_action)
    if robot.pose_samples != 1:  # the paper's single reading hashes as before the option existed
        dsm += (("pose_samples", robot.pose_samples),)
    if not robot.assessment.is_paper:  # likewise the paper's assessment
        dsm += (("assessment", robot.assessment),)
    written = [(s.name, s.program) for s in robot.skills if s.kind == WRITTEN]
    if written:  # a template's program follows from its fields (in repr): the paper's kinds hash as before
        dsm += (("programs", tuple(written)),)
    text = repr(dsm)
    return zlib.crc32(text.encode())


def memory_map(robot: RobotConfig) -> MemoryMap:
    """The regions of the robot's whole plan; refuses a plan over the robot's own budget.

    Raises BudgetError naming the region that does not fit: the firmware would not link.
    """
    plan = plan_allocations(robot)
    placement = place_plan(plan, robot.memory)  # the whole plan sized first, then placed
    budget = robot.memory.budget_bytes
    if placement.total > budget:  # regions in address order, MM last
        over = next(r for r in placement.regions if r.end > budget)
        startup = place_plan([r for r in plan if r.phase == "startup"], robot.memory).total
        line = overflow_line(over, budget, startup, placement.total)
        raise BudgetError("memory.sram_bytes", robot.memory.sram_bytes, line)
    return MemoryMap(plan, robot.memory, placement)


@dataclass
class SkillSlot:
    """Views of the records of one created skill, as its SkillHandle in the image places them.

    A cache only: ``Agent`` rebuilds every slot from the skill table on resume.
    """

    spec: SkillSpec
    state: Record
    fit: Record
    sched: Record
    steps: Record | None
    learner: Record | None
    learner_request: Request | None

    @property
    def k(self) -> int:
        return skills.n_params(self.spec)

    @property
    def fitness(self) -> int:
        return self.state.get("fitness")

    def params(self) -> list[int]:
        return [self.state.get("params", j) for j in range(self.k)]


@dataclass
class StepResult:
    """What one step did, for the trace."""

    step: int
    selected: int
    pool: int
    learning: bool  #: the learner proposed the executed A
    executed: int  #: skills executed in this step (the selected one and a sequence's steps), bitset
    accepted: bool
    f_new: int
    actions: list[Action]
    start: PosePacket
    end: PosePacket
    poses: list[PosePacket] = field(default_factory=list)  #: every pose packet read, in order
    codes: list[tuple[int, int]] = field(default_factory=list)  #: (event code, skill index)
    names: tuple[str, ...] = ()
    scalars: list[ScalarPacket] = field(default_factory=list)  #: every scalar packet read, in order

    @property
    def events(self) -> list[str]:
        """The events as "kind:skill" strings (EVENTS names the codes)."""
        return [f"{EVENTS[c - 1]}:{self.names[i]}" for c, i in self.codes]


class Agent:
    """The tinyDSM agent of one robot config, seeded; the Python specification of the firmware.

    Its whole state is ``memory.sram``, the SRAM image: the Python objects are
    views of it (``Record``s, the PRNG over the image's words), so an agent
    built by ``from_image`` from a saved image continues exactly as the original.
    """

    def __init__(self, robot: RobotConfig, seed: int) -> None:
        self._attach(robot)
        self.state.set("magic", IMAGE_MAGIC)
        self.state.set("version", IMAGE_VERSION)
        self.state.set("image_bytes", len(self.memory.sram))
        self.state.set("plan_hash", plan_hash(robot, list(self.memory.requests)))
        self.kg.write(self.kg_rec)
        for i in range(self.kg.n):
            self.table.sub("skill", i).zero()
            for part in SKILL_HANDLE:
                self.table.sub("skill", i).set(part.name, NO_RECORD)
        self.state.set("selected", -1)
        rng = Rng(seed, STREAM_AGENT)
        for j, w in enumerate(rng.state_words()):
            self.state.set("rng", w, j)

    def request(self, tag: str) -> Request | None:
        """The plan's request ``tag`` (``skill:AML/state`` ...); None if the plan has none."""
        return self._requests.get(tag)

    def _attach(self, robot: RobotConfig) -> None:
        """Place the startup records and bind the views; no state is written but zeros."""
        self.robot = robot
        self.kg = KnowledgeGraph.from_robot(robot)
        self.memory = memory_map(robot)
        self._requests = {r.tag: r for r in self.memory.requests}
        alloc = lambda tag: self.memory.alloc(self._requests[tag])  # noqa: E731
        self.state = alloc("agent/state")
        self.kg_rec = alloc("agent/kg")
        self.kg_work = alloc("agent/kg_work")
        self.table = alloc("agent/skills")
        self.pose_buf = alloc("sas/pose")
        self.cmd_buf = alloc("sas/command")
        # The live PRNG state is the image's four words: Rng works on them in place.
        self.rng = Rng(0, STREAM_AGENT)
        self.rng.s = self.state.view("rng")  # type: ignore[assignment]
        self.slots: list[SkillSlot | None] = [None] * self.kg.n
        # what each skill reads and drives, by SAS index (the config's, fixed)
        self._index = {s.name: i for i, s in enumerate(robot.skills)}
        self._sensor = [robot.sensor_index(s) for s in robot.skills]
        self._scalar_range = [_scalar_range(robot, s) for s in robot.skills]
        self._targets = [robot.command_targets(s) for s in robot.skills]

    @classmethod
    def from_image(cls, robot: RobotConfig, image: bytes) -> "Agent":
        """The agent whose state is ``image`` (saved from ``memory.sram``) under ``robot``.

        Raises ImageError, naming the record and field, unless the image has this
        config's size, format version and plan hash and passes ``check_image``
        (tinydsm/model/image_check.py: every rule docs/image.md lists). O(image + records log records).
        """
        agent = cls.__new__(cls)
        agent._attach(robot)
        want = len(agent.memory.sram)
        if len(image) != want:
            raise ImageError("image", f"{len(image)} B", f"this config's image is {want} B")
        header = Record(bytearray(image), agent.state.base, agent.state.layout)
        expected = (("magic", IMAGE_MAGIC), ("version", IMAGE_VERSION), ("image_bytes", want),
                    ("plan_hash", plan_hash(robot, list(agent.memory.requests))))
        for name, value in expected:
            if header.get(name) != value:
                raise ImageError(f"image.{name}", f"{header.get(name):#x}",
                                 f"expected {value:#x}: the image was not written under this config")
        agent.memory.restore(image)
        check_image(agent)
        created = bitset.load(agent.state, "created")
        for i in agent.kg.members(created):
            agent._adopt(i)
        return agent

    def _adopt(self, i: int) -> None:
        """Rebuild the slot of created skill ``i`` from its SkillHandle."""
        spec = self.robot.skills[i]
        h = self.table.sub("skill", i)
        tag = f"skill:{spec.name}/"
        book = lambda part, field_: self.memory.adopt(self._requests[tag + part], h.get(field_))  # noqa: E731
        state, fit = book("state", "state"), book("fitness", "fitness")
        steps = book("steps", "steps") if spec.is_sequence else None
        sched = book("scheduler", "sched")
        learner_req = self._requests.get(tag + "learner")
        learner = None
        if learner_req is not None:
            assert state is not None
            live = bool(state.get("flags") & skills.FLAG_LEARNER_LIVE)
            addr = h.get("learner")
            learner = self.memory.adopt(learner_req, None if addr == NO_RECORD else addr, live=live)
        assert state is not None and fit is not None and sched is not None
        self.slots[i] = SkillSlot(spec, state, fit, sched, steps, learner, learner_req)

    # --- queries ------------------------------------------------------------------------

    @property
    def step_count(self) -> int:
        return self.state.get("step")

    def learned_mask(self) -> int:
        mask = 0
        for i, slot in enumerate(self.slots):
            if slot is not None and self._mastered(slot):
                mask |= 1 << i
        return mask

    def _mastered(self, slot: SkillSlot) -> bool:
        """Whether the skill counts as learned: f >= f_thr (Sec. III-A-2), or m of its last n
        assessments at f_thr when the state keeps a history ([assessment])."""
        if not self.robot.assessment.keeps_history:
            return slot.fitness >= slot.spec.f_threshold
        return assessment.mastered(slot.state.get("history"), self.robot.assessment.mastery_passes)

    def _set_fitness(self, slot: SkillSlot, f: int) -> None:
        """A new assessment of the skill's A: its fitness, and its bit of the mastery history."""
        slot.state.set("fitness", f)
        if self.robot.assessment.keeps_history:
            h = assessment.history_push(slot.state.get("history"), f >= slot.spec.f_threshold,
                                        self.robot.assessment.mastery_window)
            slot.state.set("history", h)

    def fitness_of(self, i: int) -> int:
        slot = self.slots[i]
        return 0 if slot is None else slot.fitness

    # --- the loop -----------------------------------------------------------------------

    def step(self, io: WorldIO) -> StepResult:
        """One interaction with the world (Sec. III-D): re-query M_O (creating the skills that
        enter it), score and select, execute and assess, balance, update every pool skill's
        novelty. Raises RuntimeError when the pool is empty."""
        codes: list[tuple[int, int]] = []
        step = self.state.get("step")
        pool = kg_mod.query_pool(self.kg_rec, self.kg.n, self.learned_mask())
        for i in self.kg.members(pool & ~bitset.load(self.state, "created")):
            self._create(i)
            codes.append((EV_DISCOVERED, i))
        bitset.store(self.state, "pool", pool)
        members = self.kg.members(pool)
        if not members:
            raise RuntimeError("the skill pool is empty: there is nothing to develop")
        m = [self._score(i) for i in members]
        sel = motivation.select(members, m, self.rng)
        self.state.set("selected", sel)
        slot = self.slots[sel]
        assert slot is not None
        result = self._execute(sel, slot, io, step, pool, codes)
        self._balance(sel, slot, codes)
        for i in members:  # "executed at t" includes the step skills a sequence ran
            s = self.slots[i]
            assert s is not None
            executed = bool(result.executed >> i & 1)
            s.sched.set("novelty", motivation.novelty_next(s.sched.get("novelty"), executed, self.robot.im))
        slot.sched.set("last_selected", step)
        slot.sched.set("count", _sat_inc(slot.sched.get("count")))
        bitset.store(self.state, "learned", self.learned_mask())
        self.state.set("step", _sat_inc(step))
        return result

    def _create(self, i: int) -> None:
        """Skill ``i`` enters the pool for the first time: its planned records, A initialised
        (``initial_action``), novelty N_init, its learner acquired."""
        spec = self.robot.skills[i]
        name = self.kg.names[i]
        alloc = lambda part: self.memory.alloc(self._requests[f"skill:{name}/{part}"])  # noqa: E731
        state, fit = alloc("state"), alloc("fitness")
        steps = alloc("steps") if spec.is_sequence else None
        sched = alloc("scheduler")
        h = self.table.sub("skill", i)
        h.set("state", state.base)
        h.set("fitness", fit.base)
        h.set("sched", sched.base)
        if steps is not None:
            h.set("steps", steps.base)
        state.set("id", i)
        if self.robot.initial_action == "random":  # else A starts empty: zero forces, tau at its minimum
            for j, (lo, hi) in enumerate(skills.param_ranges(spec)):
                state.set("params", lo + self.rng.below(hi - lo + 1), j)
        else:
            for j, (lo, hi) in enumerate(skills.param_ranges(spec)):
                state.set("params", max(lo, min(0, hi)), j)
        if steps is not None:
            for j, s in enumerate(spec.steps):
                steps.set("step", self.kg.names.index(s), j)
            steps.set("repeat", spec.repeat)
        sched.set("novelty", self.robot.im.N_init)
        learner_req = self._requests.get(f"skill:{name}/learner")
        slot = SkillSlot(spec, state, fit, sched, steps, None, learner_req)
        self.slots[i] = slot
        if learner_req is not None:
            self._acquire_learner(i, slot, learner_req)
        created = self.state.view("created")
        created[i >> 5] |= 1 << (i & 31)

    def _acquire_learner(self, i: int, slot: SkillSlot, req: Request, *, again: bool = False) -> None:
        """A fresh learner record (allocated, or reacquired on regression), its handle, the live flag."""
        rec = self.memory.reacquire(req) if again else self.memory.alloc(req)
        learners.learner_module(slot.spec.learner).init(rec, _learner_params(self.robot, slot.spec.learner))
        slot.learner = rec
        self.table.sub("skill", i).set("learner", rec.base)
        slot.state.set("flags", slot.state.get("flags") | skills.FLAG_LEARNER_LIVE)

    def _score(self, i: int) -> int:
        """m(o, t) = n * p * d of pool skill ``i`` (Appendix A); p, d and m kept in its SchedulerEntry."""
        slot = self.slots[i]
        assert slot is not None
        f = slot.fitness
        p = motivation.progress(f, slot.spec.f_threshold, self.robot.im)
        pred = kg_mod.query_pred(self.kg_rec, self.kg_work, i)
        d = motivation.difficulty([self.fitness_of(j) for j in sorted(pred)])
        m = motivation.motivation(slot.sched.get("novelty"), p, d)
        slot.sched.set("progress", p)
        slot.sched.set("difficulty", d)
        slot.sched.set("motivation", m)
        return m

    def _actions_of(self, i: int) -> list[Action]:
        """The A a learned (exploited) skill executes now."""
        slot = self.slots[i]
        assert slot is not None
        return self._actions_for(slot, slot.params())

    def _actions_for(self, slot: SkillSlot, params: list[int]) -> list[Action]:
        """A with the given learned parameters (a move skill takes its base skill's forces)."""
        base = slot.spec.base
        base_slot = self.slots[self.kg.names.index(base)] if base else None
        base_params = base_slot.params() if base_slot is not None else []
        i = self._index[slot.spec.name]
        return skills.actions(slot.spec, params, base_params, self._targets[i], len(self.robot.sas_actuators))

    def _segments(self, slot: SkillSlot, params: list[int]) -> list[tuple[int | None, list[Action]]]:
        """A split into the parts a reading may follow: (monitored step skill or None, actions).

        A sequence runs each step skill's accepted A in turn; with ``monitor_steps``
        the SAS reads the pose after each step, so every step skill is assessed too.
        """
        if slot.steps is None:
            return [(None, self._actions_for(slot, params))]
        n = slot.steps.layout.field("step").count
        order = [slot.steps.get("step", j) for j in range(n)] * slot.steps.get("repeat")
        segs = [(k if slot.spec.monitor_steps else None, self._actions_of(k)) for k in order]
        return segs

    def perform(self, name: str, io: WorldIO) -> StepResult:
        """Execute a created skill's accepted A outside the loop (no learning, no scheduling).

        Used to measure a developed skill, as Sec. V-C executes o_MS ten times.
        """
        i = self.kg.names.index(name)
        slot = self.slots[i]
        if slot is None:
            raise ValueError(f"skill {name} has not been discovered")
        pool = bitset.load(self.state, "pool")
        return self._execute(i, slot, io, self.step_count, pool, [], learn=False)

    def _read(self, io: WorldIO, i: int, row: int, poses: list[PosePacket], scalars: list[ScalarPacket]) -> bool:
        """One reading of skill ``i``'s sensor into the PoseBuffer row ``row``; False if refused.

        A pose sensor: ``_read_pose``. A scalar sensor: one packet (``read_scalar`` of its
        ``[sas] sensors`` index, no median), its value in the row's x (y = psi = 0); a value
        outside the type's range never reaches the reasoner: the row keeps its last reading,
        is marked not valid, and the refusal is counted in ``bad_poses``, as a pose's.
        """
        rng = self._scalar_range[i]
        if rng is None:
            return self._read_pose(io, row, poses)
        p = io.read_scalar(self._sensor[i])
        scalars.append(p)
        ok = rng[0] <= p.value <= rng[1] and 0 <= p.seq <= _M32
        if ok:
            for name, v in (("x", p.value), ("y", 0), ("psi", 0), ("seq", p.seq)):
                self.pose_buf.set(name, v, row)
        else:
            self.state.set("bad_poses", _sat_inc(self.state.get("bad_poses")))
        self.pose_buf.set("valid", int(ok), row)
        return ok

    def _read_pose(self, io: WorldIO, row: int, poses: list[PosePacket]) -> bool:
        """One reading of the pose sensor into the SAS's PoseBuffer row ``row``; False if refused.

        The reading is ``robot.pose_samples`` consecutive packets, all taken (the robot
        rests between actions) and their median kept (sas.pose_median); one packet, the
        paper's reading, by default. A packet outside the pose domain (a corrupt or
        misconfigured sensor) never reaches the reasoner: a reading with one refuses it
        whole, so the row keeps its last packet, is marked not valid, and the refusal is
        counted once (``bad_poses``). docs/fixed-point.md, "Pose packets"; docs/world.md.
        """
        packets = [io.read_pose() for _ in range(self.robot.pose_samples)]
        poses.extend(packets)
        ok = all(pose_in_domain(p) for p in packets)
        if ok:
            p = pose_median(packets)  # of one packet: that packet
            self.pose_buf.set("x", p.x, row)
            self.pose_buf.set("y", p.y, row)
            self.pose_buf.set("psi", p.psi, row)
            self.pose_buf.set("seq", p.seq, row)
        else:
            self.state.set("bad_poses", _sat_inc(self.state.get("bad_poses")))
        self.pose_buf.set("valid", int(ok), row)
        return ok

    def _pose_valid(self, row: int) -> bool:
        """Whether the PoseBuffer row ``row`` holds an accepted reading."""
        return bool(self.pose_buf.get("valid", row))

    def _pose(self, row: int) -> PosePacket:
        """The PoseBuffer row ``row`` as a packet: what the reasoner reads."""
        b = self.pose_buf
        return PosePacket(b.get("x", row), b.get("y", row), b.get("psi", row), b.get("seq", row))

    def _read_pose_copy(self, src: int, dst: int) -> None:
        for name in ("x", "y", "psi", "seq", "valid"):
            self.pose_buf.set(name, self.pose_buf.get(name, src), dst)

    def _buffer_command(self, a: Action) -> None:
        for j, c in enumerate(a):
            self.cmd_buf.set("value", c.value, j)
            self.cmd_buf.set("tau_ms", c.tau_ms, j)

    def _execute(self, sel: int, slot: SkillSlot, io: WorldIO, step: int, pool: int,
                 codes: list[tuple[int, int]], learn: bool = True) -> StepResult:
        """Execute skill ``sel``: the learner's candidate while it is below f_thr and not learned,
        else its accepted A; read its sensor before and after (and after each step of a monitored
        sequence), assess, and let the learner decide. A refused reading decides nothing."""
        spec = slot.spec
        f_cur = slot.fitness
        was = self._mastered(slot)
        learning = learn and slot.learner is not None and f_cur < spec.f_threshold and not was
        if learning:
            mod = learners.learner_module(spec.learner)
            lp = _learner_params(self.robot, spec.learner)
            cand = mod.propose(slot.learner, slot.params(), f_cur, skills.param_ranges(spec), self.rng, lp)
            segments = self._segments(slot, cand)
        else:
            segments = self._segments(slot, slot.params())
        poses: list[PosePacket] = []
        scalars: list[ScalarPacket] = []
        self._read(io, sel, POSE_START, poses, scalars)
        self._read_pose_copy(POSE_START, POSE_LAST)
        acts: list[Action] = []
        for k, seg in segments:
            self._run_segment(io, seg, acts)
            if k is not None:  # monitoring a step skill: fitness is assessed for every action
                before, was_valid = self._pose(POSE_LAST), self.pose_buf.get("valid", POSE_LAST)
                if self._read(io, sel, POSE_LAST, poses, scalars) and was_valid:
                    self._monitor(k, before, self._pose(POSE_LAST), codes)
        if segments[-1][0] is not None:
            self._read_pose_copy(POSE_LAST, POSE_END)
        else:
            self._read(io, sel, POSE_END, poses, scalars)
        start, end = self._pose(POSE_START), self._pose(POSE_END)
        assessed = self._pose_valid(POSE_START) and self._pose_valid(POSE_END)
        if assessed:
            f_new = self._assess(slot, start, end)
            accepted = True
            if learning and assessment.needs_reassessment(f_new, f_cur, self.robot.assessment.candidate_executions):
                f_new = self._reassess(io, sel, slot, segments, f_new, acts, poses, scalars, codes)
            if learning:
                accepted = mod.update(slot.learner, f_new, f_cur, self.rng, lp)
                if accepted:
                    for j, v in enumerate(cand):
                        slot.state.set("params", v, j)
        else:  # no decision on a refused reading: A, f and the learner stay as they were
            f_new, accepted = f_cur, False
            codes.append((EV_BAD_POSE, sel))
        if accepted:
            self._set_fitness(slot, f_new)
        slot.state.set("executions", _sat_inc(slot.state.get("executions")))
        self._threshold_events(sel, slot, was, codes)
        executed = 1 << sel
        if learning and assessed:
            executed |= self._recheck_base(io, sel, slot, f_new, acts, poses, scalars, codes)
        if slot.steps is not None:
            for j in range(slot.steps.layout.field("step").count):
                executed |= 1 << slot.steps.get("step", j)
        return StepResult(step, sel, pool, learning, executed, accepted, f_new, acts, start, end,
                          poses, codes, self.kg.names, scalars)

    def _run_segment(self, io: WorldIO, seg: list[Action], acts: list[Action]) -> None:
        """One segment's actions to the motors, each buffered as the SAS's command first."""
        for a in seg:
            self._buffer_command(a)
            io.execute(a)
        acts.extend(seg)

    def _assess(self, slot: SkillSlot, start: PosePacket, end: PosePacket) -> int:
        """Reasoner and fitness of one execution; the vectors are kept in the skill's record.

        The skill's sensor type's reasoner: the motion of two pose readings, or a scalar's
        (b, db) of two values (held in the rows' x)."""
        if self._scalar_range[self._index[slot.spec.name]] is None:
            obs = reasoner.observe(start, end)
        else:
            obs = reasoner.observe_scalar(start.x, end.x)
        t, r, o = skills.fitness_vectors(slot.spec, obs)
        for j in range(len(t)):
            slot.fit.set("t", t[j], j)
            slot.fit.set("r", r[j], j)
            slot.fit.set("o", o[j], j)
        return fitness_mod.fitness(t, r, o)

    def _reassess(self, io: WorldIO, i: int, slot: SkillSlot, segments: list[tuple[int | None, list[Action]]],
                  f_first: int, acts: list[Action], poses: list[PosePacket], scalars: list[ScalarPacket],
                  codes: list[tuple[int, int]]) -> int:
        """A candidate executed k - 1 more times; the median of its k fitnesses (tinydsm/model/assessment.py).

        Each execution starts where the last ended (the robot rests between them). One whose
        reading is refused counts as fitness 0: a candidate is never taken on what was not seen.
        """
        fs = [f_first]
        for _ in range(self.robot.assessment.candidate_executions - 1):
            self._read_pose_copy(POSE_END, POSE_START)
            for _k, seg in segments:  # a learning skill is never a sequence: one unmonitored segment
                self._run_segment(io, seg, acts)
            self._read(io, i, POSE_END, poses, scalars)
            if self._pose_valid(POSE_START) and self._pose_valid(POSE_END):
                fs.append(self._assess(slot, self._pose(POSE_START), self._pose(POSE_END)))
            else:
                fs.append(0)
                codes.append((EV_BAD_POSE, i))
        return assessment.median_fitness(fs)

    def _monitor(self, k: int, start: PosePacket, end: PosePacket, codes: list[tuple[int, int]]) -> None:
        """Assess a step skill executed inside a sequence: its accepted A, so no learning."""
        step_slot = self.slots[k]
        assert step_slot is not None
        was = self._mastered(step_slot)
        self._set_fitness(step_slot, self._assess(step_slot, start, end))
        step_slot.state.set("executions", _sat_inc(step_slot.state.get("executions")))
        self._threshold_events(k, step_slot, was, codes)
        self._balance(k, step_slot, codes)

    def _recheck_base(self, io: WorldIO, sel: int, slot: SkillSlot, f_new: int, acts: list[Action],
                      poses: list[PosePacket], scalars: list[ScalarPacket], codes: list[tuple[int, int]]) -> int:
        """``[assessment] recheck_base_after``: after that many f = 0 learning executions in a row,
        a move skill's base skill's accepted A is executed once, from where the move ended, and
        assessed as a monitored step (tinydsm/model/assessment.py): its end read by skill ``sel``'s
        sensor, as its start was (a sequence's steps are read by the sequence's). The base's
        executed bit, or 0."""
        if not assessment.counts_fails(self.robot.assessment, slot.spec):
            return 0
        fails = assessment.fails_next(slot.state.get("fails"), f_new)
        recheck = assessment.needs_base_recheck(fails, self.robot.assessment.recheck_base_after)
        slot.state.set("fails", 0 if recheck else fails)
        if not recheck:
            return 0
        b = self.kg.names.index(slot.spec.base)
        assert self.slots[b] is not None  # the base is required: learned, so created, before its dependant
        self._read_pose_copy(POSE_END, POSE_START)
        self._run_segment(io, self._actions_of(b), acts)
        self._read(io, sel, POSE_END, poses, scalars)
        if self._pose_valid(POSE_START) and self._pose_valid(POSE_END):
            self._monitor(b, self._pose(POSE_START), self._pose(POSE_END), codes)
        else:
            codes.append((EV_BAD_POSE, b))
        return 1 << b

    def _threshold_events(self, i: int, slot: SkillSlot, was: bool, codes: list[tuple[int, int]]) -> None:
        """Learned or regressed: ``was``, the skill learned before its assessment, against now."""
        now = self._mastered(slot)
        if now and not was:
            codes.append((EV_LEARNED, i))
        elif was and not now:
            codes.append((EV_REGRESSED, i))

    def _balance(self, i: int, slot: SkillSlot, codes: list[tuple[int, int]]) -> None:
        """Resource balancing (Sec. V-D): a learned skill needs no learner memory."""
        if not self.robot.memory.resource_balancing or slot.learner_request is None:
            return
        learned = self._mastered(slot)
        if learned and slot.learner is not None:
            self.memory.release(slot.learner)
            slot.learner = None
            if self.memory.buddy is not None:  # the block went back to the heap; an arena slot stays
                self.table.sub("skill", i).set("learner", NO_RECORD)
            slot.state.set("flags", slot.state.get("flags") & ~skills.FLAG_LEARNER_LIVE)
            codes.append((EV_RELEASED, i))
        elif not learned and slot.learner is None:
            self._acquire_learner(i, slot, slot.learner_request, again=True)
            codes.append((EV_REACQUIRED, i))
