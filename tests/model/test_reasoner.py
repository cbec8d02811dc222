"""Kinematic reasoner (Sec. IV-B): motion in the start pose's frame, heading change wrapped."""

from __future__ import annotations

import math

import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from tests.model.c_ints import CWidthError, c_observe, c_q16_sub
from tinydsm.model.fixed import DEG_180, Q16_MAX, Q16_MIN, Q16_ONE, q16_wrap_deg
from tinydsm.model.reasoner import Motion, observe
from tinydsm.model.sas import POSE_XY_MAX, PSI_MAX, PSI_MIN, PosePacket, pose_in_domain


def q(x: float) -> int:
    return round(x * Q16_ONE)


def pose(x: float, y: float, psi: float, seq: int = 0) -> PosePacket:
    return PosePacket(q(x), q(y), q(psi), seq)


def cordic_bound(gx: int, gy: int) -> float:
    """q16_rotate_deg's stated per-component error for the vector (gx, gy)."""
    return 3 + math.hypot(gx, gy) * 2.0 ** -21


def close(got: int, mm_expected: float, gx: int = 0, gy: int = 0) -> bool:
    return abs(got - mm_expected * Q16_ONE) <= cordic_bound(gx, gy)


# --- examples ---------------------------------------------------------------------------------


def test_forward_at_heading_90_is_positive_dx_and_no_dy():
    m = observe(pose(100, 100, 90), pose(100, 140, 90))
    assert close(m.dx, 40, 0, q(40))
    assert close(m.dy, 0, 0, q(40))
    assert m.dpsi == 0


def test_forward_at_heading_0_is_positive_dx():
    m = observe(pose(10, 20, 0), pose(60, 20, 0))
    assert m == Motion(q(50), 0, 0)  # no rotation needed: exact


def test_backward_gives_negative_dx():
    m = observe(pose(0, 0, -90), pose(0, 25, -90))  # facing -y, moving +y
    assert close(m.dx, -25, 0, q(25))
    assert close(m.dy, 0, 0, q(25))


def test_moving_to_the_left_of_the_heading_is_positive_dy():
    m = observe(pose(0, 0, 90), pose(-30, 0, 90))  # facing +y; left is -x
    assert close(m.dx, 0, q(30), 0)
    assert close(m.dy, 30, q(30), 0)


def test_diagonal_at_heading_45_is_all_forward():
    m = observe(pose(0, 0, 45), pose(30, 30, 45))
    assert close(m.dx, 30 * math.sqrt(2), q(30), q(30))
    assert close(m.dy, 0, q(30), q(30))


@pytest.mark.parametrize("psi0, psi1, dpsi", [
    (170, -170, 20),  # counter-clockwise across +180
    (-170, 170, -20),  # clockwise across -180
    (-179.5, 179.5, -1),
    (0, 90, 90),
    (90, 0, -90),
    (-90, 90, -180),  # a half turn lands on -180, never +180
    (90, -90, -180),
    (10, 10, 0),
])
def test_dpsi_wraps_across_plus_minus_180(psi0, psi1, dpsi):
    assert observe(pose(0, 0, psi0), pose(0, 0, psi1)).dpsi == q(dpsi)


def test_pure_rotation_has_no_displacement():
    m = observe(pose(200, 300, 30), pose(200, 300, 120))
    assert (m.dx, m.dy, m.dpsi) == (0, 0, q(90))


# --- properties -------------------------------------------------------------------------------

# the arena is 880 x 580 mm; +-4,000 mm, so that two of them summed stay in the pose domain
coords = st.integers(-4000 * Q16_ONE, 4000 * Q16_ONE)
headings = st.integers(-DEG_180, DEG_180 - 1)
poses = st.builds(PosePacket, coords, coords, headings, st.integers(0, (1 << 32) - 1))


@given(poses, poses)
@example(pose(0, 0, -180), pose(0, 0, 179.99))
@example(pose(0, 0, 179.99), pose(0, 0, -180))
def test_dpsi_is_in_half_open_range_and_congruent(a, b):
    m = observe(a, b)
    assert -DEG_180 <= m.dpsi < DEG_180
    assert (m.dpsi - (b.psi - a.psi)) % (360 * Q16_ONE) == 0


# --- the pose domain -----------------------------------------------------------------------------


@pytest.mark.parametrize("packet, ok", [
    (PosePacket(0, 0, 0, 0), True),
    (PosePacket(POSE_XY_MAX, -POSE_XY_MAX, PSI_MIN, (1 << 32) - 1), True),
    (PosePacket(-POSE_XY_MAX, POSE_XY_MAX, PSI_MAX, 0), True),
    (PosePacket(POSE_XY_MAX + 1, 0, 0, 0), False),
    (PosePacket(0, -POSE_XY_MAX - 1, 0, 0), False),
    (PosePacket(0, 0, PSI_MAX + 1, 0), False),  # +180 deg is written -180
    (PosePacket(0, 0, PSI_MIN - 1, 0), False),
    (PosePacket(0, 0, Q16_MIN, 0), False),
    (PosePacket(0, 0, 0, -1), False),
    (PosePacket(0, 0, 0, 1 << 32), False),
    (PosePacket(Q16_MAX, Q16_MIN, Q16_MAX, 0), False),
])
def test_pose_in_domain(packet, ok):
    assert pose_in_domain(packet) is ok


def test_pose_domain_bounds():
    assert POSE_XY_MAX == (1 << 29) - 1  # just under 8,192 mm
    assert (PSI_MIN, PSI_MAX) == (-DEG_180, DEG_180 - 1)


@given(st.integers(Q16_MIN, Q16_MAX), st.integers(Q16_MIN, Q16_MAX), st.integers(Q16_MIN, Q16_MAX),
       st.integers(-(1 << 33), 1 << 33))
def test_pose_in_domain_is_total_and_pure(x, y, psi, seq):
    p = PosePacket(x, y, psi, seq)
    assert pose_in_domain(p) == pose_in_domain(p) == (
        abs(x) <= POSE_XY_MAX and abs(y) <= POSE_XY_MAX and -DEG_180 <= psi < DEG_180 and 0 <= seq < 1 << 32)


@pytest.mark.parametrize("bad", [
    PosePacket(0, 0, Q16_MIN, 0),  # -psi does not fit int32
    PosePacket(POSE_XY_MAX + 1, 0, 0, 0),
    PosePacket(0, 0, DEG_180, 0),
])
def test_observe_refuses_a_packet_outside_the_domain(bad):
    with pytest.raises(ValueError, match="pose domain"):
        observe(bad, PosePacket(0, 0, 0, 0))
    with pytest.raises(ValueError, match="end pose"):
        observe(PosePacket(0, 0, 0, 0), bad)


def test_outside_the_domain_c_would_saturate_or_overflow():
    # why the bounds: two packets 2^31 apart saturate q16_sub, and -INT32_MIN overflows
    assert c_q16_sub(1 << 30, -(1 << 30)) == Q16_MAX
    with pytest.raises(CWidthError):
        c_observe(0, 0, Q16_MIN, 0, 0, 0)


def c_observe_of(a: PosePacket, b: PosePacket) -> Motion:
    return Motion(*c_observe(a.x, a.y, a.psi, b.x, b.y, b.psi))


edge_xy = st.sampled_from([POSE_XY_MAX, -POSE_XY_MAX, 0, 1, -1])
edge_psi = st.sampled_from([PSI_MIN, PSI_MAX, 0, q(90), q(-90), q(45), q(135), q(-135)])
domain_poses = st.builds(PosePacket, st.integers(-POSE_XY_MAX, POSE_XY_MAX) | edge_xy,
                         st.integers(-POSE_XY_MAX, POSE_XY_MAX) | edge_xy,
                         st.integers(PSI_MIN, PSI_MAX) | edge_psi, st.integers(0, (1 << 32) - 1))
FAR = PosePacket(POSE_XY_MAX, POSE_XY_MAX, PSI_MAX, 0)
NEAR = PosePacket(-POSE_XY_MAX, -POSE_XY_MAX, PSI_MIN, 0)


@given(domain_poses, domain_poses)
@example(NEAR, FAR).via("the longest motion")
@example(FAR, NEAR)
@example(PosePacket(-POSE_XY_MAX, POSE_XY_MAX, q(-45), 0), PosePacket(POSE_XY_MAX, -POSE_XY_MAX, 0, 0))
@example(PosePacket(POSE_XY_MAX, -POSE_XY_MAX, q(135), 0), PosePacket(-POSE_XY_MAX, POSE_XY_MAX, 0, 0))
def test_observe_is_exact_in_c_over_the_whole_pose_domain(a, b):
    # the C port runs without overflow, the difference and the rotated vector never saturate,
    # and the model equals it; the float rotation agrees within CORDIC's bound
    m = observe(a, b)
    assert m == c_observe_of(a, b)
    gx, gy = b.x - a.x, b.y - a.y
    assert abs(gx) < Q16_MAX and abs(gy) < Q16_MAX
    assert abs(m.dx) < Q16_MAX and abs(m.dy) < Q16_MAX
    th = math.radians(a.psi / Q16_ONE)
    assert abs(m.dx - (gx * math.cos(th) + gy * math.sin(th))) <= cordic_bound(gx, gy)
    assert abs(m.dy - (-gx * math.sin(th) + gy * math.cos(th))) <= cordic_bound(gx, gy)


@given(poses, poses)
def test_displacement_matches_the_float_rotation_into_the_start_frame(a, b):
    gx, gy = b.x - a.x, b.y - a.y
    th = math.radians(a.psi / Q16_ONE)
    ex = gx * math.cos(th) + gy * math.sin(th)
    ey = -gx * math.sin(th) + gy * math.cos(th)
    m = observe(a, b)
    assert abs(m.dx - ex) <= cordic_bound(gx, gy)
    assert abs(m.dy - ey) <= cordic_bound(gx, gy)


@given(poses, poses, coords, coords)
def test_translating_both_poses_changes_nothing(a, b, tx, ty):
    def shift(p: PosePacket) -> PosePacket:
        return PosePacket(p.x + tx, p.y + ty, p.psi, p.seq)

    assert observe(shift(a), shift(b)) == observe(a, b)


@given(poses, poses, headings)
@example(pose(0, 0, 0), pose(40, 0, 0), q(90))
@example(pose(10, 10, 170), pose(50, 20, -175), q(-135.5))
def test_rotating_the_arena_changes_the_motion_only_within_cordic_error(a, b, theta):
    # Rotate both poses about the origin by theta (rounded to Q16.16) and turn both headings:
    # the motion in the start frame is the same, up to two CORDIC errors and the rounding.
    th = math.radians(theta / Q16_ONE)
    c, s = math.cos(th), math.sin(th)

    def turn(p: PosePacket) -> PosePacket:
        return PosePacket(round(p.x * c - p.y * s), round(p.x * s + p.y * c),
                          q16_wrap_deg(p.psi + theta), p.seq)

    m0, m1 = observe(a, b), observe(turn(a), turn(b))
    gx, gy = b.x - a.x, b.y - a.y
    tol = 2 * cordic_bound(gx, gy) + 2  # + two input roundings of 0.5 ulp per component
    assert abs(m1.dx - m0.dx) <= tol
    assert abs(m1.dy - m0.dy) <= tol
    assert m1.dpsi == m0.dpsi
