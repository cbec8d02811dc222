"""The C++ pose domain and reasoner (csrc/src/sas.hpp, reasoner.cpp) are tinydsm/model/sas.py and
tinydsm/model/reasoner.py bit for bit: pose_in_domain on every packet, the pose median of every
count pose_samples allows (headings across +-180 deg too), and observe on every pair of packets
in the domain, its corners included; a packet outside is refused on both sides."""

from __future__ import annotations

import dataclasses

import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from tinydsm.model.fixed import Q16_MAX, Q16_MIN
from tinydsm.model.reasoner import observe
from tinydsm.model.sas import POSE_XY_MAX, PSI_MAX, PSI_MIN, PosePacket, pose_in_domain

from tests.csrc import c_models as cm

xy = st.integers(-POSE_XY_MAX, POSE_XY_MAX) | st.sampled_from([-POSE_XY_MAX, POSE_XY_MAX, 0])
psi = st.integers(PSI_MIN, PSI_MAX) | st.sampled_from([PSI_MIN, PSI_MAX, 0])
seq = st.integers(0, (1 << 32) - 1)
poses = st.builds(PosePacket, x=xy, y=xy, psi=psi, seq=seq)
int32s = st.integers(Q16_MIN, Q16_MAX)
any_poses = st.builds(PosePacket, x=int32s | xy, y=int32s | xy, psi=int32s | psi, seq=seq)

CORNER = PosePacket(POSE_XY_MAX, POSE_XY_MAX, PSI_MIN, 0)
OPPOSITE = PosePacket(-POSE_XY_MAX, -POSE_XY_MAX, PSI_MAX, (1 << 32) - 1)


def c_pose(native, p: PosePacket):
    return native.ffi.new("dsm_pose *", dict(x=p.x, y=p.y, psi=p.psi, seq=p.seq))


@given(any_poses)
@example(PosePacket(POSE_XY_MAX + 1, 0, 0, 0))
@example(PosePacket(0, -POSE_XY_MAX - 1, 0, 0))
@example(PosePacket(0, 0, PSI_MAX + 1, 0))
@example(PosePacket(0, 0, PSI_MIN - 1, 0))
@example(PosePacket(0, 0, Q16_MIN, 0))
@example(CORNER)
def test_pose_in_domain(native, p):
    assert native.lib.dsm_pose_in_domain(c_pose(native, p)) == int(pose_in_domain(p))


def test_pose_in_domain_at_both_bounds_of_every_field(native):
    for field, (lo, hi) in {"x": (-POSE_XY_MAX, POSE_XY_MAX), "y": (-POSE_XY_MAX, POSE_XY_MAX),
                            "psi": (PSI_MIN, PSI_MAX)}.items():
        for v in (lo - 1, lo, hi, hi + 1):
            p = dataclasses.replace(PosePacket(0, 0, 0, 0), **{field: v})
            assert native.lib.dsm_pose_in_domain(c_pose(native, p)) == int(pose_in_domain(p)) == int(lo <= v <= hi), p


def c_median(native, packets):
    """dsm_pose_median of ``packets``: its code and the pose (None unless DSM_OK)."""
    out = native.ffi.new("dsm_pose *", dict(x=7, y=7, psi=7, seq=7))
    ps = native.ffi.new("dsm_pose[]", [dict(x=p.x, y=p.y, psi=p.psi, seq=p.seq) for p in packets] or 1)
    rc = native.lib.dsm_pose_median(ps, len(packets), out)
    if rc != 0:
        assert (out.x, out.y, out.psi, out.seq) == (7, 7, 7, 7)
        return rc, None
    return rc, PosePacket(out.x, out.y, out.psi, out.seq)


#: packets whose headings lie within a few degrees of +-180: their differences wrap, and so can
#: their median's sum
median_poses = st.builds(PosePacket, x=xy, y=xy, seq=seq,
                         psi=st.integers(PSI_MAX - (4 << 16), PSI_MAX) | st.integers(PSI_MIN, PSI_MIN + (4 << 16)))
#: three packets read across +180 deg whose median's sum leaves [-180, 180) before it is wrapped
ACROSS_180 = [PosePacket(0, 0, PSI_MAX, 0), PosePacket(0, 0, PSI_MIN + (2 << 16), 1), PosePacket(0, 0, PSI_MIN + (3 << 16), 2)]


@given(st.sampled_from([1, 3, 5, 7, 9]).flatmap(lambda k: st.lists(poses | median_poses, min_size=k, max_size=k)))
@example(ACROSS_180)
@example([PosePacket(0, 0, PSI_MIN, 0), PosePacket(0, 0, PSI_MAX - (2 << 16), 1), PosePacket(0, 0, PSI_MAX - (3 << 16), 2)])
@example([PosePacket(3, 1, 0, 5), PosePacket(1, 2, 0, 9), PosePacket(2, 3, 0, 4)])  # seq: the last packet's
@example([CORNER, OPPOSITE, CORNER, OPPOSITE, CORNER, OPPOSITE, CORNER, OPPOSITE, CORNER])
def test_the_pose_median_of_every_count_pose_samples_allows(native, packets):
    got = c_median(native, packets)
    assert got == (0, cm.pose_median(packets)), packets


def test_a_pose_median_of_a_count_pose_samples_refuses_or_of_a_packet_outside_is_refused(native):
    ok = PosePacket(1, 2, 3, 4)
    for packets in ([], [ok] * 2, [ok] * 11, [ok, ok, dataclasses.replace(ok, psi=PSI_MAX + 1)],
                    [dataclasses.replace(ok, x=POSE_XY_MAX + 1)]):
        assert c_median(native, packets) == (cm.DOMAIN, None) and cm.pose_median(packets) is None, packets


@given(poses, poses)
@example(CORNER, OPPOSITE)  # the largest differences, both signs, the extreme headings
@example(OPPOSITE, CORNER)
@example(PosePacket(0, 0, PSI_MIN, 0), PosePacket(POSE_XY_MAX, -POSE_XY_MAX, PSI_MAX, 1))
@example(PosePacket(5, 5, 0, 0), PosePacket(5, 5, 0, 1))
def test_observe_is_identical_on_the_pose_domain(native, start, end):
    out = native.ffi.new("dsm_motion *")
    assert native.lib.dsm_observe(c_pose(native, start), c_pose(native, end), out) == 0
    m = observe(start, end)
    assert (out.dx, out.dy, out.dpsi) == (m.dx, m.dy, m.dpsi)


@given(any_poses, any_poses)
def test_a_packet_outside_the_domain_is_refused_on_both_sides(native, start, end):
    out = native.ffi.new("dsm_motion *", dict(dx=7, dy=7, dpsi=7))
    code = native.lib.dsm_observe(c_pose(native, start), c_pose(native, end), out)
    if pose_in_domain(start) and pose_in_domain(end):
        assert code == 0
        return
    with pytest.raises(ValueError):
        observe(start, end)
    assert code == native.lib.DSM_E_DOMAIN and (out.dx, out.dy, out.dpsi) == (7, 7, 7)
