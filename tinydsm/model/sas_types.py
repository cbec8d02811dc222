"""Sensor and actuator types as data (Sec. III-A-1): what a skill can observe and command.

A **sensor type** declares its packet (fields, Q-format, domain), its source (the UART
pose link or an ADC pin) and its reasoner: what a skill observes between a start and an
end reading. ``motion`` is Eq. 2 on a pose packet (dx, dy, dpsi in the start frame,
reasoner.py); ``scalar`` is a one-field packet's end value and its change.

An **actuator type** declares its command fields, each with its format and range, and how
it holds a command (``hold``): a ``pulse`` drives at the value for tau_ms, then rests (the
motor's c_m(t, f, tau), Sec. IV-A); a ``latch`` sets the value, the step waits tau_ms, and
the actuator keeps the value until its next command (an LED: a PWM duty holds).

A command has two fields, the value and its duration ``tau_ms`` (sas.Command), in that
order: the value field first.

The built-in types are ``BUILTIN_TYPES``, written in the TOML form a robot config's
``[types]`` table uses for its own; ``parse_types`` reads both.
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass
from typing import Any, Mapping

from .errors import ConfigError, did_you_mean
from .fixed import DEG_180, Q16_MAX, Q16_MIN, Q16_ONE, q16_from_float
from .sas import TAU_MAX_MS

__all__ = ["Field", "SensorType", "ActuatorType", "BUILTIN_TYPES", "builtin_types", "parse_types",
           "REASONERS", "SOURCES", "FORMATS", "HOLDS", "MOTION_XY_MAX", "SCALAR_MAX"]

#: Where a sensor's readings come from: the UART pose link, or an ADC pin of the RP2040.
SOURCES = ("uart", "adc")
#: What a reasoner observes, by the packet fields it needs.
REASONERS = {"motion": ("x", "y", "psi"), "scalar": None}
#: How an actuator holds a command: drive for tau then rest, or keep the value until the next.
HOLDS = ("pulse", "latch")
#: The largest |value| of a scalar packet's range, Q16.16: a scalar reading shares the SAS's
#: reading buffer with the pose (agent.POSE_BUFFER, x), whose domain is the pose's.
SCALAR_MAX = (1 << 29) - 1
#: A field's format: Q16.16 in its unit, or a plain integer (a duration in ms).
FORMATS = ("q16", "int")
#: |dx|, |dy| of a motion between two in-domain packets: the rotated difference of two
#: packets, |v| <= sqrt(2) (2^30 - 2), plus q16_rotate_deg's error bound (3 ulp + |v| 2^-21).
MOTION_XY_MAX = 1_518_501_000

BUILTIN_TYPES = """
# The pose sensor: the camera's packet over the UART link; motion in the start frame (Eq. 2).
[sensors.pose]
source = "uart"
reasoner = "motion"
packet = { x = { format = "q16", range = [-8192.0, 8192.0] }, y = { format = "q16", range = [-8192.0, 8192.0] }, psi = { format = "q16", range = [-180.0, 180.0] } }

# A brightness sensor on an ADC pin: its reading in ADC counts (12 bits), the end value and the change.
[sensors.brightness]
source = "adc"
reasoner = "scalar"
packet = { b = { format = "q16", range = [0.0, 4095.0] } }

# A motor: force (full-scale duty, signed) applied for tau_ms, then rest.
[actuators.motor]
hold = "pulse"
command = { force = { format = "q16", range = [-1.0, 1.0] }, tau_ms = { format = "int", range = [0, 8000] } }

# An LED: PWM duty, set and held (the step waits tau_ms) until the LED's next command.
[actuators.led]
hold = "latch"
command = { duty = { format = "q16", range = [0.0, 1.0] }, tau_ms = { format = "int", range = [0, 8000] } }
"""


@dataclass(frozen=True)
class Field:
    """One packet or command field: its name, format and inclusive range (in its format)."""

    name: str
    format: str  #: one of FORMATS
    lo: int
    hi: int


@dataclass(frozen=True)
class SensorType:
    name: str
    source: str  #: one of SOURCES
    reasoner: str  #: one of REASONERS
    packet: tuple[Field, ...]

    def observation(self) -> tuple[Field, ...]:
        """The fields a skill's fitness may read, with the domain of each (Q16.16)."""
        if self.reasoner == "motion":
            return (Field("dx", "q16", -MOTION_XY_MAX, MOTION_XY_MAX),
                    Field("dy", "q16", -MOTION_XY_MAX, MOTION_XY_MAX),
                    Field("dpsi", "q16", -DEG_180, DEG_180 - 1))
        (f,) = self.packet
        return (f, Field("d" + f.name, "q16", f.lo - f.hi, f.hi - f.lo))


@dataclass(frozen=True)
class ActuatorType:
    name: str
    command: tuple[Field, ...]  #: the value field, then tau_ms
    hold: str = "pulse"  #: one of HOLDS

    def field(self, name: str) -> Field | None:
        return next((f for f in self.command if f.name == name), None)


#: A packet or command field's name: a name the fitness language reads (expr's names) and C++ can hold.
_FIELD_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,30}")
#: Names the fitness language keeps for itself: its functions and the targets t0, t1, ...
_RESERVED = re.compile(r"min|max|abs|t\d+")


def _keys(where: str, raw: Any, known: tuple[str, ...], required: tuple[str, ...], shape: str) -> None:
    """``raw`` is a table of the ``known`` keys with the ``required`` ones (``shape`` says what it
    should look like); an unknown key's error names the key it likely misspells."""
    if not isinstance(raw, Mapping):
        raise ConfigError(where, raw, f"must be a table {shape}")
    extra = sorted(set(raw) - set(known))
    if extra:
        raise ConfigError(f"{where}.{extra[0]}", raw[extra[0]],
                          "is not a known key" + did_you_mean(extra[0], set(known) - set(raw)))
    for k in required:
        if k not in raw:
            raise ConfigError(f"{where}.{k}", None, f"is required: the table is {shape}")


def _field(where: str, name: str, raw: Any) -> Field:
    _keys(where, raw, ("format", "range"), ("format", "range"), "{ format = \"q16\" | \"int\", range = [lo, hi] }")
    fmt, rng = raw["format"], raw["range"]
    if not isinstance(fmt, str) or fmt not in FORMATS:
        raise ConfigError(f"{where}.format", fmt, f"must be one of {', '.join(FORMATS)}")
    if (not isinstance(rng, list) or len(rng) != 2
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in rng)):
        raise ConfigError(f"{where}.range", rng, "must be [lo, hi], two numbers")
    if fmt == "q16":
        if not all(Q16_MIN / Q16_ONE <= v <= Q16_MAX / Q16_ONE for v in rng):
            raise ConfigError(f"{where}.range", rng, "must lie within Q16.16 [-32768, 32768)")
        lo, hi = (q16_from_float(float(v)) for v in rng)
    else:
        if not all(float(v).is_integer() and 0 <= v <= 1 << 30 for v in rng):
            raise ConfigError(f"{where}.range", rng, "must be whole numbers in [0, 2^30]")
        lo, hi = (int(v) for v in rng)
    if lo > hi:
        raise ConfigError(f"{where}.range", rng, "must have lo <= hi")
    return Field(name, fmt, lo, hi)


def _fields(where: str, raw: Any) -> tuple[Field, ...]:
    if not isinstance(raw, Mapping) or not raw:
        raise ConfigError(where, raw, "must be a table of at least one field")
    for k in raw:  # a field's name is a fitness term's name and is written into the generated C++
        if not _FIELD_NAME.fullmatch(k):
            raise ConfigError(where, k, "a field's name must be ASCII letters, digits and _, not starting "
                                        "with a digit, at most 31 characters")
    return tuple(_field(f"{where}.{k}", k, v) for k, v in raw.items())


def parse_types(data: Mapping[str, Any], prefix: str = "types",
                base: tuple[dict[str, SensorType], dict[str, ActuatorType]] | None = None
                ) -> tuple[dict[str, SensorType], dict[str, ActuatorType]]:
    """The sensor and actuator types of a ``[types]`` table, added to ``base`` (a name given
    again is refused). Raises ConfigError naming the key. O(fields)."""
    sensors, actuators = ({}, {}) if base is None else (dict(base[0]), dict(base[1]))
    for k in data:
        if k not in ("sensors", "actuators"):
            raise ConfigError(f"{prefix}.{k}", data[k], "is not a known key (sensors, actuators)"
                              + did_you_mean(k, ("sensors", "actuators")))
    for group in ("sensors", "actuators"):
        if not isinstance(data.get(group, {}), Mapping):
            raise ConfigError(f"{prefix}.{group}", data[group], "must be a table of types")
    for name, raw in dict(data.get("sensors", {})).items():
        where = f"{prefix}.sensors.{name}"
        if name in sensors:
            raise ConfigError(where, None, "is a sensor type already (a built-in one cannot be redefined)")
        _keys(where, raw, ("source", "reasoner", "packet"), (), "{ source, reasoner, packet }")
        if "source" not in raw:
            raise ConfigError(f"{where}.source", None, f"is required: a sensor has no reading without "
                                                      f"one ({', '.join(SOURCES)})")
        if not isinstance(raw["source"], str) or raw["source"] not in SOURCES:
            raise ConfigError(f"{where}.source", raw["source"], f"must be one of {', '.join(SOURCES)}")
        reasoner = raw.get("reasoner")
        if not isinstance(reasoner, str) or reasoner not in REASONERS:
            raise ConfigError(f"{where}.reasoner", reasoner, f"must be one of {', '.join(REASONERS)}")
        packet = _fields(f"{where}.packet", raw.get("packet"))
        need = REASONERS[reasoner]
        if need is not None and tuple(f.name for f in packet) != need:
            raise ConfigError(f"{where}.packet", list(raw["packet"]), f"a {reasoner} reasoner reads the fields "
                                                                      f"{', '.join(need)}")
        if need is None and (len(packet) != 1 or packet[0].format != "q16"):
            raise ConfigError(f"{where}.packet", list(raw["packet"]), "a scalar reasoner reads one q16 field")
        taken = [n for n in (packet[0].name, "d" + packet[0].name) if need is None and _RESERVED.fullmatch(n)]
        if taken:  # the observation is the field and its change, named by it
            raise ConfigError(f"{where}.packet", packet[0].name, f"the observation {taken[0]!r} would be a name "
                                                                "of the fitness language (min, max, abs, t0, t1, ...)")
        if need is None and not -SCALAR_MAX <= packet[0].lo <= packet[0].hi <= SCALAR_MAX:
            raise ConfigError(f"{where}.packet.{packet[0].name}.range", raw["packet"][packet[0].name]["range"],
                              "must lie within [-8192, 8192) (the SAS's reading buffer)")
        sensors[name] = SensorType(name, raw["source"], reasoner, packet)
    for name, raw in dict(data.get("actuators", {})).items():
        where = f"{prefix}.actuators.{name}"
        if name in actuators:
            raise ConfigError(where, None, "is an actuator type already (a built-in one cannot be redefined)")
        _keys(where, raw, ("command", "hold"), ("command",), "{ command, hold }")
        hold = raw.get("hold", "pulse")
        if not isinstance(hold, str) or hold not in HOLDS:
            raise ConfigError(f"{where}.hold", hold, f"must be one of {', '.join(HOLDS)}")
        command = _fields(f"{where}.command", raw["command"])
        if len(command) != 2 or command[1].name != "tau_ms" or command[1].format != "int":
            raise ConfigError(f"{where}.command", list(raw["command"]), "must be two fields: the value, then "
                                                                        "tau_ms (format int)")
        if command[1].hi > TAU_MAX_MS:
            raise ConfigError(f"{where}.command.tau_ms.range", raw["command"]["tau_ms"]["range"],
                              f"must lie within [0, {TAU_MAX_MS}] ms")
        actuators[name] = ActuatorType(name, command, hold)
    return sensors, actuators


_BUILTIN = parse_types(tomllib.loads(BUILTIN_TYPES), "builtin")


def builtin_types() -> tuple[dict[str, SensorType], dict[str, ActuatorType]]:
    """pose, brightness, motor and led (BUILTIN_TYPES), as fresh dicts."""
    return dict(_BUILTIN[0]), dict(_BUILTIN[1])
