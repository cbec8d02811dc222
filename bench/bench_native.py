"""Speed of the C++ agent against the Python agent, step for step, on the same recorded packets.

    python bench/bench_native.py [--seeds 1,2,3] [--minutes 15] [--sweep]

Each seed's 15-minute run is recorded once in the world; then the Python agent
(tinydsm.experiments.replay.replay_step) and the C++ agent through cffi with the replay
dsm_io (one call a step, NativeAgent.replay) step through the same packets, and
their images are checked equal at the end. Floor 30x, aim >= 100x. ``--sweep``
also times ``tinydsm sweep`` with each agent (the world is most of a run's time).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

from tinydsm.sim.world import World
from tinydsm.model.agent import Agent
from tinydsm.config.robot import load_robot
from tinydsm.toolchain.native import NativeAgent
from tinydsm.experiments.replay import replay_step


def _recorded(robot, seed: int, minutes: float) -> list:
    agent, world = Agent(robot, seed), World(robot.world, seed)
    packets = []
    while world.time_ms < minutes * 60_000:
        packets.append(agent.step(world).poses)
        world.reset_if_near_wall()
    return packets


def _best(make, step, packets, repeats: int = 5) -> tuple[float, bytes]:
    """The fastest of ``repeats`` passes over the packets (the machine is shared), and the
    image the agent ends with."""
    times = []
    for _ in range(repeats):
        agent = make()
        t0 = time.perf_counter()
        for p in packets:
            step(agent, p)
        times.append(time.perf_counter() - t0)
    return min(times), bytes(agent.memory.sram)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--minutes", type=float, default=15.0)
    ap.add_argument("--sweep", action="store_true")
    args = ap.parse_args()
    robot = load_robot()
    NativeAgent(robot, 1)  # build (or find) the runtime before timing
    for seed in (int(s) for s in args.seeds.split(",")):
        packets = _recorded(robot, seed, args.minutes)
        t_py, image = _best(lambda: Agent(robot, seed), lambda a, p: replay_step(a, p), packets)
        # one cffi call a step: the packets in, the image updated
        t_c, image_c = _best(lambda: NativeAgent(robot, seed), lambda a, p: a.advance(p), packets)
        # and a StepResult decoded from the image, as a development run's trace needs
        t_r, image_r = _best(lambda: NativeAgent(robot, seed), lambda a, p: a.replay(p), packets)
        assert image == image_c == image_r, "the agents diverged"
        n = len(packets)
        print(f"seed {seed}: {n} steps; Python {1e6 * t_py / n:6.1f} us/step; C++ via cffi "
              f"{1e6 * t_c / n:5.1f} us/step = {t_py / t_c:5.1f}x; with the StepResult "
              f"{1e6 * t_r / n:5.1f} us/step = {t_py / t_r:4.1f}x")
    if args.sweep:
        for agent in ("python", "native"):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "tinydsm", "sweep", "--agent", agent, "--out",
                            f"/tmp/tinydsm-bench-sweep-{agent}"], check=True, capture_output=True)
            print(f"tinydsm sweep --agent {agent}: {time.perf_counter() - t0:6.1f} s")


if __name__ == "__main__":
    main()
