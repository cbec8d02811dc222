"""Sensor and Actuator Space (Sec. III-A-1, Sec. IV-A): SAS = (S, C).

The millirobot reads one pose sensor s_p(t) -> [x, y, psi] and drives two motors
c_m1(t, f, tau), c_m2(t, f, tau). What crosses between the world and the DSM is
integers only: a pose packet in, motor commands out.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["PosePacket", "MotorCommand", "Action", "FORCE_MAX", "TAU_MAX_MS"]

#: Full-scale motor force, Q16.16 (1.0 = full PWM duty).
FORCE_MAX = 1 << 16
#: Longest motor activation a command may ask for, in ms.
TAU_MAX_MS = 8000


@dataclass(frozen=True, slots=True)
class PosePacket:
    """One camera reading as the robot receives it (Q16.16 mm, mm, degrees)."""

    x: int  #: Q16.16 mm, arena frame
    y: int  #: Q16.16 mm, arena frame
    psi: int  #: Q16.16 degrees, wrapped to [-180, 180)
    seq: int  #: packet sequence number (uint32)


@dataclass(frozen=True, slots=True)
class MotorCommand:
    """c_m(t, f, tau): force f (Q16.16 in [-1, 1]) applied for tau milliseconds."""

    force: int  #: Q16.16, -FORCE_MAX..FORCE_MAX
    tau_ms: int  #: 0..TAU_MAX_MS

    def __post_init__(self) -> None:
        if not -FORCE_MAX <= self.force <= FORCE_MAX:
            raise ValueError(f"motor force {self.force} outside [-1, 1] in Q16.16")
        if not 0 <= self.tau_ms <= TAU_MAX_MS:
            raise ValueError(f"motor tau {self.tau_ms} ms outside [0, {TAU_MAX_MS}]")


#: One element of a skill's action sequence A: the commands for both motors,
#: started together at the same activation time t.
Action = tuple[MotorCommand, MotorCommand]
