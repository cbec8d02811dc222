"""World: a top-down pymunk simulation of the tinyDSM millirobot in its arena.

Conventions
-----------
* Arena frame: origin at a corner, x along the long side, y along the short side, mm.
* psi: heading in degrees, counter-clockwise positive (psi = atan2 of the heading), 0 = +x.
* Body frame: +x forward, +y to the robot's left. Motor 1 drives the left wheel at
  (0, +b/2), motor 2 the right wheel at (0, -b/2); the centre of mass is on that axle.
  Positive force drives a wheel forward, so f1 = f2 > 0 drives forward, f1 > 0 > f2 turns
  clockwise (psi decreases) and f1 < 0 < f2 turns counter-clockwise.

Model (forces are re-applied every step: pymunk clears them after each step)
* Motor i: F_i = F_stall * (g_i * u_i - v_i / v_free) while on, and -F_stall * v_i / v_free
  when off. u_i is the duty beyond the dead zone, rescaled to [0, 1]; v_i the wheel's
  ground speed. At full duty this is F_stall * g_i * u_i * (1 - v_i / v_free) for g_i = 1;
  keeping the back-EMF term apart makes a switched-off motor brake (the H-bridge shorts
  it) instead of coasting ~50 mm. Driving straight needs g_1 u_1 = g_2 u_2, which no mass
  term enters, so a payload changes the durations tau, not the f1/f2 ratio (Sec. V-B).
* Rolling resistance: Coulomb friction with stiction at each wheel, total c_rr * M * g,
  solved as a two-wheel box-constrained impulse (Gauss-Seidel) so the robot truly stops.
* Lateral friction, bounded by mu_lat * M * g, cancels sideways slip.
* Yaw damping (the passive wheels' cornering), applied as a force couple at the wheels. A
  payload scales it by (body + payload_cornering * payload) / body: the passive wheels'
  cornering grows with the normal load on them.
* Payload drag: a payload scales each wheel's speed-proportional damping (the back-EMF term) by
  (body + payload_drag * payload) / body: a soft floor's rolling loss grows with the normal load.
* Gearbox push: each driving motor stays on for an extra U(0, push_max) ms after its tau.
* Camera: true pose + Gaussian noise, quantised, as Q16.16 integers.

Timing: an interaction lasts until both motors (push included) are off and at least the
longer tau has passed, then until the robot rests (or max_settle_ms), then the radio and
host overhead, during which no physics runs; time_ms advances by the whole, ceiled to ms.
The robot therefore rests whenever it is read, unless a settle phase ran out.
Walls do not collide: the caller calls reset_if_near_wall() between interactions.

Light (tinydsm/sim/light.py), for a robot whose SAS has an LED or a brightness sensor: an
action's LED commands latch into the light model, its motor commands drive the body as above,
and an action lasts its longest tau, an LED's included. read_scalar(i) is brightness sensor
i's ADC reading at time_ms under the body's heading. A robot without either never builds the
light model, so its world is exactly the one above.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import pymunk

from tinydsm.config.world import GRAVITY_MM_S2, WorldParams
from tinydsm.model.errors import ConfigError
from tinydsm.model.fixed import Q16_ONE, q16_wrap_deg
from tinydsm.model.params import RobotConfig
from tinydsm.model.rng import STREAM_WORLD, Rng
from tinydsm.model.sas import FORCE_MAX, Action, PosePacket, ScalarPacket
from tinydsm.sim import drive
from tinydsm.sim.light import Light

__all__ = ["World", "SasLayout", "MOTOR", "LED", "POSE", "BRIGHTNESS"]

#: The actuator and sensor types the world simulates (tinydsm.model.sas_types' built-ins).
MOTOR, LED, POSE, BRIGHTNESS = "motor", "led", "pose", "brightness"


@dataclass(frozen=True)
class SasLayout:
    """The type of each actuator and sensor of the SAS, in ``[sas]`` order: what the world
    simulates for each command of an action and each ``read_scalar(i)``. The first motor drives
    the left wheel, the second the right; a wheel without a motor rests. The default is the
    millirobot's: two motors and a pose camera."""

    actuators: tuple[str, ...] = (MOTOR, MOTOR)
    sensors: tuple[str, ...] = (POSE,)

    @classmethod
    def of(cls, robot: RobotConfig) -> "SasLayout":
        """The layout of a robot config: its [sas] entities' types from [kg.sensors] / [kg.actuators]."""
        acts, sens = dict(robot.kg_actuators), dict(robot.kg_sensors)
        layout = (tuple(acts[a] for a in robot.sas_actuators), tuple(sens[s] for s in robot.sas_sensors))
        # refused here first, so that the line names the user's entity, not only its index
        _refuse_unsimulated(layout, (robot.sas_actuators, robot.sas_sensors))
        return cls(*layout)

    def __post_init__(self) -> None:
        _refuse_unsimulated((self.actuators, self.sensors), None)


def _refuse_unsimulated(layout: tuple[tuple[str, ...], tuple[str, ...]],
                        names: tuple[tuple[str, ...], tuple[str, ...]] | None) -> None:
    """A ConfigError for a body the world cannot simulate: a robot config's body is bad input
    (one line, exit 2). ``names`` are the [sas] entities of ``layout``'s types, when known."""
    for g, (group, known) in enumerate((("actuators", (MOTOR, LED)), ("sensors", (POSE, BRIGHTNESS)))):
        for i, t in enumerate(layout[g]):
            if t in known:
                continue
            simulates = f"(it simulates {', '.join(known)})"
            if names is None:
                raise ConfigError(f"sas.{group}[{i}]", None, f"the simulated world has no model of type {t!r} {simulates}")
            raise ConfigError(f"sas.{group}[{i}]", names[g][i], f"{group[:-1]} {names[g][i]} is of type {t!r} "
                              f"(kg.{group}), which the simulated world has no model of {simulates}")
    if layout[0].count(MOTOR) > 2:
        raise ConfigError("sas.actuators", None, f"the simulated body drives two wheels, so it takes at "
                          f"most 2 motors, got {layout[0].count(MOTOR)}")


_EPS_MS = 1e-9  # event times are compared in float ms


class World:
    """The simulated robot: an action's commands in (motors, LEDs), camera pose packets and
    brightness readings out."""

    def __init__(self, params: WorldParams, seed: int, *, compiled: bool | None = None,
                 layout: SasLayout | None = None) -> None:
        """``compiled``: step with the compiled drive (drive.c), or False for the Python loop;
        None takes the compiled one where it builds. Both give the same trajectory.
        ``layout``: the SAS's actuator and sensor types (default: the millirobot's)."""
        self.params = params
        self.layout = layout = layout or SasLayout()
        self._motors = tuple(i for i, t in enumerate(layout.actuators) if t == MOTOR)
        self._leds = tuple(i for i, t in enumerate(layout.actuators) if t == LED)
        #: sensor index -> its brightness sensor's seq (a packet count per sensor)
        self._scalar_seq = {i: 0 for i, t in enumerate(layout.sensors) if t == BRIGHTNESS}
        # built only for a robot with light, so a robot without it draws exactly as before
        self.light = Light(params, seed, len(self._leds)) if self._leds or self._scalar_seq else None
        self._rng = Rng(seed, STREAM_WORLD)
        self._space = pymunk.Space()  # no gravity: the arena is seen from above
        self._body = pymunk.Body(1.0, 1.0)
        self._body.position = (params.arena_width_mm / 2, params.arena_height_mm / 2)
        self._space.add(self._body)
        self._time_ms = 0
        self._payload_g = 0.0
        self._seq = 0
        self._moving = False  # True only if a settle phase ran out before rest
        self._bind_drive(compiled)

    def _bind_drive(self, compiled: bool | None) -> None:
        """Take the compiled drive (or, where it does not build or ``compiled`` is False, the
        Python loop) and point it at this world's pymunk space and body."""
        self._drive = drive.load() if compiled is not False else None
        if compiled and self._drive is None:
            raise RuntimeError("the compiled drive (tinydsm/sim/drive.c) could not be built")
        if self._drive is not None:
            ffi = self._drive.ffi
            self._cp = drive.chipmunk(self._drive)
            self._c_space = ffi.cast("void *", drive.address(self._space._space))
            self._c_body = ffi.cast("void *", drive.address(self._body._body))
            self._c_params = ffi.new("drive_params *")
            self._c_rest = ffi.new("int *")
        self._set_mass()

    # A pickle (or a copy) of the world holds its state, pymunk's body and space included, but not
    # the compiled drive's pointers into them: those are taken again from the restored body, so the
    # copy continues the trajectory the original would have, bit for bit (tests/sim/test_world.py).
    _DRIVE_STATE = ("_drive", "_cp", "_c_space", "_c_body", "_c_params", "_c_rest")

    def __getstate__(self) -> dict[str, Any]:
        state = {k: v for k, v in self.__dict__.items() if k not in self._DRIVE_STATE}
        state["_compiled"] = self._drive is not None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        state = dict(state)
        compiled = state.pop("_compiled")
        self.__dict__.update(state)
        self._bind_drive(None if compiled else False)

    @classmethod
    def for_robot(cls, robot: RobotConfig, seed: int, *, compiled: bool | None = None) -> "World":
        """The world of a robot config: its [world] parameters and its SAS's layout."""
        return cls(robot.world, seed, compiled=compiled, layout=SasLayout.of(robot))

    @property
    def time_ms(self) -> int:
        """Simulated time, integer ms."""
        return self._time_ms

    @property
    def payload_g(self) -> float:
        """Mass added on top of the robot, g."""
        return self._payload_g

    def add_payload(self, grams: float) -> None:
        """Add (or, negative, remove) payload spread over the body's footprint."""
        if not math.isfinite(grams) or self._payload_g + grams < 0:
            left = self._payload_g + grams
            raise ValueError(f"payload change {grams!r} g would leave {left!r} g")
        self._payload_g += grams
        self._set_mass()

    def _set_mass(self) -> None:
        p = self.params
        m = (p.mass_g + self._payload_g) / 1000.0  # kg; payload shares the body's footprint
        self._body.mass = m
        self._body.moment = m * (p.body_length_mm**2 + p.body_width_mm**2) / 12.0
        # the payload's share of the rolling resistance scaled by payload_resistance; at 1 (and
        # without payload) this is exactly the body's mass m, so the default world is unchanged
        self._mu_wheel = p.wheel_rolling_mn(self._payload_g)
        self._mu_lat = p.lateral_friction * m * GRAVITY_MM_S2
        # yaw torque -c*w applied as forces -+c*w/b, scaled by the passive wheels' normal load
        # (a factor of exactly 1.0 without payload or at payload_cornering 0: the world unchanged)
        corner = (p.mass_g + p.payload_cornering * self._payload_g) / p.mass_g
        self._couple = p.yaw_damping / p.track_width_mm * corner
        # back-EMF damping per wheel, plus the payload's speed-proportional rolling loss (a factor
        # of exactly 1.0 without payload or at payload_drag 0: the world unchanged)
        drag = (p.mass_g + p.payload_drag * self._payload_g) / p.mass_g
        self._c_motor = p.stall_force_mn / p.free_speed_mm_s * drag
        if self._drive is not None:  # the constants _advance computes, for the compiled loop
            c = self._c_params
            c.mass, c.moment = self._body.mass, self._body.moment
            c.c_motor = self._c_motor
            c.half_track = 0.5 * p.track_width_mm
            c.couple = self._couple
            c.mu_wheel, c.mu_lat = self._mu_wheel, self._mu_lat
            c.rest_speed, c.step_ms = p.rest_speed_mm_s, p.physics_step_ms

    def true_pose(self) -> tuple[float, float, float]:
        """Exact pose (x mm, y mm, psi deg in [-180, 180)), for plots and metrics."""
        x, y = self._body.position
        return x, y, _wrap_deg(math.degrees(self._body.angle))

    def read_pose(self) -> PosePacket:
        """One camera reading: noisy, quantised, encoded as Q16.16 integers."""
        p = self.params
        b = self._body
        x, y = b.position
        a = b.angle
        if self._moving:  # the frame is latency ms old: step back along the motion
            lag = p.camera_latency_ms / 1000.0
            vx, vy = b.velocity
            x, y, a = x - vx * lag, y - vy * lag, a - b.angular_velocity * lag
        x += p.camera_sigma_mm * self._rng.gauss()
        y += p.camera_sigma_mm * self._rng.gauss()
        psi = math.degrees(a) + p.camera_sigma_deg * self._rng.gauss()
        q_psi = q16_wrap_deg(_q16(psi, p.camera_step_deg))
        seq = self._seq
        self._seq = (seq + 1) & 0xFFFF_FFFF
        return PosePacket(_q16(x, p.camera_step_mm), _q16(y, p.camera_step_mm), q_psi, seq)

    def reset_if_near_wall(self) -> bool:
        """Carry the robot back to the arena centre, heading kept, if it nears a wall."""
        p = self.params
        x, y = self._body.position
        m = p.wall_margin_mm
        if m <= x <= p.arena_width_mm - m and m <= y <= p.arena_height_mm - m:
            return False
        self._body.position = (p.arena_width_mm / 2, p.arena_height_mm / 2)
        self._body.velocity = (0.0, 0.0)
        self._body.angular_velocity = 0.0
        self._moving = False
        return True

    def read_scalar(self, sensor: int, at_ms: float | None = None) -> ScalarPacket:
        """One reading of brightness sensor ``sensor`` (its [sas] sensors index): the ADC's
        counts as Q16.16 (counts << 16), noisy, at time_ms (or ``at_ms``: another clock's
        time, as ``tinydsm hil``'s emulated one) and the body's heading now.
        Takes no simulated time, as a camera reading takes none."""
        if sensor not in self._scalar_seq:
            raise ValueError(f"sensor {sensor} is not a brightness sensor of {self.layout.sensors}")
        assert self.light is not None  # built whenever there is a brightness sensor
        counts = self.light.read(self._time_ms if at_ms is None else at_ms, self._body.angle)
        seq = self._scalar_seq[sensor]
        self._scalar_seq[sensor] = (seq + 1) & 0xFFFF_FFFF
        return ScalarPacket(counts << 16, seq)

    def execute(self, action: Action) -> None:
        """Run an action, one command per actuator in [sas] order, from time_ms: the LEDs
        latch their duties, the motors drive, the robot settles, the overhead is added. The
        action lasts its longest tau (an LED's included)."""
        cmds = _commands(action)
        if len(cmds) != len(self.layout.actuators):
            raise ValueError(f"an action of {len(cmds)} commands for {len(self.layout.actuators)} actuators")
        for k, i in enumerate(self._leds):
            value = cmds[i][0]
            if not 0 <= value <= Q16_ONE:
                raise ValueError(f"LED duty {value} outside [0, 1] in Q16.16")
            assert self.light is not None  # built whenever there is an LED
            self.light.latch(k, value / Q16_ONE)
        wait = max((tau for _, tau in cmds), default=0)
        # the left and right wheel's commands; a wheel without a motor rests (0, 0)
        (f1, tau1), (f2, tau2) = ([cmds[i] for i in self._motors] + [(0, 0), (0, 0)])[:2]
        if not (-FORCE_MAX <= f1 <= FORCE_MAX and -FORCE_MAX <= f2 <= FORCE_MAX):
            raise ValueError(f"motor forces {f1}, {f2} outside [-1, 1] in Q16.16")
        self._interact(_duty(f1, self.params.dead_zone), _duty(f2, self.params.dead_zone), tau1, tau2, wait)

    def drive(self, duty: tuple[float, float], on_ms: tuple[float, float], wait_ms: float) -> int:
        """What a firmware drove, as measured at its pins (tinydsm hil): each motor's signed
        duty in [-1, 1] (its PWM level over the period, negative with the direction pin high)
        for ``on_ms``, the longest tau waited out (``wait_ms``). Runs it as ``execute`` runs a
        command, push, settle and overhead included; returns the ms that time_ms advanced."""
        p = self.params
        before = self._time_ms
        self._interact(_effective(duty[0], p.dead_zone), _effective(duty[1], p.dead_zone), on_ms[0], on_ms[1],
                       wait_ms)
        return self._time_ms - before

    def idle(self, ms: float) -> None:
        """``ms`` pass with both motors off and no command (a firmware waiting out its link
        timeout): a robot still coasting settles within them; no push is drawn and no
        overhead added, since no interaction took place."""
        if self._moving:
            rest, _ = self._advance(0.0, 0.0, 0.0, ms, stop_at_rest=True)
            if rest:  # as _run: snap the sub-threshold remainder to rest
                self._body.velocity = (0.0, 0.0)
                self._body.angular_velocity = 0.0
            self._moving = not rest
        self._time_ms += math.ceil(ms - _EPS_MS)

    def _interact(self, u1: float, u2: float, on1: float, on2: float, wait_ms: float) -> None:
        """Motors at effective duties u1, u2 (past the dead zone) for on1, on2 ms."""
        p = self.params
        k1, k2 = p.gain_left * u1, p.gain_right * u2
        push1 = self._rng.unit_float() * p.push_max_ms  # always two draws: stream stays aligned
        push2 = self._rng.unit_float() * p.push_max_ms
        off1 = on1 + push1 if k1 and on1 else 0.0
        off2 = on2 + push2 if k2 and on2 else 0.0
        # The host waits out tau even when a motor sits in its dead zone.
        drive_end = max(wait_ms, off1, off2)
        elapsed = self._run(k1, k2, off1, off2, drive_end)
        self._time_ms += math.ceil(elapsed + p.overhead_ms - _EPS_MS)

    def _run(self, k1: float, k2: float, off1: float, off2: float, drive_end: float) -> float:
        """Step through the motor segments and the settle phase; returns the elapsed ms."""
        p = self.params
        e1, e2 = p.stall_force_mn * k1, p.stall_force_mn * k2
        rest = not self._moving
        t = 0.0
        for t_end in sorted({off1, off2, drive_end} - {0.0}):
            on1, on2 = off1 >= t_end, off2 >= t_end
            if on1 or on2 or not rest:
                rest, t = self._advance(e1 if on1 else 0.0, e2 if on2 else 0.0, t, t_end,
                                        stop_at_rest=not (on1 or on2))
            t = t_end  # the host waits out tau even when the robot already rests
        if not rest:
            rest, t = self._advance(0.0, 0.0, t, drive_end + p.max_settle_ms, stop_at_rest=True)
        if rest:
            self._body.velocity = (0.0, 0.0)  # snap the sub-threshold remainder to rest
            self._body.angular_velocity = 0.0
        self._moving = not rest
        return t

    def _advance(self, e1: float, e2: float, t: float, t_end: float,
                 stop_at_rest: bool) -> tuple[bool, float]:
        """Step from t to t_end ms with motor drive forces e1, e2 (mN at stall).

        The last step is shortened to end exactly at t_end, so a motor switches off at
        its own time and the motion is smooth in tau. Returns (at rest, time reached).
        drive.c runs this same loop, expression for expression, where it is built.
        """
        if self._drive is not None:
            t = self._drive.lib.drive_advance(self._cp, self._c_space, self._c_body, self._c_params,
                                              e1, e2, t, t_end, stop_at_rest, self._c_rest)
            return bool(self._c_rest[0]), t
        p = self.params
        body, space = self._body, self._space
        m = body.mass
        inv_m, inv_i = 1.0 / m, 1.0 / body.moment
        c_motor = self._c_motor  # back-EMF damping per wheel (and the payload's drag)
        hb = 0.5 * p.track_width_mm
        couple = self._couple
        mu, mu_lat = self._mu_wheel, self._mu_lat
        rest_v = p.rest_speed_mm_s
        dt = p.physics_step_ms
        left, right = (0.0, hb), (0.0, -hb)
        apply, step = body.apply_force_at_local_point, space.step
        cos, sin = math.cos, math.sin
        rest = False
        while t < t_end - _EPS_MS:
            h_ms = t_end - t if t_end - t < dt else dt
            h = h_ms / 1000.0
            vx, vy = body.velocity
            w = body.angular_velocity
            a = body.angle
            c, s = cos(a), sin(a)
            v = vx * c + vy * s
            lat = vy * c - vx * s
            d = couple * w
            pl = e1 - c_motor * (v - w * hb) + d
            pr = e2 - c_motor * (v + w * hb) - d
            # Wheel speeds after the step without friction, then the friction impulses
            # that stop each wheel, clamped to the Coulomb bound (stiction when they fit):
            # two Gauss-Seidel sweeps, enough as the 2x2 problem is diagonally dominant.
            a0 = h * inv_m
            c0 = hb * hb * h * inv_i
            aa, bb = a0 + c0, a0 - c0
            vn = v + (pl + pr) * a0
            wn = w + hb * (pr - pl) * h * inv_i
            vl, vr = vn - wn * hb, vn + wn * hb
            fl = -vl / aa
            fl = mu if fl > mu else -mu if fl < -mu else fl
            fr = -(vr + bb * fl) / aa
            fr = mu if fr > mu else -mu if fr < -mu else fr
            fl = -(vl + bb * fr) / aa
            fl = mu if fl > mu else -mu if fl < -mu else fl
            fr = -(vr + bb * fl) / aa
            fr = mu if fr > mu else -mu if fr < -mu else fr
            flat = -lat * m / h
            flat = mu_lat if flat > mu_lat else -mu_lat if flat < -mu_lat else flat
            apply((pl + fl, 0.5 * flat), left)
            apply((pr + fr, 0.5 * flat), right)
            step(h)
            t += h_ms
            rest = (-rest_v < vl + aa * fl + bb * fr < rest_v
                    and -rest_v < vr + bb * fl + aa * fr < rest_v
                    and -rest_v < lat + flat * a0 < rest_v)
            if rest and stop_at_rest:
                break
        return rest, t


def _commands(action: Any) -> list[tuple[int, int]]:
    """(value, tau_ms) of each command of an action, in [sas] actuators order: a command's
    ``value`` (a motor's force, an LED's duty, Q16.16), or a motor command's ``force``."""
    return [(c.value if hasattr(c, "value") else c.force, c.tau_ms) for c in action]


def _duty(force_q16: int, dead_zone: float) -> float:
    """Signed effective duty in [-1, 1]: what is left beyond the dead zone, rescaled."""
    return _effective(force_q16 / FORCE_MAX, dead_zone)


def _effective(duty: float, dead_zone: float) -> float:
    """The signed effective duty of a signed PWM duty in [-1, 1] (see _duty)."""
    u = abs(duty)
    if u <= dead_zone:
        return 0.0
    eff = (u - dead_zone) / (1.0 - dead_zone)
    return eff if duty > 0 else -eff


def _q16(value: float, step: float) -> int:
    """Quantise to the camera step, then encode as Q16.16."""
    return round(math.floor(value / step + 0.5) * step * Q16_ONE)


def _wrap_deg(deg: float) -> float:
    return (deg + 180.0) % 360.0 - 180.0
