"""Frames: what the link's sources send, through the Python encoder and the generated C parser.

The parser's own property over the whole int32 range (10^4 cases, noise between frames)
is tests/codegen/test_generate_frame.py's; this reuses its host build of the generated
``uart_frame.cpp`` and draws what a source can produce instead: packets of the pose
domain, its edges always among them, and packets made from float poses by the sources'
conversion (``tinydsm.link.sources.pose_packet``): 10^4 poses in the CI profile.
"""

from __future__ import annotations

from hypothesis import example, given, settings
from hypothesis import strategies as st

from tinydsm.protocol.frame import encode_frame
from tinydsm.link.sources import pose_packet
from tinydsm.model.sas import POSE_XY_MAX, PSI_MAX, PSI_MIN, PosePacket, pose_in_domain
from tests.codegen.test_generate_frame import feed_lib, lib, parser_dir  # noqa: F401 - the fixtures

XY = st.integers(-POSE_XY_MAX, POSE_XY_MAX)
PSI = st.integers(PSI_MIN, PSI_MAX)
SEQ = st.integers(0, (1 << 32) - 1)
EDGES = [PosePacket(x, y, psi, seq) for x in (-POSE_XY_MAX, 0, POSE_XY_MAX) for y in (-POSE_XY_MAX, POSE_XY_MAX)
         for psi in (PSI_MIN, -1, 0, PSI_MAX) for seq in (0, (1 << 32) - 1)]
DOMAIN = st.builds(PosePacket, XY, XY, PSI, SEQ)
FROM_FLOATS = st.builds(pose_packet, st.floats(-8192.5, 8192.5), st.floats(-8192.5, 8192.5),
                        st.floats(-720.0, 720.0), SEQ).filter(lambda p: p is not None)
POSES_PER_CASE = 50


def _through_the_parser(lib, packets: list[PosePacket]) -> list[PosePacket]:
    events, counters = feed_lib(lib, b"".join(encode_frame(p.x, p.y, p.psi, p.seq) for p in packets))
    assert counters[1:] == (0, 0, 0)  # no frame dropped, no byte skipped
    return [PosePacket(*e[1:]) for e in events if e[0] == "pose"]


def test_the_pose_domain_s_edges_cross_unchanged(lib):
    assert _through_the_parser(lib, EDGES) == EDGES
    assert all(pose_in_domain(p) for p in EDGES)


@settings(max_examples=200, deadline=None)
@example([PosePacket(POSE_XY_MAX, -POSE_XY_MAX, PSI_MIN, 0)] * POSES_PER_CASE)
@given(st.lists(st.one_of(DOMAIN, FROM_FLOATS), min_size=POSES_PER_CASE, max_size=POSES_PER_CASE))
def test_every_pose_a_source_sends_is_the_pose_the_firmware_reads(lib, packets):
    """Each case streams 50 frames; the CI profile's 200 cases are 10^4 poses."""
    assert _through_the_parser(lib, packets) == packets
