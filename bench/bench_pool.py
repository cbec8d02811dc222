"""Cost of one Python agent step as the skill pool grows: n = 5, 100, 1000 skills.

    python bench/bench_pool.py [--steps 200] [--sizes 5,100,1000]

The robots are the millirobot with copies of ML (``tinydsm.plan.scale``); AML is
marked learned first, so every copy is in the pool. Each step is replayed on
packets recorded from the world once, so only the agent is timed. The target:
the cost per pool skill stays flat (no worse than linear in n).
"""

from __future__ import annotations

import argparse
import time

from tinydsm.sim.world import World
from tinydsm.model.agent import Agent
from tinydsm.config.robot import load_robot
from tinydsm.model.fixed import Q16_ONE
from tinydsm.experiments.replay import replay_step
from tinydsm.plan.scale import with_copies


def _developed(n: int, seed: int) -> Agent:
    robot = with_copies(load_robot(), "ML", n - 5)
    agent = Agent(robot, seed)
    agent.step(World(robot.world, seed))  # creates AML and AMA
    aml = agent.slots[agent.kg.names.index("AML")]
    assert aml is not None
    aml.state.set("params", Q16_ONE // 2, 0)
    aml.state.set("params", Q16_ONE // 2, 1)
    aml.state.set("fitness", Q16_ONE)  # learned: every ML copy joins the pool
    return agent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--sizes", default="5,100,1000")
    args = ap.parse_args()
    base = None
    for n in (int(s) for s in args.sizes.split(",")):
        # record the packets of a run in the world, then time the agent alone on them
        agent, world = _developed(n, 7), None
        world = World(agent.robot.world, 7)
        packets = []
        for _ in range(args.steps):
            packets.append(agent.step(world).poses)
            world.reset_if_near_wall()  # as a development run does between interactions
        agent = _developed(n, 7)
        t0 = time.perf_counter()
        pools = 0
        for p in packets:
            res, _ = replay_step(agent, p)
            pools += bin(res.pool).count("1")
        wall = time.perf_counter() - t0
        us = 1e6 * wall / args.steps
        per = us / (pools / args.steps)
        base = base or per
        print(f"n = {n:5d}: {us:9.0f} us a step, mean pool {pools / args.steps:7.1f}, "
              f"{per:6.1f} us per pool skill ({per / base:4.2f}x the smallest robot's)")


if __name__ == "__main__":
    main()
