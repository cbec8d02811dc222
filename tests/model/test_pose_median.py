"""``[sas] pose_samples``: a pose reading as the median of several camera packets at rest
(sas.pose_median, Agent._read_pose); off (1 packet, the paper's reading) by default."""

from __future__ import annotations

import copy
import dataclasses

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tinydsm.sim.world import World
from tinydsm.model.agent import EV_BAD_POSE, POSE_END, POSE_START, Agent, plan_hash
from tinydsm.config.robot import load_robot, parse_robot
from tinydsm.model.errors import ConfigError, shown
from tinydsm.model.fixed import DEG_180, Q16_ONE, q16_wrap_deg
from tinydsm.experiments.replay import replay_step
from tinydsm.model.sas import (
    POSE_SAMPLES,
    POSE_XY_MAX,
    PSI_MAX,
    PSI_MIN,
    PosePacket,
    pose_in_domain,
    pose_median,
)

from tests.config.test_config import BUILTIN

DEG = Q16_ONE


def packets(*rows: tuple[int, int, int]) -> list[PosePacket]:
    return [PosePacket(x, y, psi, seq) for seq, (x, y, psi) in enumerate(rows)]


def test_x_and_y_are_the_plain_median_and_seq_the_last_packets():
    p = pose_median(packets((5, -1, 0), (1, 7, 0), (3, 2, 0), (900, 4, 0), (-2, 3, 0)))
    assert (p.x, p.y, p.seq) == (3, 3, 4)


def test_psi_across_180_deg_is_the_heading_between_not_one_near_0():
    # 179, -179, 178, -178, 180 - 2^-16: the median heading is 179.99..., not about 0
    psis = [179 * DEG, -179 * DEG, 178 * DEG, -178 * DEG, PSI_MAX]
    p = pose_median(packets(*[(0, 0, a) for a in psis]))
    assert p.psi == PSI_MAX
    psis = [-179 * DEG, 179 * DEG, -178 * DEG, 178 * DEG, -177 * DEG]  # -182 ... -177 unwrapped
    assert pose_median(packets(*[(0, 0, a) for a in psis])).psi == -179 * DEG
    assert sorted(psis)[2] == -177 * DEG  # the plain median would have been wrong


def test_one_packet_is_that_packet():
    p = PosePacket(12, -34, PSI_MIN, 9)
    assert pose_median([p]) == p


def test_an_even_count_is_refused():
    with pytest.raises(ValueError):
        pose_median(packets((0, 0, 0), (1, 1, 1)))


XY = st.integers(-POSE_XY_MAX, POSE_XY_MAX)
PSI = st.integers(PSI_MIN, PSI_MAX)


@given(st.sampled_from(POSE_SAMPLES), st.data())
def test_the_median_is_in_the_domain_and_rotates_with_the_headings(k, data):
    """Each median is one of its inputs (psi up to the wrap), the result is a packet the reasoner
    may use, and turning every heading by the same angle turns the median heading by it."""
    rows = data.draw(st.lists(st.tuples(XY, XY, PSI), min_size=k, max_size=k))
    spread = data.draw(st.integers(0, 89 * DEG))  # headings within +-89 deg of the first
    first = rows[0][2]
    rows = [(x, y, q16_wrap_deg(first + (psi % (2 * spread + 1)) - spread) if i else psi)
            for i, (x, y, psi) in enumerate(rows)]
    m = pose_median(packets(*rows))
    assert pose_in_domain(m)
    assert m.x in [r[0] for r in rows] and m.y in [r[1] for r in rows] and m.psi in [r[2] for r in rows]
    turn = data.draw(PSI)
    turned = pose_median(packets(*[(x, y, q16_wrap_deg(psi + turn)) for x, y, psi in rows]))
    assert turned.psi == q16_wrap_deg(m.psi + turn)


# --- the config key -------------------------------------------------------------------------------


def robot_with(**sas) -> object:
    d = copy.deepcopy(BUILTIN)
    d["sas"].update(sas)
    return parse_robot(d)


def test_the_default_is_the_papers_single_reading():
    assert load_robot().pose_samples == 1
    assert robot_with(pose_samples=5).pose_samples == 5


@pytest.mark.parametrize("value", [0, 2, 4, 10, 11, -1, 1.5, "5", True])
def test_a_count_that_is_not_odd_from_1_to_9_is_refused_naming_its_key(value):
    with pytest.raises(ConfigError) as err:
        robot_with(pose_samples=value)
    assert err.value.key == "sas.pose_samples" and shown(value) in str(err.value)


def test_the_plan_hash_changes_with_the_count_and_not_for_the_default():
    base = load_robot()
    plan = list(Agent(base, 0).memory.requests)
    assert plan_hash(dataclasses.replace(base, pose_samples=1), plan) == plan_hash(base, plan)
    # every count its own hash: an image read on 3 packets never resumes under 1, 5, 7 or 9
    hashes = {plan_hash(dataclasses.replace(base, pose_samples=k), plan) for k in POSE_SAMPLES}
    assert len(hashes) == len(POSE_SAMPLES)


# --- the agent's readings -------------------------------------------------------------------------


def five() -> object:
    return dataclasses.replace(load_robot(), pose_samples=5)


def test_every_reading_takes_k_packets_and_keeps_their_median():
    robot = five()
    agent, world = Agent(robot, 3), World(robot.world, 3)
    res = agent.step(world)
    assert len(res.poses) == 10  # start and end of an atomic skill, five packets each
    assert [p.seq for p in res.poses] == list(range(10))  # consecutive packets, none skipped
    assert res.start == pose_median(res.poses[:5]) == agent._pose(POSE_START)
    assert res.end == pose_median(res.poses[5:]) == agent._pose(POSE_END)


def test_a_reading_with_one_bad_packet_is_refused_whole_and_counted_once():
    robot = five()
    agent, world = Agent(robot, 3), World(robot.world, 3)
    for _ in range(20):
        agent.step(world)
        world.reset_if_near_wall()
    image = bytes(agent.memory.sram)
    good = agent.step(world).poses
    end_row = Agent.from_image(robot, image)._pose(POSE_END)
    bad = list(good)
    bad[-2] = dataclasses.replace(bad[-2], psi=DEG_180)  # one of the end reading's five packets
    again = Agent.from_image(robot, image)
    res, _ = replay_step(again, bad)
    assert (EV_BAD_POSE, res.selected) in res.codes and not res.accepted
    assert again.state.get("bad_poses") == agent.state.get("bad_poses") + 1
    assert again.pose_buf.get("valid", POSE_END) == 0
    assert again._pose(POSE_END) == end_row  # the row keeps its last packet
