"""The world as the firmware's link sees it: a camera that sends pose frames, and a robot
moved by what the firmware's pins drive.

``SimCamera`` is the pose source of an emulated or a real board on the desk: it owns the
pymunk world (tinydsm/sim/world.py), applies the experiment's events and the wall resets between
steps, as a development run does, and knows when the robot rests so that a frame may go out.
It knows nothing of the transport: ``tinydsm hil`` feeds its frames into rp2040js's UART and
its motions from the pins measured there (``Driven``); ``tinydsm link --source sim
--emulator`` sends the same frames through a pseudo-terminal to the same emulated board
(board.py) and takes the same motions from the same pins, so the two runs read the same world
at the same emulated times.

Pacing, one rule for both: while the robot rests, a frame every ``1 / rate_hz``, none before
the previous frame's last byte is out (``due``, ``horizon``, ``on_air``).

Timing, in the link's clock (ns): a motion runs from its first motor edge; the world says how
long it took with the push and the settle (World.drive), and the next frame is not sent
before that, as ``tinydsm run``'s world is read only when the robot rests. The world's
``overhead_ms`` (radio, camera and host turnaround) is not added: the link emulates that
itself, so a step takes its motion, its settle and the link's own time.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from tinydsm.sim.defaults import DEFAULT_RATE_HZ
from tinydsm.sim.world import World
from tinydsm.config.experiment import ExperimentConfig
from tinydsm.config.pins import ADC_PINS
from tinydsm.model.params import RobotConfig
from tinydsm.protocol.frame import encode_frame
from tinydsm.protocol.log import LogLine
from tinydsm.model.kg import POSE_SENSOR
from tinydsm.model.sas import PosePacket, ScalarPacket

__all__ = ["Motion", "Driven", "SimCamera", "DEFAULT_RATE_HZ", "HUNG_NS"]

#: How long a firmware may stay silent before a run on the emulated clock (the HIL's, or the
#: link's on an emulated board) calls it hung (emulated ns): longer than a step's longest
#: motion and the link's timeout.
HUNG_NS = 30_000_000_000


@dataclass(frozen=True)
class Motion:
    """One action as the firmware drove it: per wheel the signed duty in [-1, 1] and the
    on-time in ms (a wheel with no motor at rest), and the tau the firmware waited out (its
    longest command's, an LED's included)."""

    start_ns: int
    duty: tuple[float, float]
    on_ms: tuple[float, float]
    wait_ms: float


@dataclass
class Driven:
    """One action from its ``act`` line until its motors are off, as the pins show it: the
    bridge's motor_on and motor_off events (bridge.mjs) by motor. ``motors``: the [sas]
    index of the bridge's motor 0, 1, ... (the act line has a command per [sas] actuator)."""

    act: LogLine
    t_ns: int  #: when the act line came
    motors: tuple[int, ...] = (0, 1)
    on: dict[int, dict] = field(default_factory=dict)
    off: dict[int, dict] = field(default_factory=dict)
    #: each LED's (level, top + 1) as its pin showed it when the action ended (Hil fills it)
    leds_end: dict[int, tuple[int, int]] = field(default_factory=dict)

    def expected(self) -> set[int]:
        """The motors the act line drives (a nonzero duty level)."""
        return {k for k, i in enumerate(self.motors) if self.act[f"duty{i}"] > 0}

    def record(self, ev: dict) -> None:
        """A motor_on or motor_off event of the bridge."""
        (self.on if ev["type"] == "motor_on" else self.off)[ev["motor"]] = ev

    @property
    def done(self) -> bool:
        """Every motor the act line drives has been switched off."""
        return set(self.off) >= self.expected()

    def motion(self) -> Motion:
        """What the pins drove: per motor the level over the period, negative with the
        direction pin high, for the time from its first rising to its last falling edge; from
        the first motor edge (the act line's time when no motor ran); the longest tau waited."""
        duty, on_ms = [0.0] * max(2, len(self.motors)), [0.0] * max(2, len(self.motors))
        for k, on in self.on.items():
            off = self.off.get(k)
            if off is None:
                continue
            duty[k] = (-1.0 if on["dir"] else 1.0) * on["level"] / (on["top"] + 1)
            on_ms[k] = off["on_ns"] / 1e6
        start = min([e["t_ns"] for e in self.on.values()], default=self.t_ns)
        wait = max((tau for _, tau, _ in self.act.commands), default=0)
        return Motion(start, (duty[0], duty[1]), (on_ms[0], on_ms[1]), wait)


class SimCamera:
    """The simulated robot and the camera above it, on the link's clock."""

    def __init__(self, robot: RobotConfig, experiment: ExperimentConfig, rate_hz: int = DEFAULT_RATE_HZ) -> None:
        self.world = World.for_robot(robot, experiment.seed)
        kinds = dict(robot.kg_sensors)
        #: the body has a pose sensor: without one the camera sends nothing (a lighting robot)
        self.poses = any(kinds.get(s) == POSE_SENSOR for s in robot.sas_sensors)
        #: ADC input (GPIO - 26) -> the [sas] index of the sensor on it
        self.adc_sensor = {gpio - ADC_PINS[0]: robot.sas_sensors.index(n) for n, gpio in getattr(robot.pins, "adcs", ())}
        #: each LED's (level, period) as its pin shows it (the bridge's "led" events), by LED
        self.leds_shown: dict[int, tuple[int, int]] = {k: (0, 0) for k in range(len(getattr(robot.pins, "leds", ())))}
        self.period_ns = 1_000_000_000 // rate_hz
        self.ready_ns = 0  #: no frame before this: the robot is moving or settling
        self.next_ns = 0  #: no frame before this: the camera's period
        self.on_air_ns = 0  #: no frame before this: the previous one's bytes are on the link
        self._pending = sorted(experiment.events, key=lambda e: e.at_ms)
        self.sent: dict[int, PosePacket] = {}  #: every packet sent, by seq

    def due(self, now_ns: int, moving: bool) -> bool:
        """Whether a frame goes out at ``now_ns``: the robot rests (no action is being driven
        and its push and settle are over), the period has passed and the link is free."""
        return self.poses and not moving and max(self.next_ns, self.ready_ns, self.on_air_ns) <= now_ns

    def horizon(self, now_ns: int) -> int:
        """When the next frame may go (after ``now_ns``), as far as the camera knows (never,
        HUNG_NS on, for a body without a pose sensor)."""
        if not self.poses:
            return now_ns + HUNG_NS
        return max(self.next_ns, self.ready_ns, self.on_air_ns, now_ns + 1)

    def frame(self, now_ns: int) -> tuple[PosePacket, bytes]:
        """A camera reading at ``now_ns`` (when ``due``), and its frame."""
        p = self.world.read_pose()
        self.sent[p.seq] = p
        self.next_ns = now_ns + self.period_ns
        return p, encode_frame(p.x, p.y, p.psi, p.seq)

    def on_air(self, free_ns: int) -> None:
        """The frame's bytes occupy the link until ``free_ns``: its last byte's time plus one."""
        self.on_air_ns = free_ns

    def led(self, ev: dict) -> None:
        """An "led" event of the bridge: the LED's pin shows a new level (its latch)."""
        self.leds_shown[ev["led"]] = (ev["level"], ev["top"] + 1)

    def adc(self, ev: dict) -> ScalarPacket:
        """An "adc" event of the bridge (a conversion started on its channel at its time): the
        brightness reading of the sensor on that channel then, on the link's clock, the LEDs
        lit as their pins show them (level / period). Raises KeyError for a channel no sensor
        is on."""
        sensor = self.adc_sensor[ev["channel"]]
        light = self.world.light
        assert light is not None  # built whenever there is a brightness sensor
        for k, (level, period) in self.leds_shown.items():
            light.latch(k, level / period if level and period else 0.0)
        return self.world.read_scalar(sensor, at_ms=ev["t_ns"] / 1e6)

    def move(self, motion: Motion) -> int:
        """Run a driven motion in the world; returns the ms it took (World.drive)."""
        took = self.world.drive(motion.duty, motion.on_ms, motion.wait_ms)
        # The world's overhead_ms stands for the radio, camera and host turnaround, which the
        # link here emulates itself (frames at the camera's rate, bytes at the baud): the next
        # frame waits for the motion, push and settle only.
        moving_ms = max(0.0, took - self.world.params.overhead_ms)
        self.ready_ns = max(self.ready_ns, motion.start_ns) + round(moving_ms * 1_000_000)
        return took

    def between_steps(self, now_ms: int) -> list[str]:
        """What a person does between interactions: the payload events now due, a robot near
        a wall carried back. Returns them as trace events (development.py's names)."""
        events = []
        while self._pending and self._pending[0].at_ms <= now_ms:
            ev = self._pending.pop(0)
            self.world.add_payload(ev.grams)
            events.append(f"payload:{ev.grams:g}g")
        if self.world.reset_if_near_wall():
            events.append("reset")
        return events
