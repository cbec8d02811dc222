"""The world as the firmware's link sees it: a camera that sends pose frames, and a robot
moved by what the firmware's pins drive.

``SimCamera`` is the pose source of an emulated or a real board on the desk: it owns the
pymunk world (tinydsm/sim/world.py), applies the experiment's events and the wall resets between
steps, as a development run does, and knows when the robot rests so that a frame may go out.
It knows nothing of the transport: ``tinydsm hil`` feeds its frames into rp2040js's UART and
its motions from the pins measured there; a serial link can feed them to a board and take
the motions from the firmware's ``act`` lines.

Timing, in the link's clock (ns): a motion runs from its first motor edge; the world says how
long it took with the push and the settle (World.drive), and the next frame is not sent
before that, as ``tinydsm run``'s world is read only when the robot rests. The world's
``overhead_ms`` (radio, camera and host turnaround) is not added: the link emulates that
itself, so a step takes its motion, its settle and the link's own time.
"""

from __future__ import annotations

from dataclasses import dataclass

from tinydsm.config.robot import ExperimentConfig
from tinydsm.model.params import RobotConfig
from tinydsm.model.sas import PosePacket
from tinydsm.protocol.frame import encode_frame
from tinydsm.sim.world import World

__all__ = ["Motion", "SimCamera", "DEFAULT_RATE_HZ"]

#: Frames per second while the robot rests: a camera's rate, well under the link's capacity
#: (a 20-byte frame takes 1.7 ms at 115,200 baud).
DEFAULT_RATE_HZ = 100


@dataclass(frozen=True)
class Motion:
    """One action as the firmware drove it: per motor the signed duty in [-1, 1] and the
    on-time in ms, and the tau the firmware waited out (its longest)."""

    start_ns: int
    duty: tuple[float, float]
    on_ms: tuple[float, float]
    wait_ms: float


class SimCamera:
    """The simulated robot and the camera above it, on the link's clock."""

    def __init__(self, robot: RobotConfig, experiment: ExperimentConfig, rate_hz: int = DEFAULT_RATE_HZ) -> None:
        self.world = World(robot.world, experiment.seed)
        self.period_ns = 1_000_000_000 // rate_hz
        self.ready_ns = 0  #: no frame before this: the robot is moving or settling
        self._pending = sorted(experiment.events, key=lambda e: e.at_ms)
        self.sent: dict[int, PosePacket] = {}  #: every packet sent, by seq

    def frame(self) -> tuple[PosePacket, bytes]:
        """A camera reading now, and its frame."""
        p = self.world.read_pose()
        self.sent[p.seq] = p
        return p, encode_frame(p.x, p.y, p.psi, p.seq)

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
