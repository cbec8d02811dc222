"""The SRAM image is the whole agent: a fresh agent built from a saved image continues exactly.

The acceptance of a complete image: save it at a hypothesis-drawn step k of a
run, build a new agent from that image alone (and the config), replay the
run's recorded packets from k on, and get the same decisions and the same
images, step for step, as the original. For SA, Q and random, under both
memory policies.
"""

from __future__ import annotations

import dataclasses
import functools

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from emulator.world import World
from tinydsm.agent import IMAGE_MAGIC, Agent
from tinydsm.config import RobotConfig, load_robot
from tinydsm.errors import ImageError
from tinydsm.memory.plan import MemoryConfig
from tinydsm.replay import digest, replay_step

STEPS = 160  # about 4.5 min of development: creation, learning, release and reacquisition
CASES = [(learner, policy) for learner in ("sa", "q", "random") for policy in ("compact", "paper")]


def robot(learner: str, policy: str) -> RobotConfig:
    r = load_robot().with_learner(learner)
    return dataclasses.replace(r, memory=MemoryConfig(policy=policy))


@functools.cache
def original(learner: str, policy: str) -> tuple[list[bytes], list, list]:
    """The run: images before each step, each step's packets, each step's digest."""
    r = robot(learner, policy)
    agent, world = Agent(r, seed=3), World(r.world, 3)
    images, packets, digests = [], [], []
    for _ in range(STEPS):
        images.append(bytes(agent.memory.sram))
        res = agent.step(world)
        world.reset_if_near_wall()  # as a development run does between interactions
        packets.append(res.poses)
        digests.append(digest(agent, res))
    return images, packets, digests


def test_the_runs_exercise_creation_release_and_reacquisition():
    for case in CASES:
        events = {e[0] for d in original(*case)[2] for e in d.events}
        assert {1, 2, 4} <= events, case  # discovered, learned, released
        if case[0] != "random":  # random search seldom regresses in so short a run
            assert 5 in events, case  # reacquired


@pytest.mark.parametrize("learner, policy", CASES)
@settings(max_examples=12)
@given(k=st.integers(0, STEPS - 1))
def test_an_agent_resumed_from_the_image_at_step_k_continues_identically(learner, policy, k):
    images, packets, digests = original(learner, policy)
    agent = Agent.from_image(robot(learner, policy), images[k])
    assert bytes(agent.memory.sram) == images[k]
    agent.memory.check_invariants()
    for t in range(k, STEPS):
        res, io = replay_step(agent, packets[t])
        assert io.exhausted, f"step {t} read fewer packets than the original"
        assert digest(agent, res) == digests[t], f"diverged at step {t} after resuming at {k}"
    agent.memory.check_invariants()


def test_an_image_of_another_size_is_refused():
    images, _, _ = original("sa", "compact")
    with pytest.raises(ImageError, match="image"):
        Agent.from_image(robot("sa", "compact"), images[5][:-8])
    with pytest.raises(ImageError, match="image"):
        Agent.from_image(robot("sa", "paper"), images[5])


def test_an_image_of_another_version_or_config_is_refused():
    images, _, _ = original("sa", "compact")
    img = bytearray(images[5])
    assert int.from_bytes(img[0:4], "little") == IMAGE_MAGIC
    img[4] ^= 1  # the version word
    with pytest.raises(ImageError, match="version"):
        Agent.from_image(robot("sa", "compact"), bytes(img))
    other = dataclasses.replace(robot("sa", "compact"), initial_action="random")  # same size
    with pytest.raises(ImageError, match="plan_hash"):
        Agent.from_image(other, images[5])


def test_the_image_is_position_independent_offsets_not_addresses():
    # every SkillHandle entry is an offset into the image itself (or the no-record marker)
    images, _, _ = original("q", "paper")
    agent = Agent.from_image(robot("q", "paper"), images[-1])
    for i in range(agent.kg.n):
        h = agent.table.sub("skill", i)
        for f in ("state", "fitness", "sched", "learner"):
            v = h.get(f)
            assert v == 0xFFFF_FFFF or 0 <= v < len(agent.memory.sram)
