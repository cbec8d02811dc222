"""The parameters the model consumes: the robot, its skills, IM and learners, as frozen dataclasses.

``tinydsm.config.robot`` makes them from a robot TOML (validating every key); the model only reads
them. The decision path's numbers are Q16.16 integers, converted once by the config, so the
model and the generated firmware share the same integers. ``ImParams``, ``SaParams`` and
``QParams`` are mirrored field for field by ``csrc/src/params.hpp``; the rest reaches the
firmware through the generated sources (tinydsm.codegen).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from .assessment import AssessmentConfig
from .errors import ConfigError
from .fixed import Q16_MIN, Q16_ONE, q16_from_float
from .memory.requests import MemoryConfig
from .program import SkillProgram
from .sas_types import ActuatorType, SensorType, builtin_types
from .templates import expand

__all__ = [
    "ImParams", "SkillSpec", "SaParams", "QParams", "LearnerParams", "RobotConfig",
    "SKILL_KINDS", "WRITTEN", "LEARNER_KINDS", "PROGRESS_POST", "MotorPins", "PinMap",
    "PersistConfig", "FLASH_BYTES", "FLASH_SECTOR", "ERASE_CYCLES", "WEAR_GOAL_YEARS",
    "DESIGN_SNAPSHOTS_PER_HOUR", "PERSIST_SECTORS", "PERSIST_MAX_SECTORS", "FirmwareConfig",
]

#: The paper's skill kinds, templates of the skill language (templates.py), with the learned
#: parameters' count; a skill written in the language itself has kind WRITTEN.
SKILL_KINDS = {"atomic_linear": 2, "atomic_angular": 2, "move_linear": 1, "move_angular": 1, "sequence": 0}
WRITTEN = "written"
LEARNER_KINDS = ("sa", "q", "random")
#: Post-threshold progress (motivation.progress; docs/paper-notes.md): (1 - f) * p_post, Appendix A's
#: 1 - f * p_post as printed, or 1 - (f - f_thr) * p_post.
PROGRESS_POST = ("complement", "literal", "slope")


@dataclass(frozen=True, kw_only=True)
class ImParams:
    """Intrinsic motivation (Appendix A, Table im-param), all Q16.16."""

    N_init: int  #: novelty of a newly discovered skill
    N_limit: int  #: novelty ceiling
    beta: int  #: novelty decay when executed
    gamma: int  #: novelty growth otherwise
    p_scale: int  #: progress slope below the threshold
    p_offset: int  #: progress offset below the threshold
    p_post: int  #: the post-threshold parameter of Table im_configs (default p_offset)
    f_threshold: int  #: default fitness threshold of every skill
    progress_post: str  #: "complement", "literal" or "slope"
    #: lower bound of the post-threshold progress; Q16_MIN (the default) means none, as in the paper
    progress_min: int = Q16_MIN


@dataclass(frozen=True, kw_only=True)
class SkillSpec:
    """One skill of the KG (Sec. IV-C). Lengths in mm, angles in degrees, Q16.16."""

    name: str
    kind: str  #: one of SKILL_KINDS (a template), or WRITTEN (``program`` given)
    requires: tuple[str, ...] = ()  #: prerequisite skills (KG edges to skills)
    sensors: tuple[str, ...] = ()  #: KG edges to sensors
    actuators: tuple[str, ...] = ()  #: KG edges to actuators
    f_threshold: int  #: learned when fitness >= this (Q16.16)
    learner: str  #: "sa" | "q" | "random" | "none"
    tau_ms: int = 0  #: atomic kinds: the constant activation C_tau
    min_distance: int = 20 * Q16_ONE  #: atomic_linear: t0 = max(dx, this)
    psi_range: int = 10 * Q16_ONE  #: atomic_linear: r2
    min_angle: int = 20 * Q16_ONE  #: atomic_angular: t2 = max(dpsi, this)
    xy_range: int = 10 * Q16_ONE  #: atomic_angular: r0 = r1
    distance: int = 50 * Q16_ONE  #: move_linear: d_l
    angle: int = 90 * Q16_ONE  #: move_angular: d_a
    tau_min_ms: int = 0  #: move kinds: the learned tau's range
    tau_max_ms: int = 8000
    steps: tuple[str, ...] = ()  #: sequence: the skills executed in order
    repeat: int = 1  #: sequence: how often ``steps`` is repeated
    range_mm: int = 150 * Q16_ONE  #: sequence: r of |dx|, |dy|
    monitor_steps: bool = True  #: sequence: read the pose after each step and assess that step skill
    #: A and (t, r, o) in the skill language (program.py). A template kind's is its template's
    #: expansion from the fields above, always (so dataclasses.replace keeps it in step); it is
    #: left out of repr, which the plan hash reads, because the fields above determine it.
    program: SkillProgram = field(default=None, repr=False)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        if self.kind != WRITTEN:
            object.__setattr__(self, "program", expand(self))
        elif self.program is None:
            raise ValueError(f"skill {self.name}: a written skill needs its program")

    @property
    def base(self) -> str | None:
        """The skill whose learned parameters this one's A reuses (a move skill's first prerequisite)."""
        return self.program.base

    @property
    def is_sequence(self) -> bool:
        """A sequence (helper task): it commands nothing itself; its A is its steps' A in turn."""
        return not self.program.commands


@dataclass(frozen=True, kw_only=True)
class SaParams:
    """Simulated annealing (Sec. IV-E): T falls linearly from T_start to T_end by T_step."""

    T_start: int = Q16_ONE
    T_end: int = q16_from_float(1e-3)
    T_step: int = q16_from_float(3e-4)
    energy_scale: int = 100 * Q16_ONE  #: fitness -> energy; accept worse with exp(scale * df / T)
    step_gain: int = q16_from_float(0.25)  #: proposal half-width = span * gain * (1 - f) ...
    step_min: int = q16_from_float(0.004)  #: ... but at least span * this


@dataclass(frozen=True, kw_only=True)
class QParams:
    """Q-table over local moves (docs/paper-notes.md): single-step, epsilon-greedy."""

    alpha: int = q16_from_float(0.011)
    eps_start: int = Q16_ONE
    eps_end: int = q16_from_float(1e-3)
    eps_decay: int = q16_from_float(0.98)  #: epsilon *= this per update, down to eps_end
    step_gain: int = q16_from_float(0.25)
    step_min: int = q16_from_float(0.004)


@dataclass(frozen=True, kw_only=True)
class LearnerParams:
    kind: str = "sa"  #: the learner of every learnable skill whose own learner is "auto"
    sa: SaParams = field(default_factory=SaParams)
    q: QParams = field(default_factory=QParams)


@dataclass(frozen=True, kw_only=True)
class MotorPins:
    """One motor's H-bridge inputs: a PWM pin for the duty, a GPIO for the direction."""

    pwm: int  #: GPIO of the PWM output (every GPIO has a PWM channel: slice (pin >> 1) & 7)
    dir: int  #: GPIO driven high for a negative force


@dataclass(frozen=True, kw_only=True)
class PinMap:
    """The ``[pins]`` table: where the firmware's motors and pose link are wired (tinydsm generate).

    The defaults are the built-in millirobot's: the link on UART0 at GPIO 0/1 (the Pico's
    default stdio UART, so the boot line goes out on the link's TX), the SAS's motor k (its
    k-th actuator of type 'motor') on PWM GPIO 2 + 2k and direction GPIO 3 + 2k.
    """

    board: str = "pico"  #: PICO_BOARD of the generated project
    uart: int = 0  #: the pose link's UART instance, 0 or 1
    uart_tx: int = 0
    uart_rx: int = 1
    baud: int = 115_200
    #: (actuator, pins) of the [sas] actuators of type 'motor', in [sas] order
    motors: tuple[tuple[str, MotorPins], ...] = ()


#: RP2040 flash (W25Q16JV): 2 MiB, erased in 4 KiB sectors (docs/persistence.md).
FLASH_BYTES = 2 * 1024 * 1024
FLASH_SECTOR = 4096
#: W25Q16JV: erase cycles a sector endures; the store must last WEAR_GOAL_YEARS at one
#: development hour a day (docs/persistence.md).
ERASE_CYCLES = 100_000
WEAR_GOAL_YEARS = 10
#: The snapshot rate the default store is sized for: about twice the most a development hour of
#: the built-in robot makes (227, bench/bench_persist.py), for livelier robots and configs.
DESIGN_SNAPSHOTS_PER_HOUR = 400
#: The default store's sectors: the fewest that carry DESIGN_SNAPSHOTS_PER_HOUR for
#: WEAR_GOAL_YEARS when four snapshots share a sector (the built-in robot's 1 KiB slots):
#: 400 / (4 x sectors) erases of a sector an hour <= 100,000 / (10 x 365), so sectors >= 3.65.
PERSIST_SECTORS = 4
#: The most sectors a store may take: half the flash, the other half left to the firmware. Two
#: slots of the largest image the RP2040's 256 KiB main SRAM can hold need 130 (whole sectors each).
PERSIST_MAX_SECTORS = FLASH_BYTES // FLASH_SECTOR // 2


@dataclass(frozen=True, kw_only=True)
class PersistConfig:
    """The ``[persist]`` table: where the snapshot store lies in flash and how often it is written.

    The store is ``sectors`` 4 KiB sectors from flash offset ``offset`` (default: the last
    ``sectors`` sectors of the 2 MiB flash). A snapshot is written after a step that changed a
    skill's learned state, and after ``every_steps`` steps otherwise (tinydsm/model/persist.py).
    """

    offset: int = FLASH_BYTES - PERSIST_SECTORS * FLASH_SECTOR
    sectors: int = PERSIST_SECTORS
    every_steps: int = 20


@dataclass(frozen=True, kw_only=True)
class FirmwareConfig:
    """The ``[firmware]`` table: how the generated firmware logs, waits and drives (tinydsm generate)."""

    log: str = "usb"  #: FIRMWARE_LOGS: where the log lines go
    link_timeout_ms: int = 1_000  #: read_pose gives up after this long without a good frame
    watchdog_ms: int = 2_000  #: the hardware watchdog resets a loop that hangs this long
    pwm_hz: int = 20_000  #: the motors' PWM frequency, above hearing


@dataclass(frozen=True, kw_only=True)
class RobotConfig:
    name: str
    sas_sensors: tuple[str, ...]  #: sensors the body has
    sas_actuators: tuple[str, ...]  #: actuators the body has
    kg_sensors: tuple[tuple[str, str], ...]  #: (name, type) of every sensor entity
    kg_actuators: tuple[tuple[str, str], ...]  #: (name, type) of every actuator entity
    skills: tuple[SkillSpec, ...]
    im: ImParams
    learner: LearnerParams
    memory: MemoryConfig
    world: Any  #: tinydsm.config.world.WorldParams (the world is not part of the DSM)
    initial_action: str = "empty"  #: a new skill's A: "empty" (zero forces, shortest tau) or "random"
    pins: PinMap = field(default_factory=PinMap)  #: the firmware's wiring (tinydsm generate)
    firmware: FirmwareConfig = field(default_factory=FirmwareConfig)  #: its log, timeouts and PWM
    #: camera packets per pose reading, their median taken (1: the paper's single reading; docs/world.md)
    pose_samples: int = 1
    #: the flash snapshot store ([persist]; not part of the plan hash: it does not change the image)
    persist: PersistConfig = field(default_factory=PersistConfig)
    #: how assessments decide ([assessment]; the paper's method by default; tinydsm/model/assessment.py)
    assessment: AssessmentConfig = field(default_factory=AssessmentConfig)
    #: the sensor and actuator types (sas_types.py): the built-in ones and the config's [types]
    sensor_types: tuple[SensorType, ...] = field(default_factory=lambda: tuple(builtin_types()[0].values()))
    actuator_types: tuple[ActuatorType, ...] = field(default_factory=lambda: tuple(builtin_types()[1].values()))

    def sensor_type(self, sensor: str) -> SensorType | None:
        """The type of the KG sensor ``sensor`` (None: not a sensor of a declared type)."""
        name = dict(self.kg_sensors).get(sensor)
        return next((t for t in self.sensor_types if t.name == name), None)

    def actuator_type(self, actuator: str) -> ActuatorType | None:
        """The type of the KG actuator ``actuator`` (None: not an actuator of a declared type)."""
        name = dict(self.kg_actuators).get(actuator)
        return next((t for t in self.actuator_types if t.name == name), None)

    def actuator_indices(self, type_name: str) -> tuple[int, ...]:
        """The ``[sas] actuators`` indices of the body's actuators of type ``type_name``, in order."""
        kinds = dict(self.kg_actuators)
        return tuple(i for i, a in enumerate(self.sas_actuators) if kinds.get(a) == type_name)

    def sensor_index(self, spec: SkillSpec) -> int:
        """The ``[sas] sensors`` index of the one sensor the skill observes; -1 if the body lacks it
        (the skill is then never masterable, so never run)."""
        s = spec.sensors[0] if spec.sensors else None
        return self.sas_sensors.index(s) if s in self.sas_sensors else -1

    def command_targets(self, spec: SkillSpec) -> tuple[int, ...]:
        """The ``[sas] actuators`` index each of the skill's command rows drives; -1 for an
        actuator the body lacks (a skill with one is never masterable)."""
        return tuple(self.sas_actuators.index(a) if a in self.sas_actuators else -1
                     for a in spec.program.actuators)

    def skill(self, name: str) -> SkillSpec:
        for s in self.skills:
            if s.name == name:
                return s
        raise KeyError(name)

    def with_learner(self, kind: str) -> "RobotConfig":
        """The same robot with every learnable skill using ``kind``."""
        if kind not in LEARNER_KINDS:
            raise ConfigError("learner", kind, f"unknown learner; choose one of {', '.join(LEARNER_KINDS)}")
        skills = tuple(
            dataclasses.replace(s, learner=kind) if s.learner != "none" else s for s in self.skills
        )
        return dataclasses.replace(
            self, skills=skills, learner=dataclasses.replace(self.learner, kind=kind)
        )
