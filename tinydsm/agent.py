"""The agent loop of Sec. III-D: query the KG, select by motivation, act, assess, learn.

One ``step`` is one interaction with the world:

1. re-query the skill pool M_O from the learned set (a skill entering it for
   the first time is *created*: its records are allocated, novelty = N_init);
2. compute n, p, d and m for every pool skill and select the argmax;
3. execute the skill's A (a learner's candidate while the skill is below its
   threshold, the accepted A once learned: exploitation keeps being assessed);
4. observe the motion (reasoner), compute the fitness, let the learner decide;
5. resource balancing: release a learned skill's learner, reacquire it on
   regression; update every pool skill's novelty.

All state lives in records placed by the memory map; nothing is allocated in
the step loop (creation happens inside it only when the pool grows).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

from . import fitness as fitness_mod
from . import learners, motivation, reasoner, skills
from .config import RobotConfig, SkillSpec
from .errors import BudgetError
from .kg import KnowledgeGraph
from .layout import INT32, UINT32, Layout, Record
from .memory.plan import Module, Request
from .memory.regions import MemoryMap
from .rng import STREAM_AGENT, Rng
from .sas import Action, PosePacket

__all__ = ["Agent", "memory_map", "SkillSlot", "StepResult", "WorldIO", "plan_allocations", "AGENT_STATE",
           "POSE_BUFFER", "COMMAND_BUFFER", "kg_table_layout"]

#: The agent's own state (Agent region, startup): PRNG words, step counter, skill sets.
AGENT_STATE = Layout("AgentState", [
    ("rng", UINT32, 4), ("step", UINT32),
    ("pool", UINT32), ("created", UINT32), ("learned", UINT32), ("selected", INT32),
])
#: SAS buffers (SAS region, startup): the start and end pose packets of an execution ...
POSE_BUFFER = Layout("PoseBuffer", [("x", INT32, 2), ("y", INT32, 2), ("psi", INT32, 2), ("seq", UINT32, 2)])
#: ... and the command of each motor.
COMMAND_BUFFER = Layout("CommandBuffer", [("force", INT32, 2), ("tau_ms", UINT32, 2)])


def kg_table_layout(n_skills: int) -> Layout:
    """The KG as the agent queries it (Agent region, startup): pred(o) masks, body mask."""
    return Layout(f"KgTable{n_skills}", [("pred", UINT32, max(n_skills, 1)), ("available", UINT32)])


class WorldIO(Protocol):
    """What the agent needs from the world: the SAS's sensor and actuators."""

    def read_pose(self) -> PosePacket: ...
    def execute(self, action: Action) -> None: ...


def _learner_layout(robot: RobotConfig, spec: SkillSpec) -> Layout:
    mod = learners.learner_module(spec.learner)
    return mod.layout(skills.n_params(spec), _learner_params(robot, spec.learner))


def _learner_params(robot: RobotConfig, kind: str) -> object:
    return {"sa": robot.learner.sa, "q": robot.learner.q}.get(kind)


def skill_requests(robot: RobotConfig, spec: SkillSpec) -> list[Request]:
    """The records one skill's creation allocates (its phase's part of the plan)."""
    phase = f"skill:{spec.name}"
    reqs = [
        Request(Module.SKILLS, skills.skill_state_layout(skills.n_params(spec)), f"{phase}/state", phase),
        Request(Module.SKILLS, skills.fitness_layout(skills.n_observations(spec)), f"{phase}/fitness", phase),
    ]
    if spec.kind == "sequence":
        reqs.append(Request(Module.SKILLS, skills.sequence_layout(len(spec.steps)), f"{phase}/steps", phase))
    reqs.append(Request(Module.SCHEDULER, motivation.SCHEDULER_ENTRY, f"{phase}/scheduler", phase))
    if spec.learner != "none":
        reqs.append(Request(Module.LEARNERS, _learner_layout(robot, spec), f"{phase}/learner", phase,
                            releasable=True))
    return reqs


def plan_allocations(robot: RobotConfig) -> list[Request]:
    """Every record the agent will ever allocate: startup, then each skill's creation.

    The memory policy does not change what is requested, only how the regions place it.
    """
    plan = [
        Request(Module.AGENT, AGENT_STATE, "agent/state", "startup"),
        Request(Module.AGENT, kg_table_layout(len(robot.skills)), "agent/kg", "startup"),
        Request(Module.SAS, POSE_BUFFER, "sas/pose", "startup"),
        Request(Module.SAS, COMMAND_BUFFER, "sas/command", "startup"),
    ]
    for spec in robot.skills:
        plan.extend(skill_requests(robot, spec))
    return plan


def memory_map(robot: RobotConfig) -> MemoryMap:
    """The regions of the robot's whole plan; refuses a plan over the robot's own budget.

    Raises BudgetError naming the region that does not fit: the firmware would not link.
    """
    memory = MemoryMap(plan_allocations(robot), robot.memory)
    overflow = memory.report().overflow_line()
    if overflow is not None:
        raise BudgetError("memory.sram_bytes", robot.memory.sram_bytes, overflow)
    return memory


@dataclass
class SkillSlot:
    """The records of one created skill (Python handles on SRAM records)."""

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
    executed: int  #: skills executed in this step (the selected one and a sequence's steps), bitmask
    accepted: bool
    f_new: int
    actions: list[Action]
    start: PosePacket
    end: PosePacket
    events: list[str] = field(default_factory=list)


class Agent:
    """The tinyDSM agent of one robot config, seeded; the Python specification of the firmware."""

    def __init__(self, robot: RobotConfig, seed: int) -> None:
        self.robot = robot
        self.kg = KnowledgeGraph.from_robot(robot)
        self.rng = Rng(seed, STREAM_AGENT)
        self.memory = memory_map(robot)
        self._requests = {r.tag: r for r in self.memory.requests}
        self.state = self.memory.alloc(self._requests["agent/state"])
        kg_rec = self.memory.alloc(self._requests["agent/kg"])
        for i, p in enumerate(self.kg.pred):
            kg_rec.set("pred", p, i)
        kg_rec.set("available", self.kg.available)
        self.pose_buf = self.memory.alloc(self._requests["sas/pose"])
        self.cmd_buf = self.memory.alloc(self._requests["sas/command"])
        self.slots: list[SkillSlot | None] = [None] * self.kg.n
        self.state.set("selected", -1)
        self._sync_rng()

    # --- queries ------------------------------------------------------------------------

    @property
    def step_count(self) -> int:
        return self.state.get("step")

    def learned_mask(self) -> int:
        mask = 0
        for i, slot in enumerate(self.slots):
            if slot is not None and slot.fitness >= slot.spec.f_threshold:
                mask |= 1 << i
        return mask

    def fitness_of(self, i: int) -> int:
        slot = self.slots[i]
        return 0 if slot is None else slot.fitness

    # --- the loop -----------------------------------------------------------------------

    def step(self, io: WorldIO) -> StepResult:
        events: list[str] = []
        step = self.state.get("step")
        pool = self.kg.pool(self.learned_mask())
        for i in self.kg.members(pool & ~self.state.get("created")):
            self._create(i)
            events.append(f"discovered:{self.kg.names[i]}")
        self.state.set("pool", pool)
        members = self.kg.members(pool)
        if not members:
            raise RuntimeError("the skill pool is empty: there is nothing to develop")
        m = [self._score(i) for i in members]
        sel = motivation.select(members, m, self.rng)
        self.state.set("selected", sel)
        slot = self.slots[sel]
        assert slot is not None
        result = self._execute(sel, slot, io, step, pool, events)
        self._balance(slot, events)
        for i in members:  # "executed at t" includes the step skills a sequence ran
            s = self.slots[i]
            assert s is not None
            executed = bool(result.executed >> i & 1)
            s.sched.set("novelty", motivation.novelty_next(s.sched.get("novelty"), executed, self.robot.im))
        slot.sched.set("last_selected", step)
        slot.sched.set("count", slot.sched.get("count") + 1)
        self.state.set("learned", self.learned_mask())
        self.state.set("step", step + 1)
        self._sync_rng()
        return result

    def _create(self, i: int) -> None:
        spec = self.robot.skills[i]
        name = self.kg.names[i]
        alloc = lambda part: self.memory.alloc(self._requests[f"skill:{name}/{part}"])  # noqa: E731
        state, fit = alloc("state"), alloc("fitness")
        steps = alloc("steps") if spec.kind == "sequence" else None
        sched = alloc("scheduler")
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
            self._acquire_learner(slot, learner_req)
        self.state.set("created", self.state.get("created") | 1 << i)

    def _acquire_learner(self, slot: SkillSlot, req: Request, *, again: bool = False) -> None:
        rec = self.memory.reacquire(req) if again else self.memory.alloc(req)
        learners.learner_module(slot.spec.learner).init(rec, _learner_params(self.robot, slot.spec.learner))
        slot.learner = rec
        slot.state.set("flags", slot.state.get("flags") | skills.FLAG_LEARNER_LIVE)

    def _score(self, i: int) -> int:
        slot = self.slots[i]
        assert slot is not None
        f = slot.fitness
        p = motivation.progress(f, slot.spec.f_threshold, self.robot.im)
        d = motivation.difficulty([self.fitness_of(j) for j in self.kg.members(self.kg.pred[i])])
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
        return skills.actions(slot.spec, params, base_params)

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
        return self._execute(i, slot, io, self.step_count, self.state.get("pool"), [], learn=False)

    def _execute(self, sel: int, slot: SkillSlot, io: WorldIO, step: int, pool: int,
                 events: list[str], learn: bool = True) -> StepResult:
        spec = slot.spec
        f_cur = slot.fitness
        learning = learn and slot.learner is not None and f_cur < spec.f_threshold
        if learning:
            mod = learners.learner_module(spec.learner)
            lp = _learner_params(self.robot, spec.learner)
            cand = mod.propose(slot.learner, slot.params(), f_cur, skills.param_ranges(spec), self.rng, lp)
            segments = self._segments(slot, cand)
        else:
            segments = self._segments(slot, slot.params())
        start = io.read_pose()
        self._buffer_pose(0, start)
        before, acts = start, []
        for k, seg in segments:
            for a in seg:
                self._buffer_command(a)
                io.execute(a)
            acts.extend(seg)
            if k is not None:  # monitoring a step skill: fitness is assessed for every action
                after = io.read_pose()
                self._monitor(k, before, after, events)
                before = after
        end = before if segments[-1][0] is not None else io.read_pose()
        self._buffer_pose(1, end)
        f_new = self._assess(slot, start, end)
        accepted = True
        if learning:
            accepted = mod.update(slot.learner, f_new, f_cur, self.rng, lp)
            if accepted:
                for j, v in enumerate(cand):
                    slot.state.set("params", v, j)
        if accepted:
            slot.state.set("fitness", f_new)
        slot.state.set("executions", slot.state.get("executions") + 1)
        self._threshold_events(slot, f_cur, events)
        executed = 1 << sel
        if slot.steps is not None:
            for j in range(slot.steps.layout.field("step").count):
                executed |= 1 << slot.steps.get("step", j)
        return StepResult(step, sel, pool, learning, executed, accepted, f_new, acts, start, end, events)

    def _assess(self, slot: SkillSlot, start: PosePacket, end: PosePacket) -> int:
        """Reasoner and fitness of one execution; the vectors are kept in the skill's record."""
        t, r, o = skills.fitness_vectors(slot.spec, reasoner.observe(start, end))
        for j in range(len(t)):
            slot.fit.set("t", t[j], j)
            slot.fit.set("r", r[j], j)
            slot.fit.set("o", o[j], j)
        return fitness_mod.fitness(t, r, o)

    def _monitor(self, k: int, start: PosePacket, end: PosePacket, events: list[str]) -> None:
        """Assess a step skill executed inside a sequence: its accepted A, so no learning."""
        step_slot = self.slots[k]
        assert step_slot is not None
        f_before = step_slot.fitness
        step_slot.state.set("fitness", self._assess(step_slot, start, end))
        step_slot.state.set("executions", step_slot.state.get("executions") + 1)
        self._threshold_events(step_slot, f_before, events)
        self._balance(step_slot, events)

    @staticmethod
    def _threshold_events(slot: SkillSlot, f_before: int, events: list[str]) -> None:
        thr = slot.spec.f_threshold
        was, now = f_before >= thr, slot.fitness >= thr
        if now and not was:
            events.append(f"learned:{slot.spec.name}")
        elif was and not now:
            events.append(f"regressed:{slot.spec.name}")

    def _balance(self, slot: SkillSlot, events: list[str]) -> None:
        """Resource balancing (Sec. V-D): a learned skill needs no learner memory."""
        if not self.robot.memory.resource_balancing or slot.learner_request is None:
            return
        learned = slot.fitness >= slot.spec.f_threshold
        if learned and slot.learner is not None:
            self.memory.release(slot.learner)
            slot.learner = None
            slot.state.set("flags", slot.state.get("flags") & ~skills.FLAG_LEARNER_LIVE)
            events.append(f"released:{slot.spec.name}")
        elif not learned and slot.learner is None:
            self._acquire_learner(slot, slot.learner_request, again=True)
            events.append(f"reacquired:{slot.spec.name}")

    def _buffer_pose(self, which: int, p: PosePacket) -> None:
        self.pose_buf.set("x", p.x, which)
        self.pose_buf.set("y", p.y, which)
        self.pose_buf.set("psi", p.psi, which)
        self.pose_buf.set("seq", p.seq & 0xFFFF_FFFF, which)

    def _buffer_command(self, a: Action) -> None:
        for j, c in enumerate(a):
            self.cmd_buf.set("force", c.force, j)
            self.cmd_buf.set("tau_ms", c.tau_ms, j)

    def _sync_rng(self) -> None:
        for j, w in enumerate(self.rng.state_words()):
            self.state.set("rng", w, j)

