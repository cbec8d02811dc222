"""Pose sources: the replay of a trace or a CSV, and the float-to-packet conversion."""

from __future__ import annotations

import json

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tinydsm.model.errors import UsageError
from tinydsm.model.fixed import q16_from_float
from tinydsm.link.sources import ReplaySource, pose_packet
from tinydsm.model.sas import POSE_XY_MAX, PosePacket, pose_in_domain


def test_a_pose_becomes_the_models_q16_packet():
    p = pose_packet(440.25, -12.5, 90.0, 7)
    assert p == PosePacket(q16_from_float(440.25), q16_from_float(-12.5), q16_from_float(90.0), 7)


def test_a_heading_is_wrapped_into_the_pose_domain():
    assert pose_packet(0, 0, 180.0, 0).psi == -(180 << 16)
    assert pose_packet(0, 0, 540.0, 0).psi == -(180 << 16)
    assert pose_packet(0, 0, -190.0, 0).psi == q16_from_float(170.0)
    assert pose_packet(0, 0, 179.999999999, 0).psi == -(180 << 16)  # rounds to +180, wraps


def test_a_pose_outside_the_domain_is_none_never_a_clamped_one():
    assert pose_packet(8192.0, 0, 0, 0) is None
    assert pose_packet(0, -8192.0, 0, 0) is None
    assert pose_packet(float("nan"), 0, 0, 0) is None
    assert pose_packet(0, 0, float("inf"), 0) is None
    assert pose_packet(POSE_XY_MAX / 65536, 0, 0, 0).x == POSE_XY_MAX


@given(st.floats(-9000, 9000), st.floats(-9000, 9000), st.floats(-1e6, 1e6), st.integers(0, 2**40))
def test_every_packet_a_source_gives_is_in_the_pose_domain(x, y, psi, seq):
    p = pose_packet(x, y, psi, seq)
    assert p is None or pose_in_domain(p)


def _trace(tmp_path, rows):
    path = tmp_path / "trace.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    return path


def test_a_trace_replays_every_packet_in_order_at_its_steps_time(tmp_path):
    a, b, c = [1 << 16, 2 << 16, 0, 0], [3 << 16, 4 << 16, 5 << 16, 1], [0, 0, -(180 << 16), 2]
    path = _trace(tmp_path, [{"t_ms": 0, "packets": [a, b]}, {"t_ms": 1500, "packets": [c]}])
    got = list(ReplaySource(path).readings())
    assert [(r.t_ms, r.packet) for r in got] == [(0, PosePacket(*a)), (0, PosePacket(*b)), (1500, PosePacket(*c))]


def test_a_link_trace_with_link_timeouts_replays_its_steps_packets(tmp_path):
    """tinydsm link and tinydsm hil write a short row per link timeout (no packets): their
    traces replay too, the timeouts' rows skipped; a row without packets otherwise is refused."""
    from tinydsm.link.session import timeout_row

    a, b = [1 << 16, 2 << 16, 0, 0], [3 << 16, 4 << 16, 5 << 16, 1]
    rows = [{"step": 0, "t_ms": 0, "packets": [a]}, timeout_row(1, 900, 1900, 0, ["reset"]),
            {"step": 1, "t_ms": 1900, "packets": [b]}]
    got = list(ReplaySource(_trace(tmp_path, rows)).readings())
    assert [(r.t_ms, r.packet) for r in got] == [(0, PosePacket(*a)), (1900, PosePacket(*b))]
    with pytest.raises(UsageError, match="line 2, packets"):
        ReplaySource(_trace(tmp_path, [rows[0], {"step": 1, "t_ms": 900, "events": ["reset"]}]))


def test_a_real_run_trace_replays(tmp_path):
    from tinydsm.cli import main

    assert main(["run", "--minutes", "0.2", "--out", str(tmp_path)]) == 0
    rows = [json.loads(line) for line in (tmp_path / "trace.jsonl").read_text().splitlines()]
    src = ReplaySource(tmp_path / "trace.jsonl")
    assert [[r.packet.x, r.packet.y, r.packet.psi, r.packet.seq] for r in src.readings()] == \
        [p for r in rows for p in r["packets"]]


@pytest.mark.parametrize("line, field", [
    ("not json", "row"),
    ('[1, 2]', "row"),
    ('{"packets": []}', "t_ms"),
    ('{"t_ms": -1, "packets": []}', "t_ms"),
    ('{"t_ms": 0}', "packets"),
    ('{"t_ms": 0, "packets": [[1, 2, 3]]}', "packets[0]"),
    ('{"t_ms": 0, "packets": [[0, 0, 0, 0], [1.5, 2, 3, 4]]}', "packets[1]"),
    ('{"t_ms": 0, "packets": [[536870912, 0, 0, 0]]}', "packets[0]"),
    ('{"t_ms": 0, "packets": [[0, 0, 11796480, 0]]}', "packets[0]"),
])
def test_a_bad_trace_row_is_refused_naming_its_line_and_field(tmp_path, line, field):
    path = tmp_path / "t.jsonl"
    path.write_text('{"t_ms": 0, "packets": [[0, 0, 0, 0]]}\n' + line + "\n")
    with pytest.raises(UsageError) as exc:
        ReplaySource(path)
    assert f"line 2, {field}" in str(exc.value)


@pytest.mark.parametrize("line, said", [("[" * 100_000 + "]" * 100_000, "nests too deeply to be parsed"),
                                        ('{"t_ms": ' + "9" * 5000 + "}", "holds a number of more than 4,300 digits")])
def test_a_trace_row_its_parser_cannot_take_is_refused_naming_its_line(tmp_path, line, said):
    """A RecursionError or the int digit limit's ValueError of json.loads: one line, not a traceback."""
    path = tmp_path / "t.jsonl"
    path.write_text('{"t_ms": 0, "packets": [[0, 0, 0, 0]]}\n' + line + "\n")
    with pytest.raises(UsageError) as exc:
        ReplaySource(path)
    assert "line 2, row" in str(exc.value) and said in str(exc.value)


def test_a_csv_replays_in_mm_and_degrees_with_lost_frames(tmp_path):
    path = tmp_path / "poses.csv"
    path.write_text("t,x,y,psi\n0.0,440,290,0\n0.033,,,\n0.066,441.5,290.25,-90.5\n")
    got = list(ReplaySource(path).readings())
    assert [r.t_ms for r in got] == [0, 33, 66]
    assert got[1].packet is None
    assert got[2].packet == PosePacket(q16_from_float(441.5), q16_from_float(290.25), q16_from_float(-90.5), 1)


@pytest.mark.parametrize("row, field", [
    ("0.1,1,2", "row"),
    ("x,1,2,3", "t"),
    ("0.1,1,,3", "y"),
    ("0.1,1,2,abc", "psi"),
    ("0.1,nan,2,3", "x"),
    ("0.1,9000,2,3", "x"),
    ("0.1,1,-8192,3", "y"),
    ("-0.1,1,2,3", "t"),
    ("0.01,1,2,3", "t"),  # before the row above
])
def test_a_bad_csv_row_is_refused_naming_its_line_and_field(tmp_path, row, field):
    path = tmp_path / "p.csv"
    path.write_text(f"0.05,1,2,3\n{row}\n")
    with pytest.raises(UsageError) as exc:
        ReplaySource(path)
    assert f"line 2, {field}" in str(exc.value)


def test_a_missing_empty_or_binary_file_is_refused(tmp_path):
    with pytest.raises(UsageError, match="No such file"):
        ReplaySource(tmp_path / "none.csv")
    (tmp_path / "empty.csv").write_text("t,x,y,psi\n")
    with pytest.raises(UsageError, match="holds no pose"):
        ReplaySource(tmp_path / "empty.csv")
    (tmp_path / "bin.csv").write_bytes(b"\xff\xfe\x00\x81")
    with pytest.raises(UsageError, match="not a text file"):
        ReplaySource(tmp_path / "bin.csv")


def test_a_csv_row_csv_cannot_split_is_refused_naming_its_line(tmp_path):
    """A field over csv's own limit (128 KiB) raised csv.Error, a traceback."""
    path = tmp_path / "p.csv"
    path.write_text("0.05,1,2,3\n0.1," + "1" * 200_000 + ",2,3\n")
    with pytest.raises(UsageError) as exc:
        ReplaySource(path)
    assert str(exc.value).startswith(f"--file {path}, line 2, row: is not a CSV row (field larger than")
