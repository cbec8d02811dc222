"""Sensor and Actuator Space (Sec. III-A-1, Sec. IV-A): SAS = (S, C).

The millirobot reads one pose sensor s_p(t) -> [x, y, psi] and drives two motors
c_m1(t, f, tau), c_m2(t, f, tau); a robot may also read scalar sensors (a brightness
sensor) and drive other actuators (an LED). What crosses between the world and the DSM
is integers only: pose and scalar packets in, one command per actuator out.
"""

from __future__ import annotations

from dataclasses import dataclass

from .fixed import DEG_180, q16_wrap_deg

__all__ = ["PosePacket", "ScalarPacket", "Command", "Action", "FORCE_MAX", "TAU_MAX_MS", "POSE_XY_MAX",
           "PSI_MIN", "PSI_MAX", "REST", "pose_in_domain", "POSE_SAMPLES", "pose_median", "POSE_PACKET_BYTES", "SCALAR_PACKET_BYTES",
           "COMMAND_BYTES"]

#: Full-scale motor force, Q16.16 (1.0 = full PWM duty).
FORCE_MAX = 1 << 16
#: Longest motor activation a command may ask for, in ms.
TAU_MAX_MS = 8000


#: Largest |x|, |y| of a pose packet: just under 8,192 mm in Q16.16 (2^29 - 1).
#: Two packets then differ by at most 2^30 - 2 per axis, so the reasoner's q16_sub
#: never saturates, the difference lies where q16_rotate_deg's error bound holds
#: (|x|, |y| < 2^30), and the rotated vector (|v| < 2^30.5) never saturates either:
#: the motion is the exact model result, in C as in Python. The arena is 880 x 580 mm.
POSE_XY_MAX = (1 << 29) - 1
#: Heading range of a pose packet, Q16.16 degrees: [-180, 180).
PSI_MIN = -DEG_180
PSI_MAX = DEG_180 - 1
_SEQ_MAX = 0xFFFF_FFFF
#: The bytes of a pose packet, a scalar packet and a command as the C API holds them (dsm_pose,
#: dsm_scalar, dsm_command: 32-bit words; tests/toolchain/test_structs.py checks them against
#: tinydsm.h): what a buffer of them costs on the target.
POSE_PACKET_BYTES, SCALAR_PACKET_BYTES, COMMAND_BYTES = 16, 8, 8


@dataclass(frozen=True, slots=True)
class PosePacket:
    """One camera reading as the robot receives it (Q16.16 mm, mm, degrees).

    The fields are the wire's int32 (x, y, psi) and uint32 (seq); nothing here
    checks them: ``pose_in_domain`` says whether the reasoner may use a packet.
    """

    x: int  #: Q16.16 mm, arena frame, |x| <= POSE_XY_MAX
    y: int  #: Q16.16 mm, arena frame, |y| <= POSE_XY_MAX
    psi: int  #: Q16.16 degrees, wrapped to [-180, 180)
    seq: int  #: packet sequence number (uint32)


def pose_in_domain(p: PosePacket) -> bool:
    """True when the reasoner may use ``p``: |x|, |y| <= POSE_XY_MAX, psi in [-180, 180), seq a uint32.

    Pure, O(1), never raises. The agent checks every packet it reads; a packet outside
    the domain (a corrupt or misconfigured sensor) must not reach the reasoner: the
    step makes no decision on it and reports it (docs/fixed-point.md, "Pose packets").
    """
    return (-POSE_XY_MAX <= p.x <= POSE_XY_MAX and -POSE_XY_MAX <= p.y <= POSE_XY_MAX
            and PSI_MIN <= p.psi <= PSI_MAX and 0 <= p.seq <= _SEQ_MAX)


#: Camera packets one pose reading may take (``[sas] pose_samples``): odd, so the median is
#: one of them, and at most 9, the C++ runtime's sort buffer (csrc/src/sas.hpp).
POSE_SAMPLES = (1, 3, 5, 7, 9)


def _median(values: list[int]) -> int:
    return sorted(values)[len(values) // 2]


def pose_median(packets: list[PosePacket]) -> PosePacket:
    """The component-wise median of an odd number of in-domain packets read at rest.

    x and y: the plain median. psi: the median of each packet's wrapped difference to the
    first packet, added back to it and wrapped, so readings on both sides of +-180 deg give
    the heading between them, not one near 0. seq: the last packet's. The result is in the
    pose domain when every packet is (each median is one of its inputs; q16_wrap_deg wraps).
    Integers only; O(k log k) for k packets. Raises ValueError for an even or empty list.
    """
    if len(packets) % 2 != 1:
        raise ValueError(f"a pose median needs an odd number of packets, got {len(packets)}")
    psi0 = packets[0].psi
    dpsi = _median([q16_wrap_deg(p.psi - psi0) for p in packets])
    return PosePacket(_median([p.x for p in packets]), _median([p.y for p in packets]),
                      q16_wrap_deg(psi0 + dpsi), packets[-1].seq)


@dataclass(frozen=True, slots=True)
class ScalarPacket:
    """One reading of a scalar sensor (``[sas] sensors`` index i, ``WorldIO.read_scalar``).

    ``value`` is the packet's one field in its format (brightness: Q16.16 ADC counts, domain
    [0, 4095]); nothing here checks it: the agent refuses a value outside its type's range.
    """

    value: int  #: int32, the field's format
    seq: int  #: packet sequence number (uint32)


_INT32_MIN, _INT32_MAX = -(1 << 31), (1 << 31) - 1


@dataclass(frozen=True, slots=True)
class Command:
    """One actuator's command: ``value`` in its type's command field (a motor's force f,
    Q16.16 in [-1, 1]; an LED's duty, Q16.16 in [0, 1]) for ``tau_ms`` milliseconds.

    A motor's is c_m(t, f, tau) of Sec. IV-A. How the actuator holds it (sas_types:
    ActuatorType.hold) is the world's and the firmware's business: a ``pulse`` (a motor)
    rests after tau, a ``latch`` (an LED) keeps the value until its next command.
    """

    value: int  #: int32, the command field's format
    tau_ms: int  #: 0..TAU_MAX_MS

    def __post_init__(self) -> None:
        if not _INT32_MIN <= self.value <= _INT32_MAX:
            raise ValueError(f"command value {self.value} outside int32")
        if not 0 <= self.tau_ms <= TAU_MAX_MS:
            raise ValueError(f"command tau {self.tau_ms} ms outside [0, {TAU_MAX_MS}]")


#: The command of an actuator a skill does not drive: value 0 (a motor rests, a latched
#: LED goes dark) for no time.
REST = Command(0, 0)

#: One element of a skill's action sequence A: one command for EVERY actuator of the SAS,
#: in ``[sas] actuators`` order, all started together at the same activation time t; the
#: action lasts its longest tau.
Action = tuple[Command, ...]
