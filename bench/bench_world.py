"""Benchmark the world alone: simulated seconds per CPU second over 500 interactions.

A development run is some 170-320 interactions of 330-460 actions in 15 simulated minutes. The world steps with
its compiled drive (tinydsm/sim/drive.c) where it builds, else with its Python loop; both are
measured, and they must reach the same poses bit for bit. CPU time (resource.getrusage),
as other loads on the machine inflate wall time. Run: python bench/bench_world.py
"""

from __future__ import annotations

import resource
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tinydsm.sim.world import World
from tinydsm.config.world import WorldParams  # noqa: E402
from tinydsm.sim.drive import load  # noqa: E402
from tinydsm.model.sas import FORCE_MAX, Command  # noqa: E402

__all__ = ["main"]

N_INTERACTIONS = 500


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def measure(compiled: bool) -> tuple[float, float, float, list]:
    """(simulated s, CPU s, wall s, poses) of N_INTERACTIONS typical interactions."""
    p = WorldParams()
    f1 = round((p.dead_zone + p.gain_right / p.gain_left * (1 - p.dead_zone)) * FORCE_MAX)
    straight = (Command(f1, 600), Command(FORCE_MAX, 600))
    turn = (Command(-f1, 640), Command(FORCE_MAX, 640))
    world = World(p, seed=1, compiled=compiled)
    poses = []
    c0, t0 = _cpu(), time.perf_counter()
    for i in range(N_INTERACTIONS):
        world.read_pose()
        world.execute(straight if i % 3 else turn)  # two moves per turn
        world.read_pose()
        world.reset_if_near_wall()
        poses.append(world.true_pose())
    return world.time_ms / 1000.0, _cpu() - c0, time.perf_counter() - t0, poses


def main() -> None:
    kinds = [False] + ([True] if load() is not None else [])
    results = {}
    for compiled in kinds:
        sim, cpu, wall, poses = results[compiled] = measure(compiled)
        name = "compiled drive" if compiled else "Python loop   "
        print(f"{name}: {N_INTERACTIONS} interactions, {sim:.1f} simulated s in {cpu:.3f} CPU-s "
              f"({wall:.3f} wall-s) = {sim / cpu:,.0f}x real time in CPU, {1000 * cpu / N_INTERACTIONS:.3f} ms "
              f"per interaction")
    if len(results) == 2:
        same = results[False][3] == results[True][3]
        print(f"same poses bit for bit: {same}; speed-up {results[False][1] / results[True][1]:.1f}x")
        if not same:
            raise SystemExit(1)
    else:
        print("no C compiler: the compiled drive was not built")


if __name__ == "__main__":
    main()
