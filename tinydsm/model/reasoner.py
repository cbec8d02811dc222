"""The reasoners (Sec. IV-B): what a skill observes between a start and an end reading.

``motion`` (a pose sensor): the kinematic reasoner of Eq. 2, below. ``scalar`` (a brightness
sensor, any one-field packet): the end value b and its change db = end - start
(``observe_scalar``); both readings lie in the packet's range [lo, hi], which the sensor
type bounds within +-2^29, so db is exact in int32.

Kinematic reasoner (Eq. 2, Sec. IV-B): the motion between two pose readings.

The paper writes dx = x_t - x_{t+1} in arena coordinates. Here the displacement
is end minus start, expressed in the start pose's frame (docs/paper-notes.md):
dx is forward along the start heading, dy to its left, and
dpsi = wrap(psi_end - psi_start) in [-180, 180). A skill's observation then
does not depend on where in the arena, or at which heading, it was executed.

Both packets must be in the pose domain (sas.pose_in_domain): there every step
is exact in int32/int64 C, since the differences cannot saturate and the
rotation of a difference cannot either (docs/fixed-point.md).
"""

from __future__ import annotations

from dataclasses import dataclass

from .fixed import q16_rotate_deg, q16_sub, q16_wrap_deg
from .sas import PosePacket, pose_in_domain

__all__ = ["Motion", "observe", "Scalar", "observe_scalar"]


@dataclass(frozen=True, slots=True)
class Motion:
    dx: int  #: Q16.16 mm, forward in the start frame
    dy: int  #: Q16.16 mm, left in the start frame
    dpsi: int  #: Q16.16 degrees, counter-clockwise, [-180, 180)


def observe(start: PosePacket, end: PosePacket) -> Motion:
    """The motion from ``start`` to ``end`` in the start frame. O(1) (24 CORDIC steps).

    A packet outside the pose domain raises ValueError: the agent checks each
    packet first (in C, dsm_observe refuses it with a code; -psi of INT32_MIN would overflow).
    """
    for which, p in (("start", start), ("end", end)):
        if not pose_in_domain(p):
            raise ValueError(f"{which} pose {p} is outside the pose domain")
    gx = q16_sub(end.x, start.x)
    gy = q16_sub(end.y, start.y)
    dx, dy = q16_rotate_deg(gx, gy, -start.psi)
    return Motion(dx, dy, q16_wrap_deg(end.psi - start.psi))


@dataclass(frozen=True, slots=True)
class Scalar:
    b: int  #: the end reading, in the packet field's format (brightness: Q16.16 ADC counts)
    db: int  #: end - start


def observe_scalar(start: int, end: int) -> Scalar:
    """The scalar reasoner: (b, db) of two in-range readings. O(1); exact (|db| <= 2^30)."""
    return Scalar(end, end - start)
