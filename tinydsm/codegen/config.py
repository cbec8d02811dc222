"""The tables of ``dsm_config.hpp/.cpp``: a robot's DSM as the runtime's AgentConfig.

Everything comes from the model's own objects, never re-converted: the validated
``RobotConfig`` (its Q16.16 integers), ``KnowledgeGraph.from_robot`` (edges, order,
available set), the ``MemoryMap`` of ``tinydsm.model.agent.memory_map`` (every planned request,
each allocator's place, where the startup records land) and the ``Layout`` objects of every
record whose shape varies with the config (per-skill field offsets). Plan order throughout,
so the same config gives the same bytes.
"""

from __future__ import annotations

from dataclasses import dataclass

from tinydsm.config.naming import c_identifier, c_identifiers
from tinydsm.model import agent as agent_mod
from tinydsm.model import assessment as assessment_mod
from tinydsm.model import persist as persist_mod
from tinydsm.model import skills as skills_mod
from tinydsm.model.kg import NO_SKILL, KnowledgeGraph
from tinydsm.model.layout import Layout
from tinydsm.model.memory.regions import MemoryMap
from tinydsm.model.memory.requests import PLAN_MODULES
from tinydsm.model.memory.sizing import MEMORY_STATS
from tinydsm.model.errors import ConfigError
from tinydsm.model.program import RUNTIME_LIMITS
from tinydsm.model.sas import FORCE_MAX, TAU_MAX_MS
from tinydsm.model.params import LEARNER_KINDS, PROGRESS_POST, RobotConfig, SkillSpec
from tinydsm.model.sas import POSE_SAMPLES
from tinydsm.model.fixed import Q16_MAX, Q16_MIN

from .skill_code import skill_functions

__all__ = ["config_context", "NO_PLAN", "NO_RECORD_OFFSET"]

#: The runtime's fixed buffers: learned parameters and observations of one skill (csrc skills.hpp),
#: and the actuators of the SAS (sas.hpp, Action).
MAX_PARAMS, MAX_OBSERVATIONS, MAX_ACTUATORS = (RUNTIME_LIMITS[k] for k in ("params", "observations", "actuators"))
#: "No record" in a plan index or an image offset (the runtime's NO_PLAN).
NO_PLAN = 0xFFFF_FFFF
NO_RECORD_OFFSET = 0xFFFF_FFFF
#: "No learner slot" (the runtime's NO_SLOT) and "no arena: the buddy heap" (NO_ARENA).
NO_SLOT = 0xFFFF
NO_ARENA = 0xFF
#: The members of the region plan's rows, in the order of their structs (regions.hpp): the
#: template names each value and static_asserts this order with offsetof.
RECORD_FIELDS = ("size", "module", "releasable", "slot", "skill", "part")
ARENA_FIELDS = ("meta", "base", "size", "alignment")
#: The record parts of one skill, as the plan tags them (tinydsm.model.agent.skill_requests).
_PARTS = ("state", "fitness", "steps", "scheduler", "learner")
#: The startup records by tag, as tinydsm::RecordPart names them.
_STARTUP_PARTS = {"agent/state": "agent_state", "agent/kg": "kg", "agent/kg_work": "kg_work",
                  "agent/skills": "skill_table", "sas/pose": "pose_buffer", "sas/command": "command_buffer"}


@dataclass(frozen=True, kw_only=True)
class Fields:
    """A struct instance the template writes as named assignments: (field, C++ expression)."""

    items: tuple[tuple[str, str], ...]


def _u32(v: int) -> str:
    """A uint32 member: NO_PLAN by the runtime's name, any other value as a literal."""
    return "NO_PLAN" if v == NO_PLAN else f"{v}u"


def _skill(v: int) -> str:
    """A uint16 skill index: NO_SKILL by the runtime's name."""
    return "NO_SKILL" if v == NO_SKILL else f"{v}u"


def _q16(v: int) -> str:
    """An int32 (Q16.16) member: the ends of the range by the runtime's names (fixed.hpp), as
    INT32_MIN has no literal of its own."""
    return {Q16_MIN: "Q16_MIN", Q16_MAX: "Q16_MAX"}.get(v, str(v))


def _range_table(robot: RobotConfig) -> tuple[list[tuple[int, int]], list[int]]:
    """Every skill's learned ranges (lo, hi) back to back (SkillProgram.params), and each
    skill's offset into them; skills with equal ranges (copies of one skill) share them. O(skills)."""
    ranges: list[tuple[int, int]] = []
    at = []
    seen: dict[tuple, int] = {}
    for spec in robot.skills:
        rs = tuple((p.lo, p.hi) for p in spec.program.params)
        if rs not in seen:
            seen[rs] = len(ranges)
            ranges.extend(rs)
        at.append(seen[rs])
    return ranges or [(0, 0)], at


def _sensor_row(robot: RobotConfig, sensor: str) -> tuple[int, int, int]:
    """(scalar, lo, hi) of a SAS sensor: how the agent reads it (Agent._read)."""
    st = robot.sensor_type(sensor)
    if st is None or st.reasoner != "scalar":
        return (0, 0, 0)
    return (1, st.packet[0].lo, st.packet[0].hi)


def _actuator_row(robot: RobotConfig, actuator: str) -> tuple[int, int, int]:
    """(lo, hi, tau_max_ms) a SAS actuator's CommandBuffer entry may hold (image_check.sas)."""
    at = robot.actuator_type(actuator)
    if at is None:
        return (-FORCE_MAX, FORCE_MAX, TAU_MAX_MS)
    value, tau = at.command
    return (min(value.lo, 0), max(value.hi, 0), tau.hi)


def _spec_fields(robot: RobotConfig, spec: SkillSpec, index: dict[str, int], fns: tuple[str, str],
                 range_at: int) -> Fields:
    p = spec.program
    if len(robot.sas_actuators) > MAX_ACTUATORS:
        raise ConfigError("sas.actuators", list(robot.sas_actuators),
                          f"the C++ runtime's action holds at most {MAX_ACTUATORS} actuators")
    where = f"skills[{index[spec.name]}]"
    if len(p.params) > MAX_PARAMS:  # the runtime's fixed buffers
        raise ConfigError(f"{where}.learn", [q.name for q in p.params],
                          f"skill {spec.name}: the C++ runtime holds at most {MAX_PARAMS} learned parameters a skill "
                          f"(this one: {len(p.params)})")
    if len(p.o) > MAX_OBSERVATIONS:
        raise ConfigError(f"{where}.fitness", f"{len(p.o)} terms", f"skill {spec.name}: the C++ runtime holds at most "
                          f"{MAX_OBSERVATIONS} observations o (and as many t and r) a skill, though the model "
                          f"takes up to 16")
    learner = 0 if spec.learner == "none" else 1 + LEARNER_KINDS.index(spec.learner)
    base = NO_SKILL if spec.base is None else index[spec.base]
    return Fields(items=(
        ("kind", f"SkillKind::{spec.kind}"), ("learner", f"LearnerKind::{('none', *LEARNER_KINDS)[learner]}"),
        ("f_threshold", str(spec.f_threshold)), ("tau_ms", f"{spec.tau_ms}u"),
        ("min_distance", str(spec.min_distance)), ("psi_range", str(spec.psi_range)),
        ("min_angle", str(spec.min_angle)), ("xy_range", str(spec.xy_range)),
        ("distance", str(spec.distance)), ("angle", str(spec.angle)),
        ("tau_min_ms", f"{spec.tau_min_ms}u"), ("tau_max_ms", f"{spec.tau_max_ms}u"),
        ("repeat", f"{spec.repeat}u"), ("range_mm", str(spec.range_mm)),
        ("monitor_steps", f"{int(spec.monitor_steps)}u"), ("base", _skill(base)),
        ("fitness_fn", f"&{fns[0]}"), ("actions_fn", fns[1] if fns[1] == "nullptr" else f"&{fns[1]}"),
        ("ranges", f"RANGES + {range_at}"), ("n_ranges", f"{len(p.params)}u"),
        ("sensor", f"{max(robot.sensor_index(spec), 0)}u"),
        ("scalar", f"{_sensor_row(robot, spec.sensors[0])[0] if spec.sensors else 0}u"),
    ))


def _shape(robot: RobotConfig, spec: SkillSpec, tags: dict[str, int], seq_first: int) -> tuple:
    """The skill's SkillShape, and the layouts it was read from (None for a record it lacks)."""
    k, n_obs = skills_mod.n_params(spec), skills_mod.n_observations(spec)
    history, fails = robot.assessment.keeps_history, assessment_mod.counts_fails(robot.assessment, spec)
    state, fit = skills_mod.skill_state_layout(k, history, fails), skills_mod.fitness_layout(n_obs)
    steps = skills_mod.sequence_layout(len(spec.steps)) if spec.is_sequence else None
    rec = {p: tags.get(f"skill:{spec.name}/{p}", NO_PLAN) for p in _PARTS}
    learner = agent_mod.learner_layout(robot, spec) if spec.learner != "none" else None
    return Fields(items=(
        ("k", f"{k}u"), ("n_obs", f"{n_obs}u"), ("n_steps", f"{len(spec.steps) if steps else 0}u"),
        ("seq_first", f"{seq_first}u"),
        ("st_fitness", f"{state.offset('fitness')}u"), ("st_params", f"{state.offset('params')}u"),
        ("st_executions", f"{state.offset('executions')}u"), ("st_id", f"{state.offset('id')}u"),
        ("st_flags", f"{state.offset('flags')}u"),
        ("st_history", f"{state.offset('history') if history else 0}u"),
        ("st_fails", f"{state.offset('fails') if fails else 0}u"),
        ("fit_t", f"{fit.offset('t')}u"), ("fit_r", f"{fit.offset('r')}u"), ("fit_o", f"{fit.offset('o')}u"),
        ("steps_step", f"{steps.offset('step') if steps else 0}u"),
        ("steps_repeat", f"{steps.offset('repeat') if steps else 0}u"),
        ("rec_state", _u32(rec["state"])), ("rec_fitness", _u32(rec["fitness"])), ("rec_steps", _u32(rec["steps"])),
        ("rec_sched", _u32(rec["scheduler"])), ("rec_learner", _u32(rec["learner"])),
        ("learner_bytes", f"{learner.size if learner else 0}u"),
    )), state, fit, steps, learner


def config_context(robot: RobotConfig, memory: MemoryMap | None = None) -> dict[str, object]:
    """The variables of ``dsm_config.hpp.j2`` and ``dsm_config.cpp.j2`` for ``robot``;
    ``memory`` is the robot's placed plan (``tinydsm.model.agent.memory_map``), made here when
    not given, and left as it is.

    O(plan). Raises ConfigError for a name no C identifier comes from or two skills whose
    identifiers are equal (tinydsm.config.naming), BudgetError for a plan over the robot's budget
    (tinydsm.model.agent.memory_map).
    """
    name = c_identifier("name", robot.name)
    kg = KnowledgeGraph.from_robot(robot)
    names = c_identifiers((f"skills[{i}].name", s.name) for i, s in enumerate(robot.skills))  # unique after - -> _
    if memory is None:
        memory = agent_mod.memory_map(robot)
    requests = list(memory.requests)
    tags = {r.tag: i for i, r in enumerate(requests)}
    # where the plan puts the startup records: allocated in a map of the same placement, not sized again
    startup = MemoryMap(memory.requests, memory.config, memory.placement).alloc_phase("startup")
    plan = memory.placement
    meta = {what: addr for what, _, addr in plan.meta}
    region = {r.name: r for r in memory.regions}
    slot_of = {r.tag: i for i, r in enumerate(x for x in requests if x.releasable)}

    index = {s.name: i for i, s in enumerate(robot.skills)}
    records = [dict(tag=r.tag, row=Fields(items=(
        ("size", f"{r.layout.size}u"), ("module", f"Module::{r.module.name.lower()}"),
        ("releasable", f"{int(r.releasable)}u"),
        ("slot", f"{slot_of[r.tag]}u" if r.tag in slot_of else "NO_SLOT"),
        ("skill", _skill(NO_SKILL if r.skill is None else index[r.skill])),
        ("part", "RecordPart::" + (_STARTUP_PARTS[r.tag] if r.skill is None else r.tag.rsplit("/", 1)[1])))))
               for r in requests]
    arenas = [dict(module=m.value, row=Fields(items=(
        ("meta", f"{meta[f'{m.value} arena']}u"), ("base", f"{a.base_address}u"), ("size", f"{a.size}u"),
        ("alignment", f"{a.alignment}u")))) for m, a in memory.arenas.items()]
    arena_of = [next((f"{j}u" for j, m in enumerate(memory.arenas) if m is pm), "NO_ARENA") for pm in PLAN_MODULES]
    buddy = None
    if memory.buddy is not None:
        b = memory.buddy
        buddy = Fields(items=(("meta", f"{meta['buddy heap']}u"), ("heap", f"{region['Heap'].base}u"),
                              ("heap_bytes", f"{b.heap_bytes}u"), ("min_block", f"{b.min_block}u"),
                              ("alignment", f"{b.alignment}u")))

    specs, shapes, seq_steps = [], [], []
    shape_layouts: dict[str, Layout] = {}
    functions, fns = skill_functions(robot, names)
    a_ranges, range_at = _range_table(robot)
    for i, spec in enumerate(robot.skills):
        specs.append(_spec_fields(robot, spec, index, fns[i], range_at[i]))
        fields, *layouts = _shape(robot, spec, tags, len(seq_steps))
        shapes.append(fields)
        for layout in layouts:
            if layout is not None:
                shape_layouts[layout.name] = layout
        if spec.is_sequence:
            seq_steps.extend(index[s] for s in spec.steps)
    at = {tag: rec.base for tag, rec in startup.items()}
    available = [kg.available >> (32 * j) & 0xFFFF_FFFF for j in range(max(1, (kg.n + 31) // 32))]
    edge_start, edges, at_e = [], [], 0
    for r in kg.requires:
        edge_start.append(at_e)
        edges.extend(r)
        at_e += len(r)
    edge_start.append(at_e)
    im, sa, q = robot.im, robot.learner.sa, robot.learner.q
    return {
        "robot": name,
        "policy": robot.memory.policy,
        "n_skills": kg.n,
        "n_edges": kg.n_edges,
        "words": len(available),
        "skill_names": names,
        "image_bytes": len(memory.sram),
        "image_magic": agent_mod.IMAGE_MAGIC,
        # the bounds the runtime checks a config against, from the model's (static_asserted)
        "candidate_executions_max": max(assessment_mod.CANDIDATE_EXECUTIONS),
        "mastery_window_max": assessment_mod.MASTERY_WINDOW_MAX,
        "recheck_after_max": assessment_mod.RECHECK_AFTER_MAX,
        "pose_samples_max": max(POSE_SAMPLES),
        "image_version": agent_mod.IMAGE_VERSION,
        "plan_hash": agent_mod.plan_hash(robot, requests),
        "snapshot_magic": persist_mod.SNAPSHOT_MAGIC,
        "snapshot_version": persist_mod.SNAPSHOT_VERSION,
        "persist": robot.persist,
        "aliases": {
            "AgentState": agent_mod.agent_state_layout(kg.n).name,
            "KgTable": requests[tags["agent/kg"]].layout.name,
            "KgWork": requests[tags["agent/kg_work"]].layout.name,
            "SkillTable": agent_mod.skill_table_layout(kg.n).name,
        },
        "startup": {k.split("/")[1]: v for k, v in at.items()},
        "n_startup": len(startup),
        "specs": specs,
        "shapes": shapes,
        "seq_steps": seq_steps or [0],
        "functions": functions,
        "a_ranges": a_ranges,
        "available": available,
        "edge_start": edge_start,
        "edges": edges or [0],
        "order": list(kg.order) or [0],
        "im": Fields(items=tuple((f, _q16(getattr(im, f))) for f in
                                 ("N_init", "N_limit", "beta", "gamma", "p_scale", "p_offset", "p_post",
                                  "f_threshold")) + (("progress_post", f"{PROGRESS_POST.index(im.progress_post)}u"),
                                                     ("progress_min", _q16(im.progress_min)))),
        "sa": Fields(items=tuple((f, _q16(getattr(sa, f))) for f in
                                 ("T_start", "T_end", "T_step", "energy_scale", "step_gain", "step_min"))),
        "q": Fields(items=tuple((f, _q16(getattr(q, f))) for f in
                                ("alpha", "eps_start", "eps_end", "eps_decay", "step_gain", "step_min"))),
        "initial_random": int(robot.initial_action == "random"),
        "pose_samples": robot.pose_samples,
        "n_actuators": len(robot.sas_actuators),
        "max_actuators": MAX_ACTUATORS,
        "max_params": MAX_PARAMS,
        "max_observations": MAX_OBSERVATIONS,
        "command_layout": requests[tags["sas/command"]].layout.name,
        "sensors": [_sensor_row(robot, s) for s in robot.sas_sensors],
        "actuators": [_actuator_row(robot, a) for a in robot.sas_actuators],
        "assessment": Fields(items=tuple((f, f"{getattr(robot.assessment, f)}u") for f in
                                         ("candidate_executions", "mastery_passes", "mastery_window",
                                          "recheck_base_after"))),
        "records": records,
        "record_fields": RECORD_FIELDS,
        "arenas": arenas,
        "arena_fields": ARENA_FIELDS,
        "arena_of": arena_of,
        "buddy": buddy,
        "slots": _u32(meta.get("learner slots", NO_PLAN)),
        "n_slots": len(slot_of),
        "stats": meta["memory stats"],
        "mm_bytes": region["MM"].size,
        "resource_balancing": int(robot.memory.resource_balancing),
        "has_slots": "learner slots" in meta,
        "stats_layout": MEMORY_STATS.name,
        "shape_layouts": sorted(shape_layouts),
    }
