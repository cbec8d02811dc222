"""The camera's calibration file: what ``tinydsm link calibrate`` writes and ``aruco`` reads.

A JSON object (readable without OpenCV; numbers as JSON floats, exact round trip)::

    {"format": "tinydsm-camera-calibration", "version": 1,
     "image_size": [width, height],            # px: the frames it holds for
     "camera_matrix": [[fx, 0, cx], [0, fy, cy], [0, 0, 1]],   # px, OpenCV's pinhole K
     "dist_coeffs": [k1, k2, p1, p2, k3],      # OpenCV's distortion model (4 to 14 terms)
     "rms_px": 0.31,                           # the calibration's reprojection error
     "views": 24,                              # frames that went into it
     "board": {"kind": "charuco", ...}}        # what was shown, for the record

``load`` checks every field and refuses a bad one naming it (exit 2 in the CLI), so a
calibration of another camera or resolution is caught before a frame is sent.
"""

from __future__ import annotations

import errno
import json
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from tinydsm.config.files import check_depth, os_reason, read_input, unparsable, write_whole
from tinydsm.model.errors import UsageError

__all__ = ["CameraCalibration", "FORMAT", "VERSION"]

FORMAT = "tinydsm-camera-calibration"
VERSION = 1
_DIST_TERMS = (4, 5, 8, 12, 14)  # the lengths OpenCV's distortion model accepts
#: The largest calibration file read: one with 14 coefficients and a long board record is ~1 KB.
MAX_CALIBRATION_BYTES = 1 << 20


@dataclass(frozen=True, kw_only=True)
class CameraCalibration:
    """A pinhole camera with OpenCV's distortion model, as calibrated."""

    image_size: tuple[int, int]  #: (width, height), px
    camera_matrix: tuple[tuple[float, float, float], ...]  #: K, 3 x 3, px
    dist_coeffs: tuple[float, ...]  #: k1, k2, p1, p2[, k3, ...]
    rms_px: float = 0.0  #: reprojection error of the calibration, px
    views: int = 0  #: frames used
    board: dict = field(default_factory=dict)  #: the target shown (kind, squares, sizes)

    def to_json(self) -> dict:
        return {"format": FORMAT, "version": VERSION, "image_size": list(self.image_size),
                "camera_matrix": [list(r) for r in self.camera_matrix], "dist_coeffs": list(self.dist_coeffs),
                "rms_px": self.rms_px, "views": self.views, "board": self.board}

    def save(self, path: str | Path) -> None:
        """Write the file whole: to a temporary file beside it, then renamed over it (write_whole)."""
        write_whole("--out", path, (json.dumps(self.to_json(), indent=2) + "\n").encode("utf-8"))

    @staticmethod
    def check_writable(path: str | Path) -> None:
        """UsageError, as ``save`` gives it, when ``path`` cannot be written: checked before
        a calibration's views are taken, which takes minutes. A temporary file is made in its
        folder, as ``save`` makes one, and removed; ``path`` itself is left as it was."""
        if not str(path):  # Path("") is ".", the current folder: named as what it is, not written into
            raise UsageError("--out", "", "must name a file")
        path = Path(path)
        try:
            if path.is_dir():
                raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR))
            fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name[:64]}.", suffix=".partial")
            os.close(fd)
            os.unlink(tmp)
        except OSError as exc:
            raise UsageError("--out", str(path), f"cannot be written ({os_reason(exc, path)})") from None

    @classmethod
    def load(cls, path: str | Path, key: str = "--calibration") -> "CameraCalibration":
        """Read and check a calibration file; UsageError naming the field for a bad one."""
        what = "a calibration file"
        # a regular file only, bounded: a FIFO or /dev/zero is refused, never waited on or read forever
        raw = read_input(key, path, MAX_CALIBRATION_BYTES, what)
        try:
            data = json.loads(raw.decode("utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError):
            raise UsageError(key, str(path), "is not a JSON calibration file (tinydsm link calibrate writes one)") from None
        except (RecursionError, ValueError) as exc:  # nested beyond the parser, a number of 5,000 digits
            raise unparsable(key, str(path), exc, what) from None
        check_depth(key, str(path), data, what)
        where = f"{key} {path}"
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise UsageError(f"{where}: format", data.get("format") if isinstance(data, dict) else None,
                             f"must be {FORMAT!r} (tinydsm link calibrate writes one)")
        if data.get("version") != VERSION:
            raise UsageError(f"{where}: version", data.get("version"), f"must be {VERSION}")
        size = data.get("image_size")
        if not (isinstance(size, list) and len(size) == 2 and all(_is_int(v) and v > 0 for v in size)):
            raise UsageError(f"{where}: image_size", size, "must be [width, height], positive integers (px)")
        k = data.get("camera_matrix")
        if not (isinstance(k, list) and len(k) == 3 and all(isinstance(r, list) and len(r) == 3 for r in k)
                and all(_is_num(v) for r in k for v in r)):
            raise UsageError(f"{where}: camera_matrix", k, "must be a 3 x 3 matrix of numbers")
        if not (k[0][0] > 0 and k[1][1] > 0 and k[1][0] == k[2][0] == k[2][1] == 0 and k[2][2] == 1):
            raise UsageError(f"{where}: camera_matrix", k, "must be [[fx, s, cx], [0, fy, cy], [0, 0, 1]] "
                                                            "with fx, fy > 0")
        d = data.get("dist_coeffs")
        if not (isinstance(d, list) and len(d) in _DIST_TERMS and all(_is_num(v) for v in d)):
            raise UsageError(f"{where}: dist_coeffs", d, f"must be a list of {', '.join(map(str, _DIST_TERMS))} numbers")
        rms, views, board = data.get("rms_px", 0.0), data.get("views", 0), data.get("board", {})
        if not (_is_num(rms) and rms >= 0):
            raise UsageError(f"{where}: rms_px", rms, "must be a non-negative number (px)")
        if not (_is_int(views) and views >= 0):
            raise UsageError(f"{where}: views", views, "must be a non-negative integer")
        if not isinstance(board, dict):
            raise UsageError(f"{where}: board", board, "must be an object")
        return cls(image_size=(size[0], size[1]), camera_matrix=tuple(tuple(float(v) for v in r) for r in k),
                   dist_coeffs=tuple(float(v) for v in d), rms_px=float(rms), views=views, board=board)


def _is_int(v: object) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_num(v: object) -> bool:
    return (isinstance(v, (int, float)) and not isinstance(v, bool)) and math.isfinite(v)
