"""Camera calibration from a ChArUco board: frames in, ``CameraCalibration`` out.

A ChArUco board (a chessboard whose white squares hold ArUco markers) gives corners
with their ids, so a view need not show the whole board. OpenCV's ``CharucoDetector``
finds them, ``calibrateCamera`` fits K and the distortion over the views. ``capture``
takes the views from a live camera, keeping a frame only when enough corners are seen
and the board has moved since the last view kept. The board is printed from
``board_image`` (``tinydsm link calibrate --print-board FILE``); its sizes must be the
printed ones, measured, since they set the calibration's scale.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from typing import Callable, Iterable

import numpy as np

from tinydsm.model.errors import UsageError

from . import defaults
from .aruco import open_camera, require_cv2
from .calibration import CameraCalibration

__all__ = ["BoardSpec", "make_board", "board_image", "find_corners", "calibrate", "capture", "MIN_VIEWS",
           "MIN_CORNERS", "MAX_PRINT_MM"]

#: Views a calibration needs, and the corners a view must show.
MIN_VIEWS = 8
MIN_CORNERS = 8
#: The largest board ``board_image`` draws, mm a side (A0 is 1189 x 841 mm).
MAX_PRINT_MM = 1200


@dataclass(frozen=True, kw_only=True)
class BoardSpec:
    """A ChArUco board: squares across and down, the square's and the marker's sides in mm."""

    squares: tuple[int, int] = defaults.BOARD_SQUARES
    square_mm: float = defaults.BOARD_SQUARE_MM
    marker_mm: float = defaults.BOARD_MARKER_MM
    dictionary: str = defaults.BOARD_DICTIONARY

    def check(self) -> None:
        if not (self.squares[0] >= 3 and self.squares[1] >= 3):
            raise UsageError("--squares", "x".join(map(str, self.squares)), "must be at least 3x3")
        if not 0 < self.marker_mm < self.square_mm:
            raise UsageError("--marker-mm", self.marker_mm, f"must be positive and below --square-mm ({self.square_mm:g})")


def make_board(spec: BoardSpec, key: str = "--camera"):
    cv2 = require_cv2(key, "calibrate")
    spec.check()
    d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, spec.dictionary))
    markers, held = spec.squares[0] * spec.squares[1] // 2, d.bytesList.shape[0]  # a marker per white square
    if markers > held:
        raise UsageError("--squares", "x".join(map(str, spec.squares)), f"has {markers} markers; {spec.dictionary} "
                                                                       f"holds {held}")
    return cv2.aruco.CharucoBoard(spec.squares, spec.square_mm, spec.marker_mm, d)


def board_image(spec: BoardSpec, px_per_mm: float = 10.0) -> np.ndarray:
    """The board to print, at ``px_per_mm`` (10 px/mm = 254 dpi), with a 10 mm white margin."""
    board = make_board(spec)
    size_mm = [n * spec.square_mm for n in spec.squares]
    if max(size_mm) > MAX_PRINT_MM:
        raise UsageError("--square-mm", spec.square_mm, f"the board would be {size_mm[0]:.0f} x {size_mm[1]:.0f} mm; "
                                                        f"--print-board draws at most {MAX_PRINT_MM} mm a side")
    margin = round(10 * px_per_mm)
    w, h = (round(n * spec.square_mm * px_per_mm) + 2 * margin for n in spec.squares)
    return board.generateImage((w, h), marginSize=margin, borderBits=1)


def find_corners(board, image: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The board's object points (n x 3, mm) and image points (n x 2, px) seen in ``image``,
    or None when fewer than MIN_CORNERS corners are found."""
    cv2 = require_cv2()
    corners, ids, _, _ = cv2.aruco.CharucoDetector(board).detectBoard(image)
    if ids is None or len(ids) < MIN_CORNERS:
        return None
    obj, img = board.matchImagePoints(corners, ids)
    return obj.reshape(-1, 3), img.reshape(-1, 2)


def calibrate(frames: Iterable[np.ndarray], spec: BoardSpec = BoardSpec()) -> CameraCalibration:
    """K and the distortion (k1, k2, p1, p2, k3) from the views of the board in ``frames``.

    Raises UsageError when the frames differ in size or fewer than MIN_VIEWS show the board.
    """
    cv2 = require_cv2()
    board = make_board(spec)
    obj_pts, img_pts, size = [], [], None
    for frame in frames:
        s = (frame.shape[1], frame.shape[0])
        if size is not None and s != size:
            raise UsageError("--images", f"{s[0]}x{s[1]}", f"frames differ in size ({size[0]}x{size[1]} before)")
        size = s
        found = find_corners(board, frame)
        if found is not None:
            obj_pts.append(found[0].astype(np.float32))
            img_pts.append(found[1].astype(np.float32))
    if len(obj_pts) < MIN_VIEWS:
        raise UsageError("--views", len(obj_pts), f"views show the board; a calibration needs at least {MIN_VIEWS}")
    rms, k, dist, _, _ = cv2.calibrateCamera(obj_pts, img_pts, size, None, None)
    return CameraCalibration(image_size=size, camera_matrix=tuple(tuple(float(v) for v in r) for r in k),
                             dist_coeffs=tuple(float(v) for v in dist.ravel()[:5]), rms_px=float(rms),
                             views=len(obj_pts), board={"kind": "charuco", **asdict(spec), "squares": list(spec.squares)})


def capture(camera: int, views: int, spec: BoardSpec = BoardSpec(), *, min_move_px: float = 40.0,
            on_view: Callable[[int], None] | None = None, capture_device=None,
            timeout_s: float = 600.0) -> list[np.ndarray]:
    """``views`` frames of the board from camera ``camera``, each showing at least MIN_CORNERS
    corners and moved by ``min_move_px`` (mean corner shift) from the view kept before.

    Raises UsageError when the camera does not open or stops giving frames, or after
    ``timeout_s`` without enough views.
    """
    cv2 = require_cv2("--camera", camera)
    board = make_board(spec)
    cap = capture_device if capture_device is not None else open_camera(camera)
    if not cap.isOpened():
        raise UsageError("--camera", camera, "cannot be opened (no such camera, or it is in use)")
    kept: list[np.ndarray] = []
    last: dict[int, np.ndarray] = {}
    t0 = time.monotonic()
    try:
        while len(kept) < views:
            if time.monotonic() - t0 > timeout_s:
                raise UsageError("--views", views, f"only {len(kept)} views of the board in {timeout_s:g} s")
            ok, frame = cap.read()
            if not ok or frame is None:
                raise UsageError("--camera", camera, "gives no frame")
            corners, ids, _, _ = cv2.aruco.CharucoDetector(board).detectBoard(frame)
            if ids is None or len(ids) < MIN_CORNERS:
                continue
            seen = {int(i): c.reshape(2) for i, c in zip(ids.ravel(), corners)}
            common = seen.keys() & last.keys()
            if last and common and np.mean([np.linalg.norm(seen[i] - last[i]) for i in common]) < min_move_px:
                continue
            kept.append(frame)
            last = seen
            if on_view is not None:
                on_view(len(kept))
    finally:
        cap.release()
    return kept
