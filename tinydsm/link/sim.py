"""The ``sim`` pose source: the project's pymunk world (tinydsm.sim.world), driven by the motor
commands the firmware reports in its act lines. Software in the loop: a board on the desk
develops a simulated robot. One world reading per frame sent, one world.execute per act
line, and the robot put back near a wall after each step, as ``tinydsm run`` does; the
session's clock is the world's, so ``--minutes`` are simulated minutes.
"""

from __future__ import annotations

from typing import Iterator

from tinydsm.model.params import RobotConfig
from tinydsm.model.sas import Action
from tinydsm.sim.world import World

from .sources import PoseSource, Reading

__all__ = ["SimSource"]


class SimSource(PoseSource):
    name = "sim"

    def __init__(self, robot: RobotConfig, seed: int) -> None:
        self.world = World.for_robot(robot, seed)

    def readings(self) -> Iterator[Reading]:
        while True:
            yield Reading(self.world.time_ms, self.world.read_pose())

    def execute(self, action: Action) -> None:
        self.world.execute(action)

    def waited(self, ms: int) -> None:
        """A link timeout: the firmware stood, motors off, so the world's clock (the session's)
        moves on by it; without this a firmware whose every step times out would never reach
        --minutes."""
        self.world.idle(ms)

    def end_step(self, now_ms: int) -> list[str]:
        return ["reset"] if self.world.reset_if_near_wall() else []

    def clock_ms(self) -> int:
        return self.world.time_ms

    def true_pose(self) -> list[float]:
        return list(self.world.true_pose())

    def payload_g(self) -> float:
        return self.world.payload_g
