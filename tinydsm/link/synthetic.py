"""Synthetic camera frames: ArUco markers and ChArUco boards at known poses through a known
pinhole camera, for the tests and the accuracy bench (bench/bench_aruco.py).

A planar texture (a marker with its white quiet zone, or a board) is mapped into the
frame by the homography its pose and the camera give. Each object is drawn at
``supersample`` times the frame's resolution and averaged down (INTER_AREA), so an
edge pixel holds the share of the pixel the marker covers, as a sensor integrates it;
then optional Gaussian blur (defocus) and Gaussian noise (seeded numpy: the same
arguments give the same frame). Coordinates follow OpenCV: pixel centres are integers.
The camera has no lens distortion (its calibration's dist_coeffs are zero).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .aruco import require_cv2
from .calibration import CameraCalibration

__all__ = ["PinholeCamera", "Plane", "marker_plane", "charuco_plane", "render", "overhead_camera", "rotation"]


def rotation(axis: str, deg: float) -> np.ndarray:
    """The rotation by ``deg`` about the x, y or z axis."""
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


@dataclass(frozen=True)
class PinholeCamera:
    """K, the frame's size, and its pose: world -> camera (R, t)."""

    size: tuple[int, int]  #: (width, height), px
    f_px: float  #: focal length, px (square pixels)
    r: np.ndarray  #: world -> camera rotation
    t: np.ndarray  #: world -> camera translation, mm

    @property
    def k(self) -> np.ndarray:
        w, h = self.size
        return np.array([[self.f_px, 0, (w - 1) / 2], [0, self.f_px, (h - 1) / 2], [0, 0, 1]])

    def calibration(self) -> CameraCalibration:
        """The calibration file this camera would have: K, no distortion."""
        return CameraCalibration(image_size=self.size, camera_matrix=tuple(tuple(map(float, r)) for r in self.k),
                                 dist_coeffs=(0.0,) * 5, board={"kind": "synthetic"})

    def project(self, points: np.ndarray) -> np.ndarray:
        """World points (n, 3) -> pixels (n, 2)."""
        c = (self.r @ points.T).T + self.t
        p = (self.k @ c.T).T
        return p[:, :2] / p[:, 2:]


def overhead_camera(size=(1920, 1080), f_px=1400.0, height_mm=1000.0, centre=(440.0, 290.0),
                    tilt_deg=(0.0, 0.0)) -> PinholeCamera:
    """A camera ``height_mm`` above ``centre`` looking down, image x along world +x, image y
    along world -y, then tilted by (about its x, about its y) degrees."""
    r_down = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]])  # camera -> world, straight down
    r_cw = r_down @ rotation("x", tilt_deg[0]) @ rotation("y", tilt_deg[1])
    r = r_cw.T
    c = np.array([centre[0], centre[1], height_mm])
    return PinholeCamera(tuple(size), f_px, r, -r @ c)


@dataclass(frozen=True)
class Plane:
    """A planar texture and where it lies: texture px -> object plane mm (3 x 3, affine),
    object plane -> world (R, t)."""

    texture: np.ndarray  #: uint8 grey
    to_plane: np.ndarray
    r: np.ndarray
    t: np.ndarray


def _pose(x: float, y: float, z: float, psi_deg: float, tilt: np.ndarray | None = None):
    r = rotation("z", psi_deg) if tilt is None else rotation("z", psi_deg) @ tilt
    return r, np.array([x, y, z], dtype=np.float64)


def marker_plane(dictionary: str, marker_id: int, side_mm: float, pose: tuple[float, float, float, float],
                 px: int = 240, quiet: float = 0.25, tilt: np.ndarray | None = None) -> Plane:
    """Marker ``marker_id`` (its black square ``side_mm`` wide) with a white quiet zone of
    ``quiet`` sides around it, centred at pose (x, y, z mm, psi deg): flat, x axis at psi."""
    cv2 = require_cv2()
    d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary))
    img = cv2.aruco.generateImageMarker(d, marker_id, px, borderBits=1)
    m = round(px * quiet)
    tex = cv2.copyMakeBorder(img, m, m, m, m, cv2.BORDER_CONSTANT, value=255)
    s = side_mm / px  # mm per texture px; the black square spans texture px edges m - 0.5 .. m + px - 0.5
    to_plane = np.array([[s, 0, -(m - 0.5 + px / 2) * s], [0, -s, (m - 0.5 + px / 2) * s], [0, 0, 1]])
    return Plane(tex, to_plane, *_pose(*pose, tilt))


def charuco_plane(board, r: np.ndarray, t: np.ndarray, px_per_mm: float = 8.0) -> Plane:
    """A cv2.aruco.CharucoBoard at pose (R, t): the board's origin, its top-left corner, at t
    (OpenCV's board frame: x right, y down the printed board, z into it)."""
    cv2 = require_cv2()
    cols, rows = board.getChessboardSize()
    sq = board.getSquareLength()  # mm, as tinydsm.link.calibrate makes boards
    w, h = round(cols * sq * px_per_mm), round(rows * sq * px_per_mm)
    tex = board.generateImage((w, h), marginSize=0, borderBits=1)
    s = 1.0 / px_per_mm
    to_plane = np.array([[s, 0, 0.5 * s], [0, s, 0.5 * s], [0, 0, 1]])
    return Plane(tex, to_plane, r, t)


def render(camera: PinholeCamera, planes: list[Plane], *, background: int = 150, supersample: int = 4,
           blur_px: float = 0.0, noise: float = 0.0, seed: int = 0) -> np.ndarray:
    """The camera's grey frame of ``planes`` (drawn in order) on a uniform background."""
    cv2 = require_cv2()
    w, h = camera.size
    frame = np.full((h, w), float(background), dtype=np.float32)
    k = supersample
    for p in planes:
        # texture px -> camera px: K [r1 r2 t] of the plane in the camera, after to_plane
        r_pc = camera.r @ p.r
        t_pc = camera.r @ p.t + camera.t
        h_tex = camera.k @ np.column_stack([r_pc[:, 0], r_pc[:, 1], t_pc]) @ p.to_plane
        th, tw = p.texture.shape
        corners = np.array([[-0.5, -0.5, 1], [tw - 0.5, -0.5, 1], [tw - 0.5, th - 0.5, 1], [-0.5, th - 0.5, 1]]).T
        uv = h_tex @ corners
        uv = uv[:2] / uv[2]
        x0, y0 = max(int(math.floor(uv[0].min())) - 2, 0), max(int(math.floor(uv[1].min())) - 2, 0)
        x1, y1 = min(int(math.ceil(uv[0].max())) + 3, w), min(int(math.ceil(uv[1].max())) + 3, h)
        if x1 <= x0 or y1 <= y0:
            continue
        # camera px (u, v) -> supersampled crop px: k (u - x0) + (k - 1) / 2, as INTER_AREA averages
        to_crop = np.array([[k, 0, (k - 1) / 2 - k * x0], [0, k, (k - 1) / 2 - k * y0], [0, 0, 1]])
        crop = cv2.resize(frame[y0:y1, x0:x1], ((x1 - x0) * k, (y1 - y0) * k), interpolation=cv2.INTER_NEAREST)
        cv2.warpPerspective(p.texture.astype(np.float32), to_crop @ h_tex, crop.shape[::-1], dst=crop,
                            flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_TRANSPARENT)
        frame[y0:y1, x0:x1] = cv2.resize(crop, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
    if blur_px > 0:
        frame = cv2.GaussianBlur(frame, (0, 0), blur_px)
    if noise > 0:
        frame = frame + np.random.default_rng(seed).normal(0.0, noise, frame.shape).astype(np.float32)
    return np.clip(np.rint(frame), 0, 255).astype(np.uint8)
