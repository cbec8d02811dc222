"""Robot and experiment configs: TOML validated into frozen dataclasses.

The robot's dataclasses are the model's (``tinydsm.model.params``); the experiment's
(``ExperimentConfig``, ``Event``) are defined here, as the model never reads them.

Numbers of the decision path are converted to Q16.16 here, once, so the model
and the generated firmware share the same integers. Every error names its key
(``skills[2].requires``) and the offending value.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, fields
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

from tinydsm.model import kg
from tinydsm.model.assessment import CANDIDATE_EXECUTIONS, MASTERY_WINDOW_MAX, AssessmentConfig
from tinydsm.model.errors import ConfigError
from tinydsm.model.fixed import Q16_MAX, Q16_MIN, Q16_ONE, q16_from_float, q16_to_float
from tinydsm.model.memory.requests import MemoryConfig
from tinydsm.model.params import (
    FLASH_BYTES,
    FLASH_SECTOR,
    LEARNER_KINDS,
    PERSIST_SECTORS,
    PROGRESS_POST,
    SKILL_KINDS,
    FirmwareConfig,
    ImParams,
    LearnerParams,
    MotorPins,
    PersistConfig,
    PinMap,
    QParams,
    RobotConfig,
    SaParams,
    SkillSpec,
)
from tinydsm.model.sas import POSE_SAMPLES
from tinydsm.model.sas_types import builtin_types, parse_types

from .files import MAX_DEPTH, check_depth, read_input, unparsable
from .naming import check_name
from .skill_spec import WRITTEN_KEYS, parse_written
from .world import POSE_LIMIT_MM, WorldParams  # the world is configured here, not modelled

__all__ = [
    "Event", "ExperimentConfig", "load_robot", "load_experiment", "parse_robot",
    "parse_experiment", "check_minutes", "MAX_MINUTES", "MAX_SKILLS",
    "MAX_PAYLOAD_G", "MAX_CONFIG_BYTES", "GPIO_COUNT", "UART_PINS", "MAX_MOTORS", "BAUDS",
    "FIRMWARE_LOGS", "FIRMWARE_RANGES", "HEALTH_SCOPES", "DEFAULT_HEALTH",
]

MAX_SKILLS = 0xFFFF  # skill indices are uint16 on the target (kg.MAX_SKILLS; 0xFFFF means none)
#: Cap of every IM magnitude (N_init, N_limit, p_scale, p_offset, p_post, progress_min): 10x the
#: paper's largest value (150), and small enough that n * p * d stays inside q48_mul's int64
#: domain for the largest KG (d < 16 for 65,535 skills; docs/fixed-point.md).
IM_MAX = 1_000.0
MAX_OBSERVATIONS = 16  # fitness.py's exact-clamp argument holds up to here
#: A robot config is a few KiB; the largest ``tinydsm scale`` writes (and refuses beyond) is this:
#: some 4,900 instances of ML, nearly twice the built-in robot's capacity (tinydsm/plan/scale.py).
MAX_CONFIG_BYTES = 1 << 20
_MAX_EXACT = 1 << 53  # integers beyond this have no exact double
_Q16_LO, _Q16_HI = q16_to_float(Q16_MIN), q16_to_float(Q16_MAX)
#: [memory] integer keys and their upper bounds: addresses and sizes are uint32 on the target.
MEMORY_INT_MAX = {"buddy_min_block": 1 << 31, "buddy_heap_bytes": 1 << 31, "alignment": 4096,
                  "sram_bytes": (1 << 32) - 1, "sdk_reserved_bytes": (1 << 32) - 1}
#: What a run can mean: at most a day of simulated time.
MAX_MINUTES = 24 * 60.0
#: A payload at most this heavy, g (the body itself is at most world.mass_g's bound).
MAX_PAYLOAD_G = 10_000.0
#: Which skills the health metrics of Appendix C range over (docs/paper-notes.md):
#: "kg": every skill of the KG from t0 (a skill not yet selected has R_k = t), and H
#: normalised by log K for all K skills of the KG, as the mean fitness is;
#: "pool": N_max over the current pool, R_k counted from a skill's discovery, and H over
#: the K skills discovered so far. The experiment config chooses; tinydsm.experiments.metrics computes.
HEALTH_SCOPES = ("kg", "pool")
DEFAULT_HEALTH = "kg"


#: GPIOs of the RP2040: GPIO0..GPIO29.
GPIO_COUNT = 30
#: The GPIOs whose function 2 is each UART's TX and RX (the RP2040 datasheet's GPIO function
#: table, section 2.19.2): the only pins a UART instance can drive. CTS/RTS are not used.
UART_PINS = {0: {"tx": (0, 12, 16, 28), "rx": (1, 13, 17, 29)},
             1: {"tx": (4, 8, 20, 24), "rx": (5, 9, 21, 25)}}
#: Motors the firmware drives: a dsm_io command has two (csrc/include/tinydsm.h, dsm_motor cmd[2]).
MAX_MOTORS = 2
BAUDS = (9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600)


#: Where the firmware's log lines go ([firmware] log): USB CDC stdio, the link UART's TX, nowhere.
FIRMWARE_LOGS = ("usb", "link", "none")
#: [firmware] integer keys and their ranges. The watchdog's upper bound is the RP2040's
#: (a 24-bit count of 0.5 us ticks, errata RP2040-E1); its lower one leaves room for a log
#: line blocked on USB (the SDK gives up after 500 ms). A PWM of 100 Hz..100 kHz is within
#: the slice's 8-bit divider and 16-bit period at any clk_sys from 12 MHz to 266 MHz.
FIRMWARE_RANGES = {"link_timeout_ms": (100, 60_000), "watchdog_ms": (1_000, 8_388), "pwm_hz": (100, 100_000)}


@dataclass(frozen=True, kw_only=True)
class Event:
    at_ms: int  #: simulated time of the event
    kind: str  #: "payload"
    grams: float = 0.0


@dataclass(frozen=True, kw_only=True)
class ExperimentConfig:
    minutes: float = 15.0
    seed: int = 1
    events: tuple[Event, ...] = ()
    health: str = DEFAULT_HEALTH  #: which skills the metrics of Appendix C range over (metrics.HEALTH_SCOPES)

    @property
    def duration_ms(self) -> int:
        return round(self.minutes * 60_000)


# --- reading helpers: each names the key it reads -------------------------------------------


def _range(lo: float | None, hi: float | None) -> str:
    if lo is None:
        return f"must be at most {hi:g}"
    if hi is None:
        return f"must be at least {lo:g}"
    return f"must be in [{lo:g}, {hi:g}]"


class _Table:
    """A TOML table read with key paths for errors, refusing unknown keys at the end."""

    def __init__(self, data: Any, path: str) -> None:
        if not isinstance(data, Mapping):
            raise ConfigError(path, data, "must be a table")
        self.data, self.path, self.used = data, path, set()

    def key(self, k: str) -> str:
        return f"{self.path}.{k}" if self.path else k

    def get(self, k: str, default: Any = ..., types: tuple[type, ...] = (object,)) -> Any:
        self.used.add(k)
        if k not in self.data:
            if default is ...:
                raise ConfigError(self.key(k), None, "is required")
            return default
        v = self.data[k]
        if isinstance(v, bool) and bool not in types or not isinstance(v, types):
            names = "/".join(t.__name__ for t in types)
            raise ConfigError(self.key(k), v, f"must be {names}")
        return v

    def number(self, k: str, default: Any = ..., *, positive: bool = False,
               lo: float | None = None, hi: float | None = None) -> float:
        """A finite int or float in the key's range. An integer too large for a double is
        compared exactly, so it is refused by its range, never by an OverflowError."""
        v = self.get(k, default, (int, float))
        if isinstance(v, float) and not math.isfinite(v):
            raise ConfigError(self.key(k), v, "must be finite")
        if positive and not v > 0:
            raise ConfigError(self.key(k), v, "must be positive" if hi is None else f"must be in (0, {hi:g}]")
        if lo is not None and v < lo or hi is not None and v > hi:
            raise ConfigError(self.key(k), v, _range(lo, hi))
        if isinstance(v, int) and abs(v) > _MAX_EXACT:  # no range given: still refuse what no double holds
            raise ConfigError(self.key(k), v, "is too large")
        return v

    def q16(self, k: str, default: Any = ..., **kw: Any) -> int:
        """A number stored as Q16.16; without its own bounds, the Q16.16 range bounds it."""
        kw.setdefault("lo", _Q16_LO)
        kw.setdefault("hi", _Q16_HI)
        v = self.number(k, default, **kw)
        q = q16_from_float(float(v))
        if kw.get("positive") and q <= 0:  # a positive value that rounds to 0 in Q16.16
            raise ConfigError(self.key(k), v, "must be at least 2^-17 (it rounds to 0 in Q16.16)")
        return q

    def integer(self, k: str, default: Any = ..., **kw: Any) -> int:
        v = self.number(k, default, **kw)
        if v != int(v):
            raise ConfigError(self.key(k), v, "must be a whole number")
        return int(v)

    def names(self, k: str, default: Any = ()) -> tuple[str, ...]:
        v = self.get(k, default if default is ... else list(default), (list,))
        for i, item in enumerate(v):
            if not isinstance(item, str) or not item:
                raise ConfigError(f"{self.key(k)}[{i}]", item, "must be a non-empty name")
        if len(set(v)) != len(v):
            raise ConfigError(self.key(k), v, "has duplicate names")
        return tuple(v)

    def table(self, k: str) -> "_Table":
        return _Table(self.get(k, {}, (dict,)), self.key(k))

    def done(self) -> None:
        extra = sorted(set(self.data) - self.used)
        if extra:
            raise ConfigError(self.key(extra[0]), self.data[extra[0]], "is not a known key")


def _threshold(t: _Table, k: str, default: Any) -> int:
    v = t.number(k, default)
    q = q16_from_float(float(v)) if 0 < v <= 1 else 0
    if q <= 0:  # also refuses a positive value that rounds to 0 in Q16.16
        raise ConfigError(t.key(k), v, "must be in (0, 1] (and at least 2^-17)")
    return q


def _parse_im(t: _Table) -> ImParams:
    post = t.get("progress_post", "complement", (str,))
    if post not in PROGRESS_POST:
        raise ConfigError(t.key("progress_post"), post, f"must be one of {', '.join(PROGRESS_POST)}")
    # Each cap keeps the motivation n * p * d inside q48_mul's int64 domain: n <= 10,000,
    # |p| <= p_scale + p_offset <= 20,000 and d <= log2(2 + 32) (at most MAX_SKILLS prerequisites,
    # each f <= 1) give |n * p| < 2^60 and |n * p * d| < 2^62 in Q16.16 (docs/fixed-point.md). p_offset had
    # no cap; 10,000 is the one of the other IM parameters (500 times the paper's 20).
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


def _parse_skill(t: _Table, im: ImParams, default_learner: str, ctx: dict[str, Any]) -> SkillSpec:
    name = check_name(t.key("name"), t.get("name", ..., (str,)))
    if "kind" not in t.data and "fitness" not in t.data:
        raise ConfigError(t.key("kind"), None, f"is required: one of {', '.join(SKILL_KINDS)}, or the skill "
                                               f"written out in the skill language (a fitness table)")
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


def _parse_learner(t: _Table) -> LearnerParams:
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


def _parse_world(t: _Table, cls: type) -> Any:
    """The [world] table: its preset (docs/world.md, "Presets"), then its own keys on top."""
    from tinydsm.config.world import DEFAULT_PRESET, PRESETS

    name = t.get("preset", DEFAULT_PRESET, (str,))
    if name not in PRESETS:
        raise ConfigError(t.key("preset"), name, f"must be one of {', '.join(map(repr, PRESETS))}")
    own = _Table({k: v for k, v in t.data.items() if k != "preset"}, t.path)
    return _parse_dataclass(cls, own, "world", base=PRESETS[name])


def _parse_dataclass(cls: type, t: _Table, prefix: str, base: Mapping[str, Any] | None = None) -> Any:
    """Build a frozen dataclass from a table, over ``base``'s values; its __post_init__ validates."""
    known = {f.name for f in fields(cls)}
    for k, v in t.data.items():
        if k not in known:
            raise ConfigError(t.key(k), v, "is not a known key")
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


def _parse_memory(t: _Table) -> MemoryConfig:
    for k, hi in MEMORY_INT_MAX.items():  # the allocators' own checks see only machine-sized integers
        v = t.data.get(k)
        if isinstance(v, int) and not isinstance(v, bool) and v > hi:
            raise ConfigError(t.key(k), v, f"must be at most {hi} (sizes and addresses are uint32)")
    return _parse_dataclass(MemoryConfig, t, "memory")


def _parse_persist(t: _Table) -> PersistConfig:
    """The ``[persist]`` table: whole sectors inside the 2 MiB flash, at least two of them."""
    sectors = t.integer("sectors", PERSIST_SECTORS, lo=2, hi=64)
    offset = t.integer("offset", FLASH_BYTES - sectors * FLASH_SECTOR, lo=0, hi=FLASH_BYTES - FLASH_SECTOR)
    if offset % FLASH_SECTOR:
        raise ConfigError(t.key("offset"), offset, f"must be a multiple of {FLASH_SECTOR} (a flash sector)")
    if offset + sectors * FLASH_SECTOR > FLASH_BYTES:
        raise ConfigError(t.key("offset"), offset, f"{sectors} sectors from here end past the "
                                                  f"{FLASH_BYTES >> 20} MiB flash")
    every = t.integer("every_steps", 20, lo=1, hi=1_000_000)
    t.done()
    return PersistConfig(offset=offset, sectors=sectors, every_steps=every)


def _gpio(t: _Table, k: str, default: int) -> int:
    return t.integer(k, default, lo=0, hi=GPIO_COUNT - 1)


def _parse_pins(t: _Table, actuators: tuple[str, ...], motors: tuple[str, ...]) -> PinMap:
    """The ``[pins]`` table for a body with ``actuators``, of which ``motors`` have type
    'motor' (the only ones the firmware drives). O(actuators).

    A motor's entry is ``<actuator> = { pwm = P, dir = D }``; the first MAX_MOTORS motors
    default to PWM 2 + 2k and direction 3 + 2k, the others get no pins (generate refuses
    them). Raises ConfigError naming the key: a pin outside GPIO 0..29, a UART pin its
    instance cannot drive (UART_PINS), an unknown actuator or one that is no motor, a pin
    used twice.
    """
    defaults = PinMap()
    board = t.get("board", defaults.board, (str,))
    if not board or not all(c.isascii() and (c.isalnum() or c in "_-") for c in board):
        raise ConfigError(t.key("board"), board, "must be a Pico SDK board name (letters, digits, _ and -)")
    uart = t.integer("uart", defaults.uart, lo=0, hi=1)
    used: dict[int, str] = {}

    def claim(key: str, pin: int) -> int:
        if pin in used:
            raise ConfigError(key, pin, f"GPIO {pin} is already used by {used[pin]}")
        used[pin] = key
        return pin

    link = {}
    for side in ("tx", "rx"):
        key = f"uart_{side}"
        pin = _gpio(t, key, UART_PINS[uart][side][0])
        if pin not in UART_PINS[uart][side]:
            allowed = ", ".join(map(str, UART_PINS[uart][side]))
            raise ConfigError(t.key(key), pin, f"UART{uart} {side.upper()} is on GPIO {allowed} only")
        link[key] = claim(t.key(key), pin)
    baud = t.integer("baud", defaults.baud, lo=BAUDS[0], hi=BAUDS[-1])
    if baud not in BAUDS:
        raise ConfigError(t.key("baud"), baud, f"must be one of {', '.join(map(str, BAUDS))}")
    for k in t.data:
        if k in t.used or k in motors:
            continue
        if k in actuators:
            raise ConfigError(t.key(k), t.data[k], "is no actuator of type 'motor': the firmware "
                                                    "drives motors only")
        raise ConfigError(t.key(k), t.data[k], f"is not a key of [pins] or an actuator of [sas] "
                                                f"({', '.join(actuators) or 'none'})")
    wired = []
    for i, name in enumerate(motors):
        if name not in t.data and i >= MAX_MOTORS:
            continue
        m = t.table(name)
        pins = MotorPins(pwm=claim(m.key("pwm"), _gpio(m, "pwm", 2 + 2 * i)),
                         dir=claim(m.key("dir"), _gpio(m, "dir", 3 + 2 * i)))
        m.done()
        wired.append((name, pins))
    t.done()
    return PinMap(board=board, uart=uart, baud=baud, motors=tuple(wired), **link)


def _parse_firmware(t: _Table) -> FirmwareConfig:
    """The ``[firmware]`` table; every key optional. Raises ConfigError naming the key."""
    defaults = FirmwareConfig()
    log = t.get("log", defaults.log, (str,))
    if log not in FIRMWARE_LOGS:
        raise ConfigError(t.key("log"), log, f"must be one of {', '.join(map(repr, FIRMWARE_LOGS))}")
    ints = {k: t.integer(k, getattr(defaults, k), lo=lo, hi=hi) for k, (lo, hi) in FIRMWARE_RANGES.items()}
    t.done()
    return FirmwareConfig(log=log, **ints)


def _parse_assessment(t: _Table) -> AssessmentConfig:
    """The ``[assessment]`` table; every key optional. Raises ConfigError naming the key."""
    k = t.integer("candidate_executions", 1)
    if k not in CANDIDATE_EXECUTIONS:
        raise ConfigError(t.key("candidate_executions"), k, "must be an odd number from 1 to 9")
    n = t.integer("mastery_window", 1, lo=1, hi=MASTERY_WINDOW_MAX)
    m = t.integer("mastery_passes", 1, lo=1, hi=MASTERY_WINDOW_MAX)
    if m > n:
        raise ConfigError(t.key("mastery_passes"), m, f"must be at most mastery_window ({n})")
    t.done()
    return AssessmentConfig(candidate_executions=k, mastery_passes=m, mastery_window=n)


def parse_robot(data: Mapping[str, Any]) -> RobotConfig:
    """Validate a parsed robot TOML document into a RobotConfig (KG checks included)."""
    top = _Table(data, "")
    for k in _REQUIRED_TOP:
        if k not in top.data:
            raise ConfigError(k, None, f"is required: a robot config needs {_REQUIRED_TEXT}")
    name = check_name("name", top.get("name", ..., (str,)))
    sas, kgt = top.table("sas"), top.table("kg")
    for tab, keys in ((sas, ("sensors", "actuators")), (kgt, ("sensors", "actuators"))):
        for k in keys:
            if k not in tab.data:
                raise ConfigError(tab.key(k), None, "is required (it may be empty)")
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
        spec = _parse_skill(_Table(s, f"skills[{i}]"), im, learner.kind, ctx)
        ctx["earlier"][spec.name] = spec
        parsed.append(spec)
    skills = tuple(parsed)
    memory = _parse_memory(top.table("memory"))
    world = _parse_world(top.table("world"), WorldParams)
    robot = RobotConfig(
        name=name, sas_sensors=sas.names("sensors"), sas_actuators=sas.names("actuators"),
        kg_sensors=tuple(kg_sensors.data.items()), kg_actuators=tuple(kg_actuators.data.items()),
        skills=skills, im=im, learner=learner, memory=memory, world=world, initial_action=initial,
        pins=_parse_pins(top.table("pins"), sas.names("actuators"),
                         tuple(a for a in sas.names("actuators") if kg_actuators.data.get(a) == kg.MOTOR)),
        firmware=_parse_firmware(top.table("firmware")),
        pose_samples=pose_samples, persist=_parse_persist(top.table("persist")),
        assessment=_parse_assessment(top.table("assessment")),
    )
    sas.done()
    top.done()
    kg.validate(robot)
    _check_sequence_reach(robot)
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


#: One component of a dotted key (``a.b.c``), bare or quoted, with the spaces around it.
_KEY_PART = re.compile(r"\s*(?:[A-Za-z0-9_-]+|\"[^\"\n]*\"|'[^'\n]*')\s*")


def _check_dotted_keys(key: str, path: str, text: str, words: str) -> None:
    """Refuse a dotted key of more than MAX_DEPTH components before tomllib sees it: it
    nests that deep, and tomllib takes time quadratic in its length (a minute for 50,000).
    O(text): the runs of key-like pieces between dots are counted."""
    run = 0
    for piece in text.split("."):
        run = run + 1 if _KEY_PART.fullmatch(piece) else 0
        if run >= MAX_DEPTH:
            raise ConfigError(key, path, f"nests more than {MAX_DEPTH} levels deep (a dotted key); not {words}")


def _read_toml(path: str | Path | None, what: str) -> dict[str, Any]:
    """The TOML document at ``path`` (None: the built-in robot); a regular file of UTF-8
    text, at most MAX_CONFIG_BYTES and MAX_DEPTH levels deep (tinydsm.config.files), else a
    ConfigError naming ``--<what>``."""
    key, words = f"--{what}", {"config": "a robot config", "experiment": "an experiment config"}[what]
    if path is None:
        raw = resources.files("tinydsm").joinpath("configs/millirobot.toml").read_bytes()
    else:
        raw = read_input(key, path, MAX_CONFIG_BYTES, words, ConfigError)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(key, str(path), f"is not UTF-8 text (byte {raw[exc.start]:#04x} at offset "
                                          f"{exc.start}); TOML files are UTF-8") from None
    _check_dotted_keys(key, str(path), text, words)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(key, str(path), f"malformed TOML: {exc}") from None
    except (RecursionError, ValueError) as exc:
        raise unparsable(key, str(path), exc, words, ConfigError) from None
    check_depth(key, str(path), data, words, ConfigError)
    return data


def load_robot(path: str | Path | None = None) -> RobotConfig:
    """The robot config at ``path``; None is the built-in millirobot."""
    data = _read_toml(path, "config")
    if not data:  # an empty or comments-only file, /dev/null
        raise ConfigError("--config", str(path), f"holds no robot: a robot config needs {_REQUIRED_TEXT}")
    return parse_robot(data)


def check_minutes(key: str, minutes: float) -> None:
    """A run's length: finite, positive and at most MAX_MINUTES (a day of simulated time)."""
    if not math.isfinite(minutes):
        raise ConfigError(key, minutes, "must be finite")
    if not 0 < minutes <= MAX_MINUTES:
        raise ConfigError(key, minutes, f"must be in (0, {MAX_MINUTES:g}] simulated minutes (a day)")


def parse_experiment(data: Mapping[str, Any], *, minutes: float | None = None,
                     seed: int | None = None, health: str | None = None) -> ExperimentConfig:
    t = _Table(data, "")
    m_file, s_file = t.number("minutes", 15.0, positive=True, hi=MAX_MINUTES), t.get("seed", 1, (int,))
    m = m_file
    if minutes is not None:  # the command line overrides the file
        check_minutes("--minutes", minutes)
        m = minutes
    s = seed if seed is not None else s_file
    if not 0 <= s < 1 << 64:
        raise ConfigError("--seed" if seed is not None else "seed", s, "must be in [0, 2**64)")
    h_file = t.get("health", DEFAULT_HEALTH, (str,))
    h = health if health is not None else h_file
    for value in (h_file, h):  # the file's value is checked even when the command line overrides it
        if value not in HEALTH_SCOPES:
            raise ConfigError("health", value, f"must be one of {', '.join(HEALTH_SCOPES)}")
    events = []
    for i, raw in enumerate(t.get("events", [], (list,))):
        e = _Table(raw, f"events[{i}]")
        kind = e.get("kind", ..., (str,))
        if kind != "payload":
            raise ConfigError(e.key("kind"), kind, "must be 'payload'")
        at = e.number("at_min", ..., lo=0, hi=MAX_MINUTES)
        if at >= m:
            raise ConfigError(e.key("at_min"), at, f"is not before the end of the run ({m} min)")
        events.append(Event(at_ms=round(at * 60_000), kind=kind, grams=float(e.number("grams", ..., positive=True,
                                                                                   hi=MAX_PAYLOAD_G))))
        e.done()
    t.done()
    return ExperimentConfig(minutes=float(m), seed=s, events=tuple(sorted(events, key=lambda ev: ev.at_ms)),
                            health=h)


def load_experiment(path: str | Path | None = None, **overrides: Any) -> ExperimentConfig:
    return parse_experiment(_read_toml(path, "experiment") if path is not None else {}, **overrides)
