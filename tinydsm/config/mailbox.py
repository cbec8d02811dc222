"""The bare target image's step mailbox, sized from a robot config (docs/target.md).

The image (tinydsm/codegen/templates/target/mailbox.cpp.j2) holds one step's packets and
actions in static arrays in its RAM: ``tdsm_poses``, ``tdsm_scalars`` and ``tdsm_actions``.
Their lengths are decided here once, for the generator, the host build's action buffer
(tinydsm/toolchain/native.py) and the config's refusal of a sequence whose mailbox could not
fit in the RP2040's RAM (``refuse_oversized_sequences``, called by config.robot).
"""

from __future__ import annotations

from tinydsm.model import assessment
from tinydsm.model.errors import ConfigError
from tinydsm.model.params import RobotConfig
from tinydsm.model.sas import COMMAND_BYTES, POSE_PACKET_BYTES, SCALAR_PACKET_BYTES

from . import rp2040

__all__ = ["TARGET_MAILBOX_POSES", "TARGET_MAILBOX_ACTIONS", "target_mailbox", "mailbox_scalars",
           "mailbox_bytes", "refuse_oversized_sequences"]

#: The mailbox's least lengths: the most packets one step reads (a sequence reads one after
#: each of its segments) and the most actions it executes; more for a robot whose step may
#: need more (target_mailbox: median readings, re-assessed candidates).
TARGET_MAILBOX_POSES = 64
TARGET_MAILBOX_ACTIONS = 32


def target_mailbox(robot: RobotConfig, lengths: dict[int, int] | None = None) -> tuple[int, int]:
    """(packets, actions) one step of ``robot`` may read and execute, at least the defaults.

    A sequence reads once at its start and once after each segment (or once at its end), an
    atomic or move skill once per execution, k + 1 readings when a candidate is re-assessed,
    and one reading and action more when a move skill's base is re-assessed after it
    (``recheck_base_after``); each reading is ``pose_samples`` packets. ``lengths`` takes
    sequence i as that many actions instead of its len(steps) x repeat (the refusal's bound).
    """
    k = robot.assessment.candidate_executions
    readings, actions = 2, 1
    for i, s in enumerate(robot.skills):
        if s.is_sequence:  # a template's or a written one
            n = (lengths or {}).get(i, len(s.steps) * s.repeat)
            readings, actions = max(readings, 1 + (n if s.monitor_steps else 1)), max(actions, n)
        elif s.learner != "none":
            base = int(assessment.counts_fails(robot.assessment, s))
            readings, actions = max(readings, 1 + k + base), max(actions, k + base)
    return max(TARGET_MAILBOX_POSES, readings * robot.pose_samples), max(TARGET_MAILBOX_ACTIONS, actions)


def mailbox_scalars(robot: RobotConfig, packets: int) -> int:
    """The scalar packets' array: as long as the pose packets' when a sensor is scalar, else one entry."""
    scalar = any((t := robot.sensor_type(s)) is not None and t.reasoner == "scalar" for s in robot.sas_sensors)
    return packets if scalar else 1


def mailbox_bytes(robot: RobotConfig, lengths: dict[int, int] | None = None) -> int:
    """The mailbox's arrays in bytes: packets, scalars and one command per [sas] actuator an action."""
    packets, actions = target_mailbox(robot, lengths)
    return (packets * POSE_PACKET_BYTES + mailbox_scalars(robot, packets) * SCALAR_PACKET_BYTES
            + max(len(robot.sas_actuators), 1) * actions * COMMAND_BYTES)


def _longest(robot: RobotConfig, i: int) -> int:
    """The most actions sequence i may take with the mailbox still within the RAM, the other
    sequences taken as none (the mailbox holds the largest step's, so they add nothing). Its
    bytes grow with the length, so a bisection finds it."""
    others = {j: 0 for j, s in enumerate(robot.skills) if s.is_sequence}
    lo, hi = 0, rp2040.RAM_BYTES  # an action costs at least one byte
    while lo < hi:
        mid = (lo + hi + 1) // 2
        lo, hi = (mid, hi) if mailbox_bytes(robot, others | {i: mid}) <= rp2040.RAM_BYTES else (lo, mid - 1)
    return lo


def refuse_oversized_sequences(robot: RobotConfig) -> None:
    """A sequence executes len(steps) x repeat actions in one step and the mailbox holds them all
    with the step's readings: refuse one whose mailbox alone is larger than the target's RAM
    (rp2040.RAM_BYTES), at its repeat (or its steps, when it does not repeat)."""
    if mailbox_bytes(robot) <= rp2040.RAM_BYTES:
        return
    for i, s in enumerate(robot.skills):
        if not s.is_sequence:
            continue
        n, bound = len(s.steps) * s.repeat, _longest(robot, i)
        if n > bound:
            key, value = (f"skills[{i}].repeat", s.repeat) if s.repeat > 1 else (f"skills[{i}].steps", len(s.steps))
            raise ConfigError(key, value, f"skill {s.name}: {len(s.steps):,} steps x {s.repeat} = {n:,} actions in "
                              f"one step; the target's step mailbox holds them and the step's readings in the "
                              f"RP2040's {rp2040.RAM_BYTES:,} B of RAM, which takes at most {bound:,}")
