"""The rules a saved SRAM image meets before an agent resumes from it (docs/image.md).

``check_image`` is the specification; the runtime's ``dsm_check_image``
(csrc/src/image_check.cpp) checks the same rules in the same order and
refuses exactly the images refused here. An image that passes is one a run of
this config could have written, as far as a step can tell: every record lies
where an allocator could have put it, every allocator's state says so, and
every field a step reads holds a value of its documented domain
(docs/fixed-point.md). A step on it therefore never raises and never reads
outside the image, in either language, and both give the same step.

The rules, in order (each refusal names the record and field):

1. the allocators' own invariants (every arena, the buddy heap);
2. AgentState: the PRNG is not all zero, ``selected`` is -1 (before the first
   step) or a created skill, the skill sets hold no bit past n, the pool and the
   learned set lie in the created set;
3. KgTable is the config's KG, field by field; KgWork's visited set is empty;
4. PoseBuffer rows: ``valid`` 0 or 1, every pose in the pose domain;
   CommandBuffer: each value in its actuator type's range (or 0), tau in [0, its max];
5. each skill: not created, its handles all ``NO_RECORD``; created, each
   record where its allocator could have placed it (inside its arena's used
   part at the arena's grain, or a USED buddy block of its size), and the
   learner handle as resource balancing leaves it; then the records' fields:
   SkillState (``id``, fitness in [0, 1], A in its ranges, ``flags``),
   FitnessVectors (r >= 0), SequenceSteps (the config's steps and repeat),
   SchedulerEntry (novelty, progress, difficulty, motivation in their domains,
   ``last_selected`` and ``count`` at most ``step``), a held learner record
   (SA temperature, Q-values, epsilon, action, rejections), and its bit of the
   learned set (f >= f_thr, or with ``[assessment]`` mastery on m of n, its
   history: only the window's bits, at least m of them set); a move skill's count of
   f = 0 learning executions under ``recheck_base_after = r`` below r;
6. no two records overlap; each arena's records fill exactly its used part;
   the buddy heap's USED blocks are exactly its records;
7. MemoryStats: ``in_use`` is MM plus every held record as allocated, and
   ``in_use <= peak <=`` the plan's worst case; LearnerSlots: each live bit
   says whether its learner is held, no bit past the last slot.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from . import assessment, bitset, skills
from .errors import ImageError
from .fixed import Q16_ONE
from .kg import kg_layout
from .layout import NO_RECORD, Record
from .learners import qlearning
from .memory.buddy import NODE_SPLIT, NODE_USED
from .memory.requests import HEAP_MODULES, Request
from .memory.result import InvariantError
from .sas import FORCE_MAX, POSE_XY_MAX, PSI_MAX, PSI_MIN, TAU_MAX_MS

if TYPE_CHECKING:
    from .agent import Agent
    from .params import ImParams, SkillSpec

__all__ = ["check_image", "novelty_max", "PROGRESS_MIN", "PROGRESS_MAX", "DIFFICULTY_MIN", "DIFFICULTY_MAX",
           "MOTIVATION_MAX", "Q_MAX"]

#: Scheduler domains (docs/fixed-point.md, "Bounds the callers guarantee"), by the config caps
#: (config.IM_MAX = 1000): n in [0, max(N_init, N_limit)]; p in [1 - p_post, p_scale + p_offset]
#: within [-999, 2000]; d = log2(2 + sum of pred fitness) in [1, 16); |m| <= 1000 * 2000 * 16.
PROGRESS_MIN = -999 * Q16_ONE
PROGRESS_MAX = 2000 * Q16_ONE
DIFFICULTY_MIN = Q16_ONE
DIFFICULTY_MAX = 16 * Q16_ONE - 1
MOTIVATION_MAX = 1000 * 2000 * 16 * Q16_ONE
#: |Q| <= 1: each Q-value is a convex step toward a reward in [-1, 1] (alpha <= 1).
Q_MAX = Q16_ONE


def _refuse(where: str, value: object, problem: str) -> None:
    raise ImageError(f"image.{where}", value, problem)


def _field(rec: Record, tag: str, name: str, lo: int, hi: int, what: str = "", index: int = 0) -> int:
    """The field's value, refused unless in [lo, hi]."""
    v = rec.get(name, index)
    if not lo <= v <= hi:
        suffix = f"[{index}]" if rec.layout.field(name).count > 1 else ""
        _refuse(f"{tag}.{name}{suffix}", v, f"outside [{lo}, {hi}]{what}")
    return v


def novelty_max(im: "ImParams") -> int:
    """n in [0, max(N_init, N_limit)]: decay multiplies by 1 - beta, growth never overshoots."""
    return max(im.N_init, im.N_limit)


class _Checker:
    """One check of ``agent.memory.sram`` (the image, restored; no skill adopted yet)."""

    def __init__(self, agent: "Agent") -> None:
        self.agent = agent
        self.memory = agent.memory
        self.robot = agent.robot
        self.n = agent.kg.n
        self.requests = {r.tag: r for r in self.memory.requests}
        #: every held or reserved record: (start, end as allocated, tag)
        self.spans: list[tuple[int, int, str]] = []
        self.in_use = self.memory.mm_bytes
        #: whether each skill's learner is held
        self.live = [False] * self.n

    # -- placement ------------------------------------------------------------------------------

    def _used(self, r: Request) -> int:
        m = self.memory
        if m.buddy is not None and r.module in HEAP_MODULES:
            return m.buddy.block_bytes(r.layout.size)
        return m.arenas[r.module].block_bytes(r.layout.size)

    def _buddy_block_used(self, offset: int, size: int) -> bool:
        """True when heap offset ``offset`` starts a USED block of the order a ``size`` request takes."""
        b = self.memory.buddy
        assert b is not None
        if offset % b.min_block:
            return False
        index = offset >> b.min_shift
        node, order = 0, b.top
        while (state := b.node_state(node)) == NODE_SPLIT and order > 0:
            order -= 1
            node = 2 * node + 1 + ((index >> order) & 1)
        start = (node + 1 - (1 << (b.top - order))) << order
        return state == NODE_USED and start == index and b.min_block << order == b.block_bytes(size)

    def placed(self, r: Request, addr: int, where: str) -> None:
        """Refuse ``addr`` unless an allocator could have put record ``r`` there."""
        m, size = self.memory, r.layout.size
        if m.buddy is not None and r.module in HEAP_MODULES:
            b = m.buddy
            rel = addr - b.base_address
            if not (0 <= rel < b.heap_bytes and self._buddy_block_used(rel, size)):
                _refuse(where, addr, f"is no USED block of {b.block_bytes(size)} B in the buddy heap "
                                     f"[{b.base_address}, {b.base_address + b.heap_bytes})")
        else:
            a = m.arenas[r.module]
            rel = addr - a.base_address
            if not (0 <= rel and rel % a.alignment == 0 and rel + a.block_bytes(size) <= a.top):
                _refuse(where, addr, f"is no {a.alignment}-aligned block of {r.module.value} arena's used part "
                                     f"[{a.base_address}, {a.base_address + a.top})")

    def hold(self, r: Request, addr: int, *, live: bool = True) -> None:
        used = self._used(r)
        self.spans.append((addr, addr + used, r.tag))
        if live:
            self.in_use += used

    # -- the rules --------------------------------------------------------------------------------

    def run(self) -> None:
        self.allocators()
        self.agent_state()
        self.kg()
        self.sas()
        a = self.agent
        for tag, rec in (("agent/state", a.state), ("agent/kg", a.kg_rec), ("agent/kg_work", a.kg_work),
                         ("agent/skills", a.table), ("sas/pose", a.pose_buf), ("sas/command", a.cmd_buf)):
            self.hold(self.requests[tag], rec.base)  # where the plan puts them (Agent._attach)
        for i in range(self.n):
            self.skill(i)
        self.overlaps()
        self.bookkeeping()

    def allocators(self) -> None:
        m = self.memory
        for module, a in m.arenas.items():
            try:
                a.check_invariants()
            except InvariantError as exc:
                _refuse(f"mm/{module.value}-arena", exc.code.name, str(exc))
        if m.buddy is not None:
            try:
                m.buddy.check_invariants(ledger=False)  # the records are matched to blocks in rule 6
            except InvariantError as exc:
                _refuse("mm/buddy-heap", exc.code.name, str(exc))

    def agent_state(self) -> None:
        s, n, tag = self.agent.state, self.n, "agent/state"
        if not any(s.get("rng", j) for j in range(4)):
            _refuse(f"{tag}.rng", 0, "all four PRNG words are zero: no seeded state reaches it")
        full = (1 << n) - 1
        created = bitset.load(s, "created")
        for name in ("created", "pool", "learned"):
            v = bitset.load(s, name)
            if v & ~full:
                _refuse(f"{tag}.{name}", f"{v:#x}", f"holds a skill index past the {n} skills")
            if name != "created" and v & ~created:
                _refuse(f"{tag}.{name}", f"{v:#x}", f"holds skills never created ({created:#x})")
        sel = s.get("selected")
        if s.get("step") == 0:
            if sel != -1:
                _refuse(f"{tag}.selected", sel, "must be -1 before the first step")
        elif not (0 <= sel < n and created >> sel & 1):
            _refuse(f"{tag}.selected", sel, "is no created skill")

    def kg(self) -> None:
        want = Record(bytearray(self.agent.kg_rec.layout.size), 0, kg_layout(self.n, self.agent.kg.n_edges))
        self.agent.kg.write(want)
        got = self.agent.kg_rec
        counts = {"available": bitset.words(self.n), "edge_start": self.n + 1, "order": self.n,
                  "edges": self.agent.kg.n_edges}
        for name, count in counts.items():
            for j in range(count):
                if got.get(name, j) != want.get(name, j):
                    _refuse(f"agent/kg.{name}[{j}]", got.get(name, j), f"the config's KG has {want.get(name, j)}")
        w = self.agent.kg_work
        for j in range(bitset.words(self.n)):
            if w.get("visited", j):
                _refuse(f"agent/kg_work.visited[{j}]", w.get("visited", j), "must be empty between steps")

    def sas(self) -> None:
        p = self.agent.pose_buf
        for row in range(3):
            _field(p, "sas/pose", "valid", 0, 1, index=row)
            _field(p, "sas/pose", "x", -POSE_XY_MAX, POSE_XY_MAX, " (the pose domain)", row)
            _field(p, "sas/pose", "y", -POSE_XY_MAX, POSE_XY_MAX, " (the pose domain)", row)
            _field(p, "sas/pose", "psi", PSI_MIN, PSI_MAX, " (the pose domain)", row)
        c = self.agent.cmd_buf
        for j, a in enumerate(self.robot.sas_actuators):  # each within its type's command ranges
            at = self.robot.actuator_type(a)
            value, tau = at.command if at is not None else (None, None)
            lo, hi = (value.lo, value.hi) if value is not None else (-FORCE_MAX, FORCE_MAX)
            _field(c, "sas/command", "value", min(lo, 0), max(hi, 0), f" (the {a} command's range)", j)
            _field(c, "sas/command", "tau_ms", 0, tau.hi if tau is not None else TAU_MAX_MS, " ms", j)

    def skill(self, i: int) -> None:
        agent, spec = self.agent, self.robot.skills[i]
        h = agent.table.sub("skill", i)
        tag = f"skill:{spec.name}"
        where = lambda part: f"agent/skills.skill[{i}].{part} ({spec.name})"  # noqa: E731
        parts = ("state", "fitness", "sched", "steps", "learner")
        if not bitset.load(agent.state, "created") >> i & 1:
            for part in parts:
                if h.get(part) != NO_RECORD:
                    _refuse(where(part), h.get(part), "a skill not created holds no record")
            return
        recs: dict[str, Record] = {}
        for part, req_part in (("state", "state"), ("fitness", "fitness"), ("sched", "scheduler"),
                               ("steps", "steps")):
            r = self.requests.get(f"{tag}/{req_part}")
            addr = h.get(part)
            if r is None:
                if addr != NO_RECORD:
                    _refuse(where(part), addr, f"a {spec.kind} skill has no {part} record")
                continue
            self.placed(r, addr, where(part))
            self.hold(r, addr)
            recs[part] = Record(self.memory.sram, addr, r.layout)
        st = recs["state"]
        _field(st, f"{tag}/state", "id", i, i, " (the skill's own index)")
        f = _field(st, f"{tag}/state", "fitness", 0, Q16_ONE, " (a fitness in [0, 1])")
        for j, (lo, hi) in enumerate(skills.param_ranges(spec)):
            _field(st, f"{tag}/state", "params", lo, hi, " (the parameter's range)", j)
        flags = st.get("flags")
        lreq = self.requests.get(f"{tag}/learner")
        allowed = skills.FLAG_LEARNER_LIVE if lreq is not None else 0
        if flags & ~allowed:
            _refuse(f"{tag}/state.flags", flags, f"only {allowed:#x} may be set for this skill")
        live = bool(flags & skills.FLAG_LEARNER_LIVE)
        balancing = self.robot.memory.resource_balancing
        if lreq is not None and not live and not balancing:
            _refuse(f"{tag}/state.flags", flags, "the learner is always held without resource balancing")
        fit = recs["fitness"]
        for j in range(fit.layout.field("r").count):
            _field(fit, f"{tag}/fitness", "r", 0, (1 << 31) - 1, " (a range is not negative)", j)
        if "steps" in recs:
            steps = recs["steps"]
            for j, name in enumerate(spec.steps):
                _field(steps, f"{tag}/steps", "step", agent.kg.names.index(name), agent.kg.names.index(name),
                       f" (the config's step {name})", j)
            _field(steps, f"{tag}/steps", "repeat", spec.repeat, spec.repeat, " (the config's repeat)")
        im, sc, stag = self.robot.im, recs["sched"], f"{tag}/scheduler"
        _field(sc, stag, "novelty", 0, novelty_max(im), " (novelty in [0, max(N_init, N_limit)])")
        _field(sc, stag, "progress", PROGRESS_MIN, PROGRESS_MAX, " (progress)")
        _field(sc, stag, "difficulty", DIFFICULTY_MIN, DIFFICULTY_MAX, " (difficulty)")
        _field(sc, stag, "motivation", -MOTIVATION_MAX, MOTIVATION_MAX, " (motivation)")
        step = agent.state.get("step")
        _field(sc, stag, "last_selected", 0, step, " (at most the step counter)")
        _field(sc, stag, "count", 0, step, " (at most the step counter)")
        addr = h.get("learner")
        if lreq is None:
            if addr != NO_RECORD:
                _refuse(where("learner"), addr, "the skill has no learner")
        elif live:
            self.placed(lreq, addr, where("learner"))
            self.hold(lreq, addr)
            self.live[i] = True
            self.learner(spec, Record(self.memory.sram, addr, lreq.layout), f"{tag}/learner")
        elif self.memory.buddy is not None:  # paper: the block went back to the heap
            if addr != NO_RECORD:
                _refuse(where("learner"), addr, "a released learner of the buddy heap has no record")
        else:  # compact: the slot stays reserved
            self.placed(lreq, addr, where("learner"))
            self.hold(lreq, addr, live=False)
        learned = bitset.load(agent.state, "learned") >> i & 1
        rule = self.robot.assessment
        if assessment.counts_fails(rule, spec):  # recheck_base_after: reset when it reaches r
            _field(st, f"{tag}/state", "fails", 0, rule.recheck_base_after - 1,
                   " (f = 0 executions before the base is re-assessed)")
        if rule.keeps_history:  # mastery on m of n (tinydsm/model/assessment.py)
            h = _field(st, f"{tag}/state", "history", 0, (1 << rule.mastery_window) - 1,
                       f" (the last {rule.mastery_window} assessments)")
            if learned != assessment.mastered(h, rule.mastery_passes):
                _refuse(f"agent/state.learned[{i}]", learned, f"{spec.name}'s history {h:#x} says "
                        f"{int(assessment.mastered(h, rule.mastery_passes))} ({rule.mastery_passes} of "
                        f"{rule.mastery_window} at f_thr)")
        elif learned != (f >= spec.f_threshold):
            _refuse(f"agent/state.learned[{i}]", learned, f"{spec.name}'s fitness {f} says "
                    f"{int(f >= spec.f_threshold)} (threshold {spec.f_threshold})")

    def learner(self, spec: "SkillSpec", rec: Record, tag: str) -> None:
        if spec.learner == "sa":
            sa = self.robot.learner.sa
            _field(rec, tag, "temperature", sa.T_end, sa.T_start, " ([T_end, T_start])")
        elif spec.learner == "q":
            q = self.robot.learner.q
            n = qlearning.n_actions(skills.n_params(spec))
            for a in range(n):
                _field(rec, tag, "q", -Q_MAX, Q_MAX, " (|Q| <= 1)", a)
            _field(rec, tag, "epsilon", q.eps_end, q.eps_start, " ([eps_end, eps_start])")
            action = rec.get("action")
            if action >= n and action != qlearning.REEVALUATE:
                _refuse(f"{tag}.action", action, f"is no move of {n} nor {qlearning.REEVALUATE} (re-evaluate)")
            _field(rec, tag, "rejections", 0, n, " (at most the moves)")

    def overlaps(self) -> None:
        spans = sorted(self.spans)
        reach, last = -1, ""
        for start, end, tag in spans:  # address order: each must start past every earlier end
            if start < reach:
                _refuse(tag, start, f"overlaps {last}, which ends at {reach}")
            if end > reach:
                reach, last = end, tag
        m = self.memory
        for module, a in m.arenas.items():
            inside = sum(e - s for s, e, _ in spans if a.base_address <= s < a.base_address + a.size)
            if inside != a.top:
                _refuse(f"mm/{module.value}-arena.top", a.top, f"its records take {inside} B")
        if m.buddy is not None:
            b = m.buddy
            held = sum(1 for s, _, _ in spans if b.base_address <= s < b.base_address + b.heap_bytes)
            used = sum(1 for _, _, free in b.blocks() if not free)
            if used != held:
                _refuse("mm/buddy-heap.tree", used, f"USED blocks, but {held} records are held")

    def bookkeeping(self) -> None:
        m = self.memory
        stats = m.stats
        if m.in_use_bytes() != self.in_use:
            _refuse("mm/memory-stats.in_use", m.in_use_bytes(), f"the held records take {self.in_use} B")
        worst = m.mm_bytes + sum(m.placement.used.values())
        _field(stats, "mm/memory-stats", "peak", self.in_use, worst, " (in_use .. the plan's worst case)")
        slots = m.slots
        if slots is not None:
            live_of = {}
            for i, spec in enumerate(self.robot.skills):
                k = m.slot_of(f"skill:{spec.name}/learner")
                if k is not None:
                    live_of[k] = self.live[i]
            n_slots = m.slot_count
            for w in range(slots.layout.field("live").count):
                word = slots.get("live", w)
                for b in range(32):
                    k = 32 * w + b
                    bit = word >> b & 1
                    if bit != (k < n_slots and live_of.get(k, False)):
                        _refuse(f"mm/learner-slots.live[{k}]", bit, "disagrees with the learner's live flag"
                                if k < n_slots else "is past the last slot")


def check_image(agent: "Agent") -> None:
    """Refuse (ImageError naming the record and field) an image no run of this config writes.

    ``agent`` holds the image (``memory.restore``), its startup records bound and no
    created skill adopted yet (``Agent.from_image``); its header is already checked.
    Reads only. O(image / min_block + records log records).
    """
    _Checker(agent).run()

