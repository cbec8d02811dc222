"""Benchmark the world alone: simulated seconds per wall second over 500 interactions.

A development run is ~400-600 interactions in 15 simulated minutes, and world + agent
must finish in about 3 s of wall time. Run: python bench/bench_world.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from emulator import World, WorldParams  # noqa: E402
from tinydsm.sas import FORCE_MAX, MotorCommand  # noqa: E402

__all__ = ["main"]

N_INTERACTIONS = 500


def main() -> None:
    p = WorldParams()
    f1 = round((p.dead_zone + p.gain_right / p.gain_left * (1 - p.dead_zone)) * FORCE_MAX)
    straight = (MotorCommand(f1, 600), MotorCommand(FORCE_MAX, 600))
    turn = (MotorCommand(-f1, 640), MotorCommand(FORCE_MAX, 640))
    world = World(p, seed=1)
    t0 = time.perf_counter()
    for i in range(N_INTERACTIONS):
        world.read_pose()
        world.execute(straight if i % 3 else turn)  # two moves per turn
        world.read_pose()
        world.reset_if_near_wall()
    wall = time.perf_counter() - t0
    sim = world.time_ms / 1000.0
    print(f"{N_INTERACTIONS} interactions: {sim:.1f} simulated s in {wall:.3f} wall s "
          f"= {sim / wall:.0f} simulated s per wall s "
          f"({1000 * wall / N_INTERACTIONS:.2f} ms per interaction, "
          f"{1000 * wall / sim:.2f} ms per simulated s)")


if __name__ == "__main__":
    main()
