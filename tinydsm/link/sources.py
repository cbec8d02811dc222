"""Pose sources: what the link sends the robot, one reading at a time.

A source yields ``Reading``s: the source's clock in ms and either a pose packet in the
pose domain (Q16.16 mm, mm, degrees; ``tinydsm.model.sas.pose_in_domain``) or ``None``,
"lost": the source has no pose for this frame (the camera lost the marker). A source
never invents or repeats a pose to fill a gap; the link then sends no frame.

This module holds the interface, the float-to-packet conversion every source shares
(the model's Q16.16 conversion, ``tinydsm.model.fixed.q16_from_float``) and the replay
sources: a ``tinydsm run`` trace (its ``packets``, docs/image.md) or a CSV of
``t, x, y, psi`` (seconds, mm, mm, degrees). ``aruco`` and ``sim`` are the live ones.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

from tinydsm.config.files import read_input, unparsable
from tinydsm.experiments.development import MAX_TRACE_BYTES
from tinydsm.model.errors import UsageError
from tinydsm.model.fixed import q16_from_float, q16_wrap_deg
from tinydsm.model.sas import POSE_XY_MAX, Action, PosePacket, pose_in_domain

__all__ = ["Reading", "PoseSource", "pose_packet", "ReplaySource", "read_trace", "read_csv",
           "SOURCES", "CSV_HEADER", "TIMEOUT_EVENT"]

#: The source kinds ``tinydsm link --source`` knows.
SOURCES = ("aruco", "replay", "sim")
#: The CSV's optional header row (its columns, in this order, are required either way).
CSV_HEADER = ("t", "x", "y", "psi")
#: The first event of a link timeout's trace row (session.timeout_row), before its frames read.
TIMEOUT_EVENT = "link-timeout:"
_SEQ_MOD = 1 << 32


@dataclass(frozen=True, slots=True)
class Reading:
    """One frame of a source: its time, and its pose packet or None when lost."""

    t_ms: int  #: the source's clock, ms from its start
    packet: PosePacket | None  #: in the pose domain; None: no pose this frame


class PoseSource:
    """What the link needs from a source, with the defaults of a source that only gives poses.

    ``readings()`` yields until the source ends (a replay's last row) or forever (a camera).
    A ``live`` source (a camera) paces itself and its readings go stale: the link reads it
    all the time and sends only a reading taken after the firmware asked. Any other source
    is read when a frame is due. The rest serve ``sim``, whose world the firmware drives:
    ``execute`` gets each motor command the firmware reports, ``end_step`` is called after
    each step and each link timeout (what happened between the interactions, events of the
    trace: ``reset`` when the robot was put back), ``waited`` is told the time the firmware
    stood waiting out a link timeout, ``clock_ms`` is the
    source's own time (None: the link's wall clock), ``true_pose`` and ``payload_g`` what
    the trace records of them (None: unknown, as for a real robot).
    """

    name = "source"
    live = False

    def readings(self) -> Iterator[Reading]:
        raise NotImplementedError

    def execute(self, action: Action) -> None:
        pass

    def end_step(self, now_ms: int) -> list[str]:
        return []

    def waited(self, ms: int) -> None:
        pass

    def clock_ms(self) -> int | None:
        return None

    def true_pose(self) -> list[float] | None:
        return None

    def payload_g(self) -> float | None:
        return None

    def close(self) -> None:
        pass


def pose_packet(x_mm: float, y_mm: float, psi_deg: float, seq: int) -> PosePacket | None:
    """The packet of a float pose, or None when it lies outside the pose domain.

    x, y: q16_from_float (round half away from zero), |x|, |y| <= POSE_XY_MAX (just under
    8,192 mm); psi: wrapped to [-180, 180) in floats, converted, then wrapped again in
    Q16.16 (a psi that rounds to +180 becomes -180). A NaN or infinity gives None.
    """
    if not all(math.isfinite(v) for v in (x_mm, y_mm, psi_deg)):
        return None
    x, y = q16_from_float(x_mm), q16_from_float(y_mm)
    if abs(x) > POSE_XY_MAX or abs(y) > POSE_XY_MAX:
        return None
    psi = q16_wrap_deg(q16_from_float((psi_deg + 180.0) % 360.0 - 180.0))
    return PosePacket(x, y, psi, seq % _SEQ_MOD)


class _Refused(Exception):
    """A bad field of a row: (field, value, problem)."""


def _where(path: str | Path, line: int, field: str) -> str:
    return f"--file {path}, line {line}, {field}"


def read_trace(path: str | Path) -> list[Reading]:
    """The pose packets of a ``tinydsm run`` trace.jsonl, in order, each at its row's t_ms.
    A ``tinydsm link`` or ``tinydsm hil`` trace is one too: its link timeouts' short rows
    (``session.timeout_row``: no ``packets``, the event ``link-timeout:READ`` first) are
    skipped.

    Raises UsageError naming the line and the field for a row that is not JSON, lacks
    ``t_ms`` or ``packets``, or has a packet that is not four integers in the pose domain.
    """
    out: list[Reading] = []
    for n, line in enumerate(_lines(path), 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError as exc:
            raise UsageError(_where(path, n, "row"), line.strip(), f"not JSON ({exc.msg})") from None
        except (RecursionError, ValueError) as exc:  # nested beyond the parser, a number of 5,000 digits
            raise unparsable(_where(path, n, "row"), line.strip(), exc, "a trace row") from None
        if not isinstance(row, dict):
            raise UsageError(_where(path, n, "row"), line.strip(), "not a trace row (a JSON object)")
        events = row.get("events")
        if "packets" not in row and isinstance(events, list) and events and str(events[0]).startswith(TIMEOUT_EVENT):
            continue  # a link timeout's row: the step it retried has its own row
        t = row.get("t_ms")
        if not _is_int(t) or t < 0:
            raise UsageError(_where(path, n, "t_ms"), t, "must be a non-negative integer (ms)")
        packets = row.get("packets")
        if not isinstance(packets, list):
            raise UsageError(_where(path, n, "packets"), packets, "must be a list of [x, y, psi, seq]")
        for k, v in enumerate(packets):
            field = f"packets[{k}]"
            if not (isinstance(v, list) and len(v) == 4 and all(_is_int(c) for c in v)):
                raise UsageError(_where(path, n, field), v, "must be four integers [x, y, psi, seq]")
            p = PosePacket(*v)
            if not pose_in_domain(p):
                raise UsageError(_where(path, n, field), v, "outside the pose domain (|x|, |y| <= 2^29 - 1, "
                                                             "psi in [-180, 180) deg, seq a uint32; Q16.16)")
            out.append(Reading(t, p))
    return out


def read_csv(path: str | Path) -> list[Reading]:
    """The readings of a CSV of ``t, x, y, psi``: seconds, mm, mm, degrees, floats.

    An optional first row ``t,x,y,psi`` is the header. A row whose x, y and psi are all
    empty is a lost frame. Packets are numbered 0, 1, ... in order (lost rows take none).
    t must be finite, non-negative and non-decreasing. Raises UsageError naming the line
    and the field for anything else, and for a pose outside the pose domain.
    """
    out: list[Reading] = []
    seq, last_t = 0, 0.0
    for n, row in _csv_rows(path):
        if not row or all(not c.strip() for c in row):
            continue
        cells = [c.strip() for c in row]
        if n == 1 and tuple(c.lower() for c in cells) == CSV_HEADER:
            continue
        if len(cells) != 4:
            raise UsageError(_where(path, n, "row"), ",".join(row),
                             f"must have 4 fields ({', '.join(CSV_HEADER)}), has {len(cells)}")
        try:
            t = _float(cells[0], "t")
            if t < 0 or t < last_t:
                raise _Refused("t", cells[0], "must be non-negative and not before the row above")
            last_t = t
            t_ms = round(t * 1000)
            if not any(cells[1:]):
                out.append(Reading(t_ms, None))
                continue
            x, y, psi = (_float(c, f) for c, f in zip(cells[1:], CSV_HEADER[1:]))
            p = pose_packet(x, y, psi, seq)
            if p is None:
                field = "x" if abs(q16_from_float(x)) > POSE_XY_MAX else "y"
                raise _Refused(field, cells[1 if field == "x" else 2],
                               "outside the pose domain (|x|, |y| <= 8191.99998 mm, 2^29 - 1 in Q16.16)")
        except _Refused as exc:
            field, value, problem = exc.args
            raise UsageError(_where(path, n, field), value, problem) from None
        out.append(Reading(t_ms, p))
        seq += 1
    return out


def _float(cell: str, field: str) -> float:
    try:
        v = float(cell)
    except ValueError:
        raise _Refused(field, cell, "must be a number" if cell else "is empty (a lost frame leaves x, y "
                                                                    "and psi all empty)") from None
    if not math.isfinite(v):
        raise _Refused(field, cell, "must be finite")
    return v


def _is_int(v: object) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _csv_rows(path: str | Path) -> Iterator[tuple[int, list[str]]]:
    """(line, cells) of each CSV row; a row csv cannot split (a field over its 128 KiB limit,
    say) is refused naming its line."""
    reader = csv.reader(_lines(path))
    try:
        for row in reader:
            yield reader.line_num, row
    except csv.Error as exc:
        raise UsageError(_where(path, reader.line_num, "row"), None, f"is not a CSV row ({exc})") from None


def _lines(path: str | Path) -> list[str]:
    """The file's lines, ends kept as a file opened with newline="" gives them (csv's reading).
    A regular file of at most MAX_TRACE_BYTES (tinydsm.config.files.read_input: a FIFO or a
    device is refused, never waited on or read forever), read whole and closed at once."""
    raw = read_input("--file", path, MAX_TRACE_BYTES, "a trace.jsonl or a CSV of poses")
    try:
        return io.StringIO(raw.decode("utf-8"), newline="").readlines()
    except UnicodeDecodeError:
        raise UsageError("--file", str(path), "is not a text file") from None


class ReplaySource(PoseSource):
    """The readings of a file, in order, as fast as they are asked for (the link paces them).

    A ``.jsonl`` file is a trace (``read_trace``), anything else a CSV (``read_csv``). The
    whole file is read and checked when the source is made, so a bad row is refused
    before the port is opened and before any frame is sent.
    """

    name = "replay"

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)  # as given, read: Path("") would be "."
        self._readings = read_trace(path) if self.path.suffix == ".jsonl" else read_csv(path)
        if not self._readings:
            raise UsageError("--file", str(path), "holds no pose")

    def __len__(self) -> int:
        return len(self._readings)

    def readings(self) -> Iterator[Reading]:
        yield from self._readings
