"""tinydsm/toolchain/target_agent.py: the mailbox of the Cortex-M0+ image's step (the lockstep
through it is tests/toolchain/test_verify_target.py's)."""

from __future__ import annotations

import pytest

from tinydsm.config.robot import load_robot
from tinydsm.model.sas import PosePacket
from tinydsm.toolchain.target_agent import TargetAgent


def test_a_step_beyond_the_mailbox_names_both_of_its_sizes(target):
    """It named the poses' size for the two kinds of packet together."""
    agent = TargetAgent(load_robot(), 1, target=target)
    poses = [PosePacket(0, 0, 0, i) for i in range(agent.max_poses + 1)]
    with pytest.raises(ValueError, match=rf"^{agent.max_poses + 1} pose and 0 scalar packets: the target mailbox "
                                         rf"holds {agent.max_poses} and {agent.max_scalars}$"):
        agent.replay(poses)
