"""WorldParams: the physical constants of the simulated millirobot and its arena.

Units are mm, g, ms, mN (pymunk runs in mm, kg, s, so 1 kg*mm/s^2 = 1 mN). The defaults
look like the paper's robot (Sec. IV): 40 x 30 mm, 150 g, two driven wheels and two
passive ones, an 880 x 580 mm arena, a camera with ArUco markers and a Bluetooth link.
The ``light_*`` fields are the light model beside the body (tinydsm/sim/light.py): an LED, the
room's ambient light and a brightness sensor on the RP2040's 12-bit ADC, in ADC counts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from tinydsm.model.sas import TAU_MAX_MS

__all__ = ["WorldParams", "GRAVITY_MM_S2", "BOUNDS", "POSE_LIMIT_MM", "PRESETS", "DEFAULT_PRESET"]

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
    #: Rolling resistance of a payload's mass, as a multiple of the body's: a load that presses the
    #: wheels into the tyres or drags the passive wheels brakes more than its share (1: the same).
    payload_resistance: float = 1.0
    #: Cornering resistance of a payload's mass, as a multiple of the body's: a load presses the
    #: passive wheels down, and their cornering (yaw_damping) grows with the normal load on them
    #: (1: in proportion to the total mass; 0: a load does not change it). At most 1, so that the
    #: loaded body's damping stays as stable as the unloaded body's (max_stable_step_ms).
    payload_cornering: float = 0.0
    #: Speed-proportional rolling loss of a payload's mass, as a multiple of the motors' back-EMF
    #: damping per body mass: a soft floor's loss grows with the speed and the normal load, so a
    #: load slows the robot at every force, in proportion, without stopping it at low ones (the
    #: damping is (1 + payload_drag * payload / body) times the motor's; 0: a load adds none). At
    #: most 1, so that the loaded body's damping stays as stable as the unloaded body's.
    payload_drag: float = 0.0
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

    # The light model (tinydsm/sim/light.py, docs/world.md "Light"); it only runs for a robot whose
    # SAS has an LED or a brightness sensor. Light is in ADC counts at the sensor (0..4095).
    #: Counts a nominal LED at full duty adds at every brightness sensor.
    light_led_counts: float = 2400.0
    #: Duty at or below which a nominal LED stays dark (the driver's turn-on threshold).
    light_led_knee: float = 0.05
    #: Each LED's knee is light_led_knee + U(-spread, +spread), drawn from the seed: unit to unit.
    light_led_knee_spread: float = 0.03
    #: Exponent of the output past the knee, ((duty - knee) / (1 - knee)) ** gamma: below 1 the
    #: light grows sublinearly (LED droop, a photoresistor's response).
    light_led_gamma: float = 0.8
    #: Each LED's gain is 1 + U(-spread, +spread), drawn from the seed: unit to unit.
    light_led_gain_spread: float = 0.15
    #: Mean ambient light at the sensor, counts (the room, unshaded).
    light_ambient_counts: float = 400.0
    #: Largest excursion of the ambient light from its mean, counts (a slow, seeded drift).
    light_drift_counts: float = 150.0
    #: Period of the drift's slower component, s (the other's is the golden ratio times it).
    light_drift_period_s: float = 600.0
    #: Sensor noise, standard deviation, counts (Gaussian, before the ADC rounds and clips).
    light_sigma_counts: float = 3.0
    #: Share of the ambient light the robot's own body shades off a sensor that faces away
    #: from the light's source (0: no shading, the default).
    light_shade: float = 0.0
    #: Direction the ambient light comes from, arena frame, degrees (0 = from +x).
    light_source_deg: float = 0.0
    #: Direction the brightness sensor faces, relative to the heading, degrees (0 = forward).
    light_sensor_deg: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"world.{f.name} must be a number, got {value!r}")
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f"world.{f.name} must be finite, got {value!r}")
            lo, lo_open, hi = BOUNDS[f.name]  # compared exactly: a huge integer is refused, not overflowed
            if value < lo or (lo_open and value == lo) or value > hi:
                raise ValueError(f"world.{f.name} must be in {'(' if lo_open else '['}{lo:g}, {hi:g}], "
                                 f"got {_shown(value)}")
        _check(self, "dead_zone", self.dead_zone < 1, "in [0, 1)")
        half = min(self.arena_width_mm, self.arena_height_mm) / 2
        if self.wall_margin_mm >= half:
            if self.wall_margin_mm == _DEFAULTS["wall_margin_mm"]:  # the arena was changed: blame it
                side = min(("arena_width_mm", "arena_height_mm"), key=lambda n: getattr(self, n))
                _check(self, side, False, f"> {2 * self.wall_margin_mm:g} (twice wall_margin_mm)")
            _check(self, "wall_margin_mm", False, f"< {half:g} (half the arena)")
        for spread, base, what in (("light_led_knee_spread", "light_led_knee", "a knee below 0"),
                                   ("light_drift_counts", "light_ambient_counts", "a negative ambient light")):
            if getattr(self, spread) > getattr(self, base):  # blame the one the config changed
                if getattr(self, spread) == _DEFAULTS[spread]:
                    _check(self, base, False, f">= {spread} ({getattr(self, spread):g}), or it draws {what}")
                _check(self, spread, False, f"<= {base} ({getattr(self, base):g}), or it draws {what}")
        if self.stalls():
            # a robot that no command can move: name what the user changed, as the stable step does
            changed = [n for n in _TRACTION_KEYS if getattr(self, n) != _DEFAULTS[n]] or ["rolling_resistance"]
            name = changed[0]
            raise ValueError(f"world.{name} {self.stall_reason()}; change {name}, got {_shown(getattr(self, name))}")
        stable = self.max_stable_step_ms()
        if self.physics_step_ms > stable:
            # name what the user changed: a light body shortens the stable step, not the step itself
            changed = [n for n in _STABILITY_KEYS if getattr(self, n) != _DEFAULTS[n]]
            shortest = BOUNDS["physics_step_ms"][0]
            # a step the config set is to blame, unless no step it may set would be stable
            if (self.physics_step_ms != _DEFAULTS["physics_step_ms"] and stable >= shortest) or not changed:
                _check(self, "physics_step_ms", False, f"<= {stable:.3g} (explicit damping stability)")
            name = changed[0]
            fix = (f"change {name} or lower physics_step_ms" if stable >= shortest else
                   f"change {name}: physics_step_ms is at least {shortest:g} ms")
            raise ValueError(f"world.{name} makes the stable physics step {stable:.3g} ms, shorter than "
                             f"physics_step_ms ({self.physics_step_ms:g} ms); {fix}, got {_shown(getattr(self, name))}")

    def reach_mm(self) -> float:
        """The farthest from the arena's origin one interaction can carry the robot, mm.

        It starts inside the arena (reset_if_near_wall) and a wheel is never faster
        than gain * free_speed; it drives for at most TAU_MAX_MS plus the push, then
        coasts for at most max_settle_ms. Bounded by BOUNDS to below POSE_LIMIT_MM.
        """
        v = max(self.gain_left, self.gain_right) * self.free_speed_mm_s
        return (max(self.arena_width_mm, self.arena_height_mm)
                + v * (TAU_MAX_MS + self.push_max_ms + self.max_settle_ms) / 1000.0)

    def wheel_drive_mn(self) -> float:
        """The most force a wheel's motor pushes with, at stall and full duty (the stronger motor), mN."""
        return max(self.gain_left, self.gain_right) * self.stall_force_mn

    def wheel_rolling_mn(self, payload_g: float = 0.0) -> float:
        """The rolling resistance's Coulomb bound at each wheel, mN, with ``payload_g`` on board
        (World._set_mass: half of coeff * (body + payload_resistance * payload) * g)."""
        m_roll = (self.mass_g + self.payload_resistance * payload_g) / 1000.0  # kg
        return 0.5 * self.rolling_resistance * m_roll * GRAVITY_MM_S2

    def stalls(self, payload_g: float = 0.0) -> bool:
        """Whether no command can move the robot with ``payload_g`` on board: held at rest, each wheel's
        friction cancels its motor's force whenever that force is within the Coulomb bound, and at full
        duty the stronger motor is within it."""
        return self.wheel_drive_mn() <= self.wheel_rolling_mn(payload_g)

    def stall_reason(self, payload_g: float = 0.0) -> str:
        """What a refusal of a world (or a payload) that stalls() says."""
        load = f" with {payload_g:g} g on board" if payload_g else ""
        return (f"leaves the motors at full duty {self.wheel_drive_mn():.2f} mN a wheel at most, no more than "
                f"the rolling resistance's {self.wheel_rolling_mn(payload_g):.2f} mN{load}: no command could "
                f"move the robot")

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


def _shown(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _check(p: WorldParams, name: str, ok: bool, what: str) -> None:
    if not ok:
        raise ValueError(f"world.{name} must be {what}, got {_shown(getattr(p, name))}")


#: (lower bound, lower bound excluded, upper bound) of every field: what a millirobot on a
#: table can mean (docs/world.md). They keep every pose inside the pose packet, Q16.16 mm in
#: int32 (|x| < POSE_LIMIT_MM): arena + the reach of one interaction stays below it.
BOUNDS: dict[str, tuple[float, bool, float]] = {
    "body_length_mm": (0, True, 300), "body_width_mm": (0, True, 300), "mass_g": (1, False, 5000),
    "track_width_mm": (0, True, 300), "arena_width_mm": (0, True, 5000), "arena_height_mm": (0, True, 5000),
    "gain_left": (0, True, 2), "gain_right": (0, True, 2), "dead_zone": (0, False, 1),
    "free_speed_mm_s": (0, True, 500), "stall_force_mn": (0, True, 10_000),
    "rolling_resistance": (0, True, 1), "payload_resistance": (0, False, 10),
    "payload_cornering": (0, False, 1), "payload_drag": (0, False, 1), "lateral_friction": (0, True, 5), "yaw_damping": (0, False, 1e6),
    "push_max_ms": (0, False, 1000), "camera_sigma_mm": (0, False, 20), "camera_sigma_deg": (0, False, 20),
    "camera_step_mm": (0, True, 10), "camera_step_deg": (0, True, 10), "camera_latency_ms": (0, False, 1000),
    "rest_speed_mm_s": (0, True, 100), "max_settle_ms": (0, True, 10_000),
    # at least 1 ms per interaction: an interaction of zero forces and tau would not advance time
    "overhead_ms": (1, False, 60_000), "wall_margin_mm": (0, False, 5000),
    # below 0.1 ms a run of minutes takes hours of wall time
    "physics_step_ms": (0.1, False, 100),
    # the light model, in ADC counts (12 bits: 0..4095) at the sensor; the ADC clips what exceeds it
    "light_led_counts": (0, False, 10_000), "light_led_knee": (0, False, 0.5),
    "light_led_knee_spread": (0, False, 0.2), "light_led_gamma": (0.25, False, 4),
    "light_led_gain_spread": (0, False, 0.5), "light_ambient_counts": (0, False, 4095),
    "light_drift_counts": (0, False, 4095), "light_drift_period_s": (1, False, 86_400),
    "light_sigma_counts": (0, False, 500), "light_shade": (0, False, 1),
    "light_source_deg": (-180, False, 180), "light_sensor_deg": (-180, False, 180),
}
#: The pose packet's range: Q16.16 mm in an int32.
POSE_LIMIT_MM = 32767
#: The fields max_stable_step_ms depends on.
_STABILITY_KEYS = ("mass_g", "body_length_mm", "body_width_mm", "stall_force_mn", "free_speed_mm_s",
                   "track_width_mm", "yaw_damping")
#: The fields stalls() depends on without a payload.
_TRACTION_KEYS = ("rolling_resistance", "mass_g", "stall_force_mn", "gain_left", "gain_right")
_DEFAULTS = {f.name: f.default for f in fields(WorldParams)}


#: Named worlds, chosen by a config's ``[world] preset = NAME``: each is the table of fields it
#: sets on top of WorldParams' defaults, and a config's own [world] keys go on top of it.
#: "kind" is the default world itself (nothing set). "paper-robot" is the fit of
#: bench/calibrate_world.py to the paper's physical timeline (docs/world.md, "Presets", gives
#: every value and where it came from). Data only: no code path asks for a preset by name.
PRESETS: dict[str, dict[str, float]] = {
    "kind": {},
    "paper-robot": {"gain_right": 0.88, "push_max_ms": 20.0, "payload_cornering": 0.25, "overhead_ms": 1750.0},
}
#: The preset of a config that names none: today's world, so default runs are unchanged.
DEFAULT_PRESET = "kind"
