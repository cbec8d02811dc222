"""The robot config: TOML validated into the model's frozen dataclasses, KG checks included.

The dataclasses are the model's (``tinydsm.model.params``). Numbers of the decision path are
converted to Q16.16 here, once, so the model and the generated firmware share the same
integers. Every error names its key (``skills[2].requires``) and the offending value. The
``[pins]`` table is read by ``tinydsm.config.pins``, the experiment config by
``tinydsm.config.experiment``.
"""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path
from typing import Any, Mapping

from tinydsm.model import kg
from tinydsm.model.assessment import CANDIDATE_EXECUTIONS, MASTERY_WINDOW_MAX, RECHECK_AFTER_MAX, AssessmentConfig
from tinydsm.model.errors import ConfigError, did_you_mean
from tinydsm.model.fixed import Q16_MIN, Q16_ONE, q16_from_float, q16_to_float
from tinydsm.model.memory.requests import MemoryConfig
from tinydsm.model.params import (
    FLASH_BYTES,
    FLASH_SECTOR,
    LEARNER_KINDS,
    PERSIST_MAX_SECTORS,
    PERSIST_SECTORS,
    PROGRESS_POST,
    SKILL_KINDS,
    FirmwareConfig,
    ImParams,
    LearnerParams,
    PersistConfig,
    QParams,
    RobotConfig,
    SaParams,
    SkillSpec,
)
from tinydsm.model.sas import POSE_SAMPLES
from tinydsm.model.sas_types import builtin_types, parse_types

from .mailbox import refuse_oversized_sequences
from .naming import check_name
from .skill_spec import WRITTEN_KEYS, parse_written
from .pins import parse_pins
from .tables import Table, read_toml
from .world import POSE_LIMIT_MM, WorldParams  # the world is configured here, not modelled

__all__ = ["load_robot", "parse_robot", "MAX_SKILLS", "IM_MAX", "MAX_OBSERVATIONS", "MEMORY_INT_MAX",
           "FIRMWARE_LOGS", "FIRMWARE_RANGES"]

MAX_SKILLS = kg.MAX_SKILLS  # skill indices are uint16 on the target; 0xFFFF means none
#: Cap of every IM magnitude (N_init, N_limit, p_scale, p_offset, p_post, progress_min): over 6x
#: the paper's largest value (N_limit = 150), and small enough that n * p * d stays inside q48_mul's int64
#: domain for the largest KG (d < 16 for 65,535 skills; docs/fixed-point.md).
IM_MAX = 1_000.0
MAX_OBSERVATIONS = 16  # fitness.py's exact-clamp argument holds up to here
#: [memory] integer keys and their upper bounds: addresses and sizes are uint32 on the target.
MEMORY_INT_MAX = {"buddy_min_block": 1 << 31, "buddy_heap_bytes": 1 << 31, "alignment": 4096,
                  "sram_bytes": (1 << 32) - 1, "sdk_reserved_bytes": (1 << 32) - 1}

#: Where the firmware's log lines go ([firmware] log): USB CDC stdio, the link UART's TX, nowhere.
FIRMWARE_LOGS = ("usb", "link", "none")
#: [firmware] integer keys and their ranges. The watchdog's upper bound is the RP2040's
#: (a 24-bit count of 0.5 us ticks, errata RP2040-E1); its lower one leaves room for a log
#: line blocked on USB (the SDK gives up after 500 ms). A PWM of 100 Hz..100 kHz is within
#: the slice's 8-bit divider and 16-bit period at any clk_sys from 12 MHz to 266 MHz.
FIRMWARE_RANGES = {"link_timeout_ms": (100, 60_000), "watchdog_ms": (1_000, 8_388), "pwm_hz": (100, 100_000)}


def _threshold(t: Table, k: str, default: Any) -> int:
    v = t.number(k, default)
    q = q16_from_float(float(v)) if 0 < v <= 1 else 0
    if q <= 0:  # also refuses a positive value that rounds to 0 in Q16.16
        raise ConfigError(t.key(k), v, "must be in (0, 1] (and at least 2^-17)")
    return q


def _parse_im(t: Table) -> ImParams:
    post = t.get("progress_post", "complement", (str,))
    if post not in PROGRESS_POST:
        raise ConfigError(t.key("progress_post"), post, f"must be one of {', '.join(PROGRESS_POST)}")
    # Each cap keeps the motivation n * p * d inside q48_mul's int64 domain: n <= IM_MAX = 1,000,
    # |p| <= p_scale + p_offset <= 2,000 and d < 16 (at most MAX_SKILLS - 1 prerequisites, each
    # f <= 1) give |n * p| < 2^54 and |n * p * d| < 2^58 as q48_mul forms them (docs/fixed-point.md).
    # p_offset had no cap; it has the one of the other IM parameters.
    p_offset = t.q16("p_offset", 20.0, lo=0, hi=IM_MAX)
    im = ImParams(
        N_init=t.q16("N_init", 50.0, lo=0, hi=IM_MAX), N_limit=t.q16("N_limit", 100.0, positive=True, hi=IM_MAX),
        beta=t.q16("beta", 0.1, lo=0, hi=1), gamma=t.q16("gamma", 0.003, lo=0, hi=1),
        p_scale=t.q16("p_scale", 80.0, lo=0, hi=IM_MAX), p_offset=p_offset,
        p_post=t.q16("p_post", t.data.get("p_offset", 20.0), lo=0, hi=IM_MAX),
        f_threshold=_threshold(t, "f_threshold", 0.95), progress_post=post,
        progress_min=t.q16("progress_min", q16_to_float(Q16_MIN), lo=q16_to_float(Q16_MIN), hi=IM_MAX),
    )
    t.done()
    return im


_SKILL_KEYS_BY_KIND = {
    "atomic_linear": {"tau_ms", "min_distance_mm", "psi_range_deg"},
    "atomic_angular": {"tau_ms", "min_angle_deg", "xy_range_mm"},
    "move_linear": {"distance_mm", "tau_min_ms", "tau_max_ms"},
    "move_angular": {"angle_deg", "tau_min_ms", "tau_max_ms"},
    "sequence": {"steps", "repeat", "range_mm", "monitor_steps"},
}


def _parse_skill(t: Table, im: ImParams, default_learner: str, ctx: dict[str, Any]) -> SkillSpec:
    name = check_name(t.key("name"), t.get("name", ..., (str,)))
    if "kind" not in t.data and "fitness" not in t.data:
        raise t.missing("kind", f"is required: one of {', '.join(SKILL_KINDS)}, or the skill "
                                "written out in the skill language (a fitness table)")
    if "kind" not in t.data:  # written in the skill language (skill_spec.py)
        foreign = sorted(set(t.data) & set().union(*_SKILL_KEYS_BY_KIND.values()) - set(WRITTEN_KEYS))
        if foreign:
            raise ConfigError(t.key(foreign[0]), t.data[foreign[0]],
                              f"skill {name}: applies to a kind; a written skill (no kind) has "
                              f"{', '.join(WRITTEN_KEYS)}")
        common = dict(name=name, requires=t.names("requires"), sensors=t.names("sensors"),
                      actuators=t.names("actuators"),
                      f_threshold=_threshold(t, "f_threshold", im.f_threshold / Q16_ONE))
        return parse_written(t, t.path, common, ctx["sensors"], ctx["actuators"], ctx["types"], ctx["earlier"],
                             default_learner, LEARNER_KINDS)
    kind = t.get("kind", ..., (str,))
    if kind not in SKILL_KINDS:
        raise ConfigError(t.key("kind"), kind, f"must be one of {', '.join(SKILL_KINDS)}")
    foreign = sorted(set(t.data) & set().union(*_SKILL_KEYS_BY_KIND.values()) - _SKILL_KEYS_BY_KIND[kind])
    if foreign:
        raise ConfigError(t.key(foreign[0]), t.data[foreign[0]], f"does not apply to kind {kind}")
    learnable = SKILL_KINDS[kind] > 0
    learner = t.get("learner", "auto" if learnable else "none", (str,))
    if learner == "auto":
        learner = default_learner
    if learner not in (LEARNER_KINDS if learnable else ("none",)):
        allowed = ", ".join(LEARNER_KINDS) + ", auto" if learnable else "none"
        raise ConfigError(t.key("learner"), learner, f"unknown learner for kind {kind}; choose {allowed}")
    kw: dict[str, Any] = dict(
        name=name, kind=kind, requires=t.names("requires"), sensors=t.names("sensors"),
        actuators=t.names("actuators"), f_threshold=_threshold(t, "f_threshold", im.f_threshold / Q16_ONE),
        learner=learner,
    )
    if kind.startswith("atomic"):
        kw["tau_ms"] = t.integer("tau_ms", 500, positive=True, hi=8000)
    if kind == "atomic_linear":
        kw["min_distance"] = t.q16("min_distance_mm", 20.0, positive=True, hi=10_000)
        kw["psi_range"] = t.q16("psi_range_deg", 10.0, positive=True, hi=180)
    if kind == "atomic_angular":
        kw["min_angle"] = t.q16("min_angle_deg", 20.0, positive=True, hi=180)
        kw["xy_range"] = t.q16("xy_range_mm", 10.0, positive=True, hi=10_000)
    if kind == "move_linear":
        kw["distance"] = t.q16("distance_mm", 50.0, positive=True, hi=10_000)
    if kind == "move_angular":
        kw["angle"] = t.q16("angle_deg", 90.0, positive=True, hi=180)
    if kind.startswith("move"):
        kw["tau_min_ms"] = t.integer("tau_min_ms", 0, lo=0, hi=8000)
        kw["tau_max_ms"] = t.integer("tau_max_ms", 8000, positive=True, hi=8000)
        if kw["tau_max_ms"] <= kw["tau_min_ms"]:
            raise ConfigError(t.key("tau_max_ms"), kw["tau_max_ms"], "must exceed tau_min_ms")
        if not kw["requires"]:
            raise ConfigError(t.key("requires"), [], f"a {kind} skill reuses the forces of its first prerequisite")
    if kind == "sequence":
        kw["steps"] = t.names("steps", ...)
        if not kw["steps"]:
            raise ConfigError(t.key("steps"), [], "must name at least one skill")
        kw["repeat"] = t.integer("repeat", 1, positive=True, hi=64)
        kw["range_mm"] = t.q16("range_mm", 150.0, positive=True, hi=10_000)
        kw["monitor_steps"] = t.get("monitor_steps", True, (bool,))
    t.done()
    return SkillSpec(**kw)


_UNIT_Q = ("alpha", "eps_start", "eps_end", "eps_decay")


def _parse_learner(t: Table) -> LearnerParams:
    kind = t.get("kind", "sa", (str,))
    if kind not in LEARNER_KINDS:
        raise ConfigError(t.key("kind"), kind, f"unknown learner; choose one of {', '.join(LEARNER_KINDS)}")
    sa_t, q_t = t.table("sa"), t.table("q")
    sa = SaParams(**{f.name: sa_t.q16(f.name, f.default / Q16_ONE, lo=0) for f in fields(SaParams)})
    # alpha and epsilon are a rate and probabilities: at most 1. alpha <= 1 also makes each
    # Q-value a convex step toward a reward in [-1, 1], so |Q| <= 1 and the plain int32 sum
    # q + alpha * (r - q) cannot overflow (docs/fixed-point.md).
    q = QParams(**{f.name: q_t.q16(f.name, f.default / Q16_ONE, lo=0, **({"hi": 1} if f.name in _UNIT_Q else {}))
                   for f in fields(QParams)})
    for tab, params in ((sa_t, sa), (q_t, q)):
        tab.done()
        for name in ("step_gain", "step_min"):
            if not 0 < getattr(params, name) <= Q16_ONE:
                raise ConfigError(tab.key(name), getattr(params, name) / Q16_ONE, "must be in (0, 1]")
    for tab, name, ok, what in (
        (sa_t, "T_step", sa.T_step > 0, "must be positive"),
        (sa_t, "T_end", sa.T_end > 0, "must be positive"),
        (q_t, "eps_decay", 0 < q.eps_decay <= Q16_ONE, "must be in (0, 1]"),
    ):
        if not ok:
            raise ConfigError(tab.key(name), tab.data.get(name), what)
    # an ordered pair blames the key the user set (both set: the first)
    for tab, (a, va), (b, vb) in ((sa_t, ("T_start", sa.T_start), ("T_end", sa.T_end)),
                                  (q_t, ("eps_start", q.eps_start), ("eps_end", q.eps_end))):
        if va < vb:
            if a in tab.data or b not in tab.data:
                raise ConfigError(tab.key(a), tab.data.get(a, va / Q16_ONE), f"must be at least {b} ({vb / Q16_ONE:g})")
            raise ConfigError(tab.key(b), tab.data[b], f"must be at most {a} ({va / Q16_ONE:g})")
    t.done()
    return LearnerParams(kind=kind, sa=sa, q=q)


def _parse_world(t: Table, cls: type) -> Any:
    """The [world] table: its preset (docs/world.md, "Presets"), then its own keys on top."""
    from tinydsm.config.world import DEFAULT_PRESET, PRESETS

    name = t.get("preset", DEFAULT_PRESET, (str,))
    if name not in PRESETS:
        raise ConfigError(t.key("preset"), name, f"must be one of {', '.join(map(repr, PRESETS))}"
                                                 + did_you_mean(name, PRESETS))
    own = Table({k: v for k, v in t.data.items() if k != "preset"}, t.path)
    return _parse_dataclass(cls, own, "world", base=PRESETS[name])


def _parse_dataclass(cls: type, t: Table, prefix: str, base: Mapping[str, Any] | None = None) -> Any:
    """Build a frozen dataclass from a table, over ``base``'s values; its __post_init__ validates."""
    known = {f.name for f in fields(cls)}
    for k in t.data:
        if k not in known:
            raise t.unknown(k, known)
    base = base or {}
    try:
        return cls(**{**base, **t.data})
    except (TypeError, ValueError) as exc:
        # the dataclass names its field first ("world.mass_g must be ..."): report that key
        key, _, problem = str(exc).partition(" ")
        field_name = key.rpartition(".")[2]
        problem = problem.rpartition(", got ")[0] or problem  # the value is echoed by the error itself
        if field_name in t.data:
            raise ConfigError(t.key(field_name), t.data[field_name], problem) from None
        if key.startswith(prefix + "."):  # a field the table did not set: its default is the culprit
            whose = "the preset's value" if field_name in base else "the default"
            raise ConfigError(key, None, f"{problem} ({whose}); set it or change what bounds it") from None
        raise ConfigError(prefix, None, str(exc)) from None


#: What a robot config must give: the others ([im], [learner], [memory], [world]) have defaults.
_REQUIRED_TOP = ("name", "sas", "kg", "skills")
_REQUIRED_TEXT = "name, [sas], [kg] and at least one [[skills]]"


def _parse_memory(t: Table) -> MemoryConfig:
    for k, hi in MEMORY_INT_MAX.items():  # the allocators' own checks see only machine-sized integers
        v = t.data.get(k)
        if isinstance(v, int) and not isinstance(v, bool) and v > hi:
            raise ConfigError(t.key(k), v, f"must be at most {hi} (sizes and addresses are uint32)")
    return _parse_dataclass(MemoryConfig, t, "memory")


def _parse_persist(t: Table) -> PersistConfig:
    """The ``[persist]`` table: whole sectors inside the 2 MiB flash, at least two of them."""
    sectors = t.integer("sectors", PERSIST_SECTORS, lo=2, hi=PERSIST_MAX_SECTORS)
    offset = t.integer("offset", FLASH_BYTES - sectors * FLASH_SECTOR, lo=0, hi=FLASH_BYTES - FLASH_SECTOR)
    if offset % FLASH_SECTOR:
        raise ConfigError(t.key("offset"), offset, f"must be a multiple of {FLASH_SECTOR} (a flash sector)")
    if offset + sectors * FLASH_SECTOR > FLASH_BYTES:
        raise ConfigError(t.key("offset"), offset, f"{sectors} sectors from here end past the "
                                                  f"{FLASH_BYTES >> 20} MiB flash")
    every = t.integer("every_steps", 20, lo=1, hi=1_000_000)
    t.done()
    return PersistConfig(offset=offset, sectors=sectors, every_steps=every)


def _parse_firmware(t: Table) -> FirmwareConfig:
    """The ``[firmware]`` table; every key optional. Raises ConfigError naming the key."""
    defaults = FirmwareConfig()
    log = t.get("log", defaults.log, (str,))
    if log not in FIRMWARE_LOGS:
        raise ConfigError(t.key("log"), log, f"must be one of {', '.join(map(repr, FIRMWARE_LOGS))}")
    ints = {k: t.integer(k, getattr(defaults, k), lo=lo, hi=hi) for k, (lo, hi) in FIRMWARE_RANGES.items()}
    t.done()
    return FirmwareConfig(log=log, **ints)


def _parse_assessment(t: Table) -> AssessmentConfig:
    """The ``[assessment]`` table; every key optional. Raises ConfigError naming the key."""
    k = t.integer("candidate_executions", 1)
    if k not in CANDIDATE_EXECUTIONS:
        raise ConfigError(t.key("candidate_executions"), k, "must be an odd number from 1 to 9")
    n = t.integer("mastery_window", 1, lo=1, hi=MASTERY_WINDOW_MAX)
    m = t.integer("mastery_passes", 1, lo=1, hi=MASTERY_WINDOW_MAX)
    if m > n:
        raise ConfigError(t.key("mastery_passes"), m, f"must be at most mastery_window ({n})")
    r = t.integer("recheck_base_after", 0, lo=0, hi=RECHECK_AFTER_MAX)
    t.done()
    return AssessmentConfig(candidate_executions=k, mastery_passes=m, mastery_window=n, recheck_base_after=r)


def parse_robot(data: Mapping[str, Any]) -> RobotConfig:
    """Validate a parsed robot TOML document into a RobotConfig (KG checks included)."""
    top = Table(data, "")
    for k in _REQUIRED_TOP:
        if k not in top.data:
            hint = ("; this file holds an experiment's keys (events, minutes): give it as --experiment "
                    "(of run or verify, the commands that take one)" if {"events", "minutes"} & set(top.data) else "")
            raise ConfigError(k, None, f"is required: a robot config needs {_REQUIRED_TEXT}{hint}")
    name = check_name("name", top.get("name", ..., (str,)))
    sas, kgt = top.table("sas"), top.table("kg")
    for tab, keys in ((sas, ("sensors", "actuators")), (kgt, ("sensors", "actuators"))):
        for k in keys:
            if k not in tab.data:
                raise tab.missing(k, "is required (it may be empty)")
    pose_samples = sas.integer("pose_samples", 1)
    if pose_samples not in POSE_SAMPLES:
        raise ConfigError(sas.key("pose_samples"), pose_samples, "must be an odd number from 1 to 9")
    initial = top.get("initial_action", "empty", (str,))
    if initial not in ("empty", "random"):
        raise ConfigError("initial_action", initial, "must be 'empty' or 'random'")
    im = _parse_im(top.table("im"))
    learner = _parse_learner(top.table("learner"))
    raw_skills = top.get("skills", ..., (list,))
    if not raw_skills:
        raise ConfigError("skills", raw_skills, "must hold at least one skill")
    if len(raw_skills) > MAX_SKILLS:
        raise ConfigError("skills", len(raw_skills), f"at most {MAX_SKILLS} skills")
    kg_sensors, kg_actuators = kgt.table("sensors"), kgt.table("actuators")
    for tab in (kg_sensors, kg_actuators):  # name = "type"
        for k in tab.data:
            check_name(tab.key(k), k)
            check_name(tab.key(k), tab.get(k, ..., (str,)))  # the type, too, may name C code
    kgt.done()
    types_t = top.table("types")
    for group in ("sensors", "actuators"):
        for k in dict(types_t.data.get(group, {})):
            check_name(f"types.{group}.{k}", k)
    types = parse_types(types_t.data, "types", builtin_types())
    types_t.used.update(types_t.data)
    ctx: dict[str, Any] = dict(sensors=dict(kg_sensors.data), actuators=dict(kg_actuators.data), types=types,
                               earlier={})
    parsed: list[SkillSpec] = []
    for i, s in enumerate(raw_skills):
        spec = _parse_skill(Table(s, f"skills[{i}]"), im, learner.kind, ctx)
        ctx["earlier"][spec.name] = spec
        parsed.append(spec)
    skills = tuple(parsed)
    memory = _parse_memory(top.table("memory"))
    world = _parse_world(top.table("world"), WorldParams)
    robot = RobotConfig(
        name=name, sas_sensors=sas.names("sensors"), sas_actuators=sas.names("actuators"),
        kg_sensors=tuple(kg_sensors.data.items()), kg_actuators=tuple(kg_actuators.data.items()),
        skills=skills, im=im, learner=learner, memory=memory, world=world, initial_action=initial,
        pins=parse_pins(top.table("pins"), tuple((a, kg_actuators.data.get(a)) for a in sas.names("actuators")),
                        tuple((s, types[0].get(kg_sensors.data.get(s))) for s in sas.names("sensors"))),
        firmware=_parse_firmware(top.table("firmware")),
        pose_samples=pose_samples, persist=_parse_persist(top.table("persist")),
        assessment=_parse_assessment(top.table("assessment")),
        # the built-in types and the [types] table's: how the agent reads each sensor and what
        # range each actuator's command holds (image_check, the generated tables)
        sensor_types=tuple(types[0].values()), actuator_types=tuple(types[1].values()),
    )
    sas.done()
    top.done()
    kg.validate(robot)
    _check_sequence_reach(robot)
    refuse_oversized_sequences(robot)
    return robot


def _check_sequence_reach(robot: RobotConfig) -> None:
    """A sequence runs all its steps between two resets; refuse one whose learned moves could
    carry the robot beyond what the pose packet holds (docs/world.md). A learned linear move
    ends within d/2 of its target d, so it travels at most 1.5 d; a turn is taken as in place."""
    by_name = {s.name: s for s in robot.skills}
    arena = max(robot.world.arena_width_mm, robot.world.arena_height_mm)
    for i, s in enumerate(robot.skills):
        if s.kind != "sequence":
            continue
        step_mm = sum(1.5 * by_name[n].distance / Q16_ONE for n in s.steps if by_name[n].kind == "move_linear")
        reach = arena + s.repeat * step_mm
        if reach >= POSE_LIMIT_MM:
            raise ConfigError(f"skills[{i}].repeat", s.repeat,
                              f"{s.repeat} rounds of {', '.join(s.steps)} can carry the robot {reach:.0f} mm, "
                              f"beyond the pose packet's {POSE_LIMIT_MM} mm")


def load_robot(path: str | Path | None = None) -> RobotConfig:
    """The robot config at ``path``; None is the built-in millirobot."""
    data = read_toml(path, "config")
    if not data:  # an empty or comments-only file, /dev/null
        raise ConfigError("--config", str(path), f"holds no robot: a robot config needs {_REQUIRED_TEXT}")
    return parse_robot(data)
