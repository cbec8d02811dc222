"""WorldParams: the physical constants of the simulated millirobot and its arena.

Units are mm, g, ms, mN (pymunk runs in mm, kg, s, so 1 kg*mm/s^2 = 1 mN). The defaults
look like the paper's robot (Sec. IV): 40 x 30 mm, 150 g, two driven wheels and two
passive ones, an 880 x 580 mm arena, a camera with ArUco markers and a Bluetooth link.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

__all__ = ["WorldParams", "GRAVITY_MM_S2"]

#: Standard gravity in mm/s^2; friction forces are coefficient * mass * g.
GRAVITY_MM_S2 = 9810.0


@dataclass(frozen=True, kw_only=True)
class WorldParams:
    """Robot, motors, friction, camera and timing of the simulated world."""

    #: Body length along the heading, mm (sets the moment of inertia).
    body_length_mm: float = 40.0
    #: Body width across the heading, mm.
    body_width_mm: float = 30.0
    #: Robot mass without payload, g.
    mass_g: float = 150.0
    #: Track width: distance between the two driven wheels' contact points, mm.
    track_width_mm: float = 26.0
    #: Arena size along x, mm.
    arena_width_mm: float = 880.0
    #: Arena size along y, mm.
    arena_height_mm: float = 580.0
    #: Motor 1 (left wheel) gain; unequal gains make f1 == f2 curve.
    gain_left: float = 1.00
    #: Motor 2 (right wheel) gain: the weaker motor.
    gain_right: float = 0.92
    #: Duty fraction the gearbox swallows before the wheel turns (0..1).
    dead_zone: float = 0.12
    #: Wheel ground speed at which a full-duty motor's force drops to zero, mm/s.
    free_speed_mm_s: float = 130.0
    #: Force of one motor at its wheel's contact point at stall and full duty, mN.
    stall_force_mn: float = 195.0
    #: Rolling resistance coefficient: total Coulomb force = coeff * total mass * g.
    rolling_resistance: float = 0.0133
    #: Lateral (sideways) friction coefficient: slip force bound = coeff * mass * g.
    lateral_friction: float = 0.8
    #: Viscous yaw damping of the passive wheels' cornering, mN*mm per rad/s.
    yaw_damping: float = 1300.0
    #: Gearbox "push": each motor keeps driving U(0, push_max_ms) after its tau.
    push_max_ms: float = 15.0
    #: Camera position noise, standard deviation per axis, mm.
    camera_sigma_mm: float = 0.3
    #: Camera heading noise, standard deviation, degrees.
    camera_sigma_deg: float = 0.3
    #: Camera position quantisation step, mm.
    camera_step_mm: float = 0.1
    #: Camera heading quantisation step, degrees.
    camera_step_deg: float = 0.1
    #: Age of a camera frame when the robot reads it, ms (matters while moving).
    camera_latency_ms: float = 50.0
    #: Wheel and sideways speeds below this count as at rest, mm/s.
    rest_speed_mm_s: float = 0.1
    #: Longest time simulated after both motors stop, ms.
    max_settle_ms: float = 1000.0
    #: Radio, camera and host turnaround per interaction, ms (no physics runs).
    overhead_ms: float = 1000.0
    #: A robot closer than this to the arena border is put back in the middle, mm.
    wall_margin_mm: float = 60.0
    #: Physics step, ms; steps are split at motor switch-off times.
    physics_step_ms: float = 5.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"world.{f.name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"world.{f.name} must be finite, got {value!r}")
        positive = (
            "body_length_mm", "body_width_mm", "mass_g", "track_width_mm",
            "arena_width_mm", "arena_height_mm", "free_speed_mm_s", "stall_force_mn",
            "rolling_resistance", "lateral_friction", "camera_step_mm", "camera_step_deg",
            "rest_speed_mm_s", "max_settle_ms", "physics_step_ms",
        )
        for name in positive:
            _check(self, name, getattr(self, name) > 0, "> 0")
        for name in ("yaw_damping", "push_max_ms", "camera_sigma_mm", "camera_sigma_deg",
                     "camera_latency_ms", "overhead_ms", "wall_margin_mm"):
            _check(self, name, getattr(self, name) >= 0, ">= 0")
        for name in ("gain_left", "gain_right"):
            _check(self, name, 0 < getattr(self, name) <= 2, "in (0, 2]")
        _check(self, "dead_zone", 0 <= self.dead_zone < 1, "in [0, 1)")
        _check(self, "physics_step_ms", self.physics_step_ms <= self.max_stable_step_ms(),
               f"<= {self.max_stable_step_ms():.3g} (explicit damping stability)")
        half = min(self.arena_width_mm, self.arena_height_mm) / 2
        _check(self, "wall_margin_mm", self.wall_margin_mm < half, f"< {half:g} (half the arena)")

    def max_stable_step_ms(self) -> float:
        """Largest physics step for which the explicit velocity damping stays well-behaved.

        Motor back-EMF and yaw damping are integrated explicitly; a step below
        1/rate keeps each update a contraction without oscillation.
        """
        m = self.mass_g / 1000.0
        inertia = m * (self.body_length_mm**2 + self.body_width_mm**2) / 12.0
        c_wheel = self.stall_force_mn / self.free_speed_mm_s
        linear = 2.0 * c_wheel / m
        yaw = (2.0 * c_wheel * (self.track_width_mm / 2) ** 2 + self.yaw_damping) / inertia
        return 1000.0 / max(linear, yaw)


def _check(p: WorldParams, name: str, ok: bool, what: str) -> None:
    if not ok:
        raise ValueError(f"world.{name} must be {what}, got {getattr(p, name)!r}")
