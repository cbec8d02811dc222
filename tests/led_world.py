"""A test double of the world for LED and brightness skills, beside the light model (sim/light.py,
the world runs and verify develop a lighting robot in: sim.world.World.for_robot).

Deterministic and simple on purpose: each LED of the SAS latches its duty (an LED's hold,
sas_types.ActuatorType) until its next command; brightness sensor i reads, in ADC counts,

    b = ambient + span * duty^2 + noise,   noise a draw in [-2, 2] counts (the seed's stream),

clamped to [0, 4095], with duty the latched duty of LED ``led_of[i]`` (the first LED by
default). b is monotone in duty. A robot with motors also gets the simulated body
(sim.world.World.for_robot) for its pose and motion; without, an action only takes its longest tau.
Not a model of light: enough to show the model and the C++ runtime decide the same on
scalar readings and latched commands.
"""

from __future__ import annotations

from tinydsm.model.fixed import Q16_ONE
from tinydsm.model.kg import MOTOR
from tinydsm.model.params import RobotConfig
from tinydsm.model.rng import STREAM_WORLD, Rng
from tinydsm.model.sas import Action, PosePacket, ScalarPacket

AMBIENT, SPAN, NOISE, ADC_MAX = 300, 3000, 2, 4095
OVERHEAD_MS = 50  #: the step's fixed overhead, as the world adds one


class LedWorld:
    def __init__(self, robot: RobotConfig, seed: int, *, ambient: int = AMBIENT, span: int = SPAN) -> None:
        self.leds = robot.actuator_indices("led")
        self.duty = {i: 0 for i in self.leds}
        self.ambient, self.span = ambient, span
        self._rng = Rng(seed ^ 0x5EED, STREAM_WORLD)
        self._seq = 0
        self._t = 0
        self.body = None
        if robot.actuator_indices(MOTOR):
            from tinydsm.sim.world import World

            self.body = World.for_robot(robot, seed)

    @property
    def time_ms(self) -> int:
        return self.body.time_ms + self._t if self.body is not None else self._t

    def brightness(self, sensor: int) -> int:
        """The noiseless reading of ``sensor``, in counts (for tests)."""
        d = self.duty[self.leds[0]] if self.leds else 0
        return self.ambient + self.span * d * d // (Q16_ONE * Q16_ONE)

    def read_scalar(self, sensor: int) -> ScalarPacket:
        b = self.brightness(sensor) + self._rng.below(2 * NOISE + 1) - NOISE
        seq, self._seq = self._seq, (self._seq + 1) & 0xFFFF_FFFF
        return ScalarPacket(max(0, min(ADC_MAX, b)) * Q16_ONE, seq)

    def read_pose(self) -> PosePacket:
        if self.body is None:
            raise RuntimeError("this robot has no pose sensor")
        return self.body.read_pose()

    def execute(self, action: Action) -> None:
        for i in self.leds:  # latched: the duty holds until the LED's next command
            self.duty[i] = action[i].value
        if self.body is not None:
            self.body.execute(action)
        else:
            self._t += max((c.tau_ms for c in action), default=0) + OVERHEAD_MS

    def reset_if_near_wall(self) -> bool:
        return self.body.reset_if_near_wall() if self.body is not None else False

    def add_payload(self, grams: float) -> None:
        if self.body is not None:
            self.body.add_payload(grams)


class FixedReading(LedWorld):
    """The LED double, every brightness packet replaced by ``value``."""

    def __init__(self, robot, seed: int, value: int) -> None:
        super().__init__(robot, seed)
        self.value = value

    def read_scalar(self, sensor: int) -> ScalarPacket:
        return ScalarPacket(self.value, super().read_scalar(sensor).seq)
