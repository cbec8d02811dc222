"""The ``aruco`` pose source: a camera above the arena tracks the robot's ArUco marker.

OpenCV (``cv2.aruco``) is an optional extra, ``pip install 'tinydsm[camera]'``; this
module imports it only when a tracker is made, and ``require_cv2`` says how to install
it. Conventions (docs/link.md):

* **The arena frame** is right-handed with z up: x, y on the floor, psi counter-clockwise
  seen from above, 0 along +x, as in the model's world. It comes from a **world marker**
  lying flat on the floor (its centre is the origin, its x axis, the printed marker's
  rightward edge, is +x) or, without one, from **the first pose**: the robot's first
  reading is put at ``origin`` (default the arena's centre) with psi 0, in the plane of
  its marker.
* **The robot marker** is flat on top of the robot, centred over its axle, its x axis (the
  printed marker's rightward direction) along the robot's forward direction.
* **The pose** has three degrees of freedom, since the robot rolls on the floor: the
  marker's corners are back-projected onto the plane it moves in (z = its height over
  the world marker) and a rigid 2-D transform is fitted to the marker's square by least
  squares (Kabsch). This uses the plane the floor gives instead of the marker's own,
  much noisier, depth and tilt.

A frame without the robot marker is lost: no pose. So is every frame until the world frame
is fixed: the world marker's pose (or the robot's first pose) is averaged over the first
``world_frames`` frames that show it, then fixed, as the camera is fixed above the arena
and the robot rests until its first frame arrives. An unknown marker height is then
measured the same way: the median of the robot marker's PnP height over as many frames.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Iterator

import numpy as np

from tinydsm.model.errors import UsageError

from . import defaults
from .calibration import CameraCalibration
from .sources import PoseSource, Reading, pose_packet

__all__ = ["require_cv2", "open_camera", "MarkerSetup", "ArucoTracker", "ArucoSource", "INSTALL_HINT", "MAX_CAMERA"]

INSTALL_HINT = "needs OpenCV's aruco module: pip install 'tinydsm[camera]' (opencv-contrib-python-headless)"


def require_cv2(key: str = "--source", value: object = "aruco"):
    """The cv2 module with its aruco part, or a UsageError that says how to install it."""
    try:
        import cv2
    except ImportError:
        raise UsageError(key, value, INSTALL_HINT) from None
    if not hasattr(cv2, "aruco"):
        raise UsageError(key, value, INSTALL_HINT)
    return cv2


#: The largest camera index: OpenCV takes a C int, and crashes on a negative one.
MAX_CAMERA = (1 << 31) - 1


def open_camera(camera: int, key: str = "--camera"):
    """``cv2.VideoCapture(camera)``, opened, or a UsageError naming ``key``: an index that is
    no camera's (a negative one makes OpenCV crash) or a camera that does not open."""
    cv2 = require_cv2(key, camera)
    if not 0 <= camera <= MAX_CAMERA:
        raise UsageError(key, camera, "must be a camera's index, 0 or more (/dev/video0 is 0)")
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)  # a missing camera: our one line only
    cap = cv2.VideoCapture(camera)
    if not cap.isOpened():
        cap.release()
        raise UsageError(key, camera, "cannot be opened (no such camera, or it is in use)")
    return cap


@dataclass(frozen=True, kw_only=True)
class MarkerSetup:
    """The markers the camera sees."""

    dictionary: str = defaults.MARKER_DICTIONARY  #: a cv2.aruco predefined dictionary
    robot_id: int = defaults.MARKER_ID  #: the robot's marker
    robot_mm: float = defaults.MARKER_MM  #: its side: the black square's edge, mm
    world_id: int | None = None  #: the world marker; None: the world frame from the first pose
    world_mm: float = defaults.WORLD_MARKER_MM  #: its side, mm (a large one fixes the frame well: docs/link.md)
    world_pose: tuple[float, float, float] = defaults.WORLD_MARKER_POSE  #: the world marker's place: x, y mm, psi deg
    height_mm: float | None = None  #: robot marker over the world marker's plane; None: measured
    origin: tuple[float, float] = (440.0, 290.0)  #: first-pose mode: where the first pose is put, mm
    world_frames: int = 10  #: frames the world marker's (and height's) estimate averages


def _square(side: float) -> np.ndarray:
    """A marker's corners in its own frame (x right, y up, z out), in ArUco's order:
    top-left, top-right, bottom-right, bottom-left."""
    h = side / 2
    return np.array([[-h, h, 0], [h, h, 0], [h, -h, 0], [-h, -h, 0]], dtype=np.float64)


def _kabsch_2d(model: np.ndarray, seen: np.ndarray) -> tuple[float, float, float]:
    """The rigid transform (x, y, psi deg) that best maps ``model`` points onto ``seen``."""
    mc, sc = model.mean(axis=0), seen.mean(axis=0)
    a, b = model - mc, seen - sc
    angle = math.atan2(float(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])),
                       float(np.sum(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1])))
    c, s = math.cos(angle), math.sin(angle)
    t = sc - np.array([c * mc[0] - s * mc[1], s * mc[0] + c * mc[1]])
    return float(t[0]), float(t[1]), math.degrees(angle)


def refine_edges(gray: np.ndarray, corners: np.ndarray, cv2, bits: int, samples: int = 12,
                 step: float = 0.25) -> np.ndarray | None:
    """The marker's corners as the intersections of its four edges, or None if an edge is not
    found. Each edge is a line fitted (total least squares) through the points where the
    intensity crosses halfway between the black border and the white quiet zone, sampled
    along the edge's normal over half a bit on each side, away from the corners.

    Why: OpenCV's corner refinements find where the corner is drawn; a lens blurs a black
    square's corner inwards (0.2 px at 0.7 px blur, in the synthetic frames), which makes
    the marker look smaller and so farther away. An edge blurs symmetrically, so its
    halfway line does not move (docs/link.md, "Accuracy").
    """
    img = gray.astype(np.float32)
    c = corners.astype(np.float64)
    centre = c.mean(axis=0)
    side = float(np.mean([np.linalg.norm(c[i] - c[(i + 1) % 4]) for i in range(4)]))
    reach = min(max(0.5 * side / bits, 1.5), 6.0)
    offs = np.arange(-reach, reach + 1e-9, step)
    fr = np.linspace(0.15, 0.85, samples)
    lines = []
    for i in range(4):
        a, b = c[i], c[(i + 1) % 4]
        d = (b - a) / np.linalg.norm(b - a)
        n = np.array([-d[1], d[0]])
        if np.dot(n, (a + b) / 2 - centre) < 0:
            n = -n  # outwards: the profile runs from the black border to the quiet zone
        base = a + fr[:, None] * (b - a)
        pts = base[:, None, :] + offs[None, :, None] * n
        prof = cv2.remap(img, pts[..., 0].astype(np.float32), pts[..., 1].astype(np.float32), cv2.INTER_LINEAR)
        found = []
        for k in range(samples):
            p = prof[k]
            lo, hi = p[:2].mean(), p[-2:].mean()
            if hi - lo < 20:  # no contrast: a shadow, a glare, the frame's edge
                continue
            half = (lo + hi) / 2
            up = np.nonzero((p[:-1] < half) & (p[1:] >= half))[0]
            if len(up):
                j = up[0]
                found.append(base[k] + (offs[j] + step * (half - p[j]) / (p[j + 1] - p[j])) * n)
        if len(found) < 3:
            return None
        f = np.array(found)
        m = f.mean(axis=0)
        lines.append((m, np.linalg.svd(f - m)[2][0]))
    out = []
    for i in range(4):
        (p1, d1), (p2, d2) = lines[i - 1], lines[i]
        s = np.linalg.solve(np.column_stack([d1, -d2]), p2 - p1)
        out.append(p1 + s[0] * d1)
    return np.array(out)


def _rot_z(deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


class ArucoTracker:
    """Frame in, robot pose (x mm, y mm, psi deg) in the arena frame out, or None. Stateful
    only in the world frame it fixes from the first frames (see the module's docstring)."""

    def __init__(self, calibration: CameraCalibration, setup: MarkerSetup = MarkerSetup()) -> None:
        cv2 = require_cv2()
        self._cv2, self.calibration, self.setup = cv2, calibration, setup
        name = setup.dictionary
        if not name.startswith("DICT_") or not hasattr(cv2.aruco, name):
            raise UsageError("--dictionary", name, "is not a cv2.aruco dictionary (e.g. DICT_4X4_50)")
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))
        held = dictionary.bytesList.shape[0]  # a marker of another id is never detected: every frame lost
        for key, marker in (("--marker-id", setup.robot_id), ("--world-marker-id", setup.world_id)):
            if marker is not None and not 0 <= marker < held:
                raise UsageError(key, marker, f"is no marker of {name} (its ids are 0 to {held - 1})")
        if setup.world_id == setup.robot_id:
            raise UsageError("--world-marker-id", setup.world_id, "is the robot's marker (--marker-id): the world "
                                                                  "marker lies on the floor, another id")
        self._detector = cv2.aruco.ArucoDetector(dictionary, params)
        self._bits = int(dictionary.markerSize)
        self._k = np.array(calibration.camera_matrix, dtype=np.float64)
        self._d = np.array(calibration.dist_coeffs, dtype=np.float64)
        self._robot_square = _square(setup.robot_mm)
        self._world: tuple[np.ndarray, np.ndarray] | None = None  # world -> camera: R, t
        self._world_samples: list[tuple[np.ndarray, np.ndarray]] = []
        self._height_samples: list[float] = []
        self._height = setup.height_mm

    # -- geometry ---------------------------------------------------------------------------

    def _pnp(self, corners: np.ndarray, square: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The marker's frame -> camera (R, t) from its four corners."""
        cv2 = self._cv2
        ok, rvec, tvec = cv2.solvePnP(square, corners.reshape(4, 1, 2), self._k, self._d,
                                      flags=cv2.SOLVEPNP_IPPE_SQUARE)
        if not ok:
            raise ValueError("solvePnP failed")
        return cv2.Rodrigues(rvec)[0], tvec.reshape(3)

    def _on_plane(self, corners: np.ndarray, z: float) -> np.ndarray:
        """Back-project image points onto the world plane at height z: (n, 2) mm."""
        r, t = self._world  # type: ignore[misc]
        rays = self._cv2.undistortPoints(corners.reshape(-1, 1, 2), self._k, self._d).reshape(-1, 2)
        centre = -r.T @ t
        dirs = (r.T @ np.column_stack([rays, np.ones(len(rays))]).T).T
        lam = (z - centre[2]) / dirs[:, 2]
        return centre[:2] + lam[:, None] * dirs[:, :2]

    def _fix_world(self, r: np.ndarray, t: np.ndarray) -> bool:
        """Average the first world_frames estimates of world -> camera; True once fixed."""
        self._world_samples.append((r, t))
        if len(self._world_samples) < self.setup.world_frames:
            return False
        rs = sum(s[0] for s in self._world_samples)
        u, _, vt = np.linalg.svd(rs)  # the rotation nearest the mean (chordal L2 mean)
        rot = u @ vt
        if np.linalg.det(rot) < 0:
            rot = u @ np.diag([1, 1, -1]) @ vt
        self._world = (rot, np.mean([s[1] for s in self._world_samples], axis=0))
        return True

    # -- one frame --------------------------------------------------------------------------

    def detect(self, image: np.ndarray, refine: bool = True) -> dict[int, np.ndarray]:
        """The corners (4 x 2, px) of every marker of the dictionary in ``image``, by id:
        edge-refined (a marker whose edges are not all found is left out), or as OpenCV's
        sub-pixel corner refinement gives them (``refine=False``: for the accuracy bench)."""
        corners, ids, _ = self._detector.detectMarkers(image)
        if ids is None:
            return {}
        if not refine:
            return {int(i): c.reshape(4, 2).astype(np.float64) for i, c in zip(ids.ravel(), corners)}
        gray = image if image.ndim == 2 else self._cv2.cvtColor(image, self._cv2.COLOR_BGR2GRAY)
        out = {}
        for i, c in zip(ids.ravel(), corners):
            refined = refine_edges(gray, c.reshape(4, 2), self._cv2, self._bits + 2)
            if refined is not None:
                out[int(i)] = refined
        return out

    def pose(self, image: np.ndarray) -> tuple[float, float, float] | None:
        """The robot's (x mm, y mm, psi deg) in ``image``, or None (marker unseen, or the world
        frame not fixed yet)."""
        try:
            return self._pose(image)
        except (ValueError, np.linalg.LinAlgError, self._cv2.error):  # degenerate: no pose, never a guess
            return None

    def _pose(self, image: np.ndarray) -> tuple[float, float, float] | None:
        s = self.setup
        seen = self.detect(image)
        if s.world_id is not None and self._world is None and s.world_id in seen:
            r, t = self._pnp(seen[s.world_id], _square(s.world_mm))
            # arena -> marker: the marker lies at world_pose; world -> camera = marker -> camera after it
            rz = _rot_z(s.world_pose[2])
            off = np.array([s.world_pose[0], s.world_pose[1], 0.0])
            self._fix_world(r @ rz.T, t - r @ rz.T @ off)
        robot = seen.get(s.robot_id)
        if robot is None:
            return None
        if self._world is None:
            if s.world_id is not None:
                return None
            r, t = self._pnp(robot, self._robot_square)  # first pose: its frame, moved to origin
            off = np.array([s.origin[0], s.origin[1], 0.0])
            self._height = 0.0
            if not self._fix_world(r, t - r @ off):
                return None
        if self._height is None:
            r, t = self._pnp(robot, self._robot_square)
            rw, tw = self._world
            self._height_samples.append(float((rw.T @ (t - tw))[2]))
            if len(self._height_samples) < s.world_frames:
                return None
            self._height = float(np.median(self._height_samples))
        x, y, psi = _kabsch_2d(self._robot_square[:, :2], self._on_plane(robot, self._height))
        return x, y, psi

    @property
    def height_mm(self) -> float | None:
        """The robot marker's plane over the world frame's, once known."""
        return self._height


class ArucoSource(PoseSource):
    """A camera (``cv2.VideoCapture(index)``) and an ArucoTracker: one reading per frame, at
    the camera's own rate; a frame without a pose is lost."""

    name = "aruco"
    live = True

    def __init__(self, camera: int, calibration: CameraCalibration, setup: MarkerSetup = MarkerSetup(),
                 capture=None) -> None:
        self.tracker = ArucoTracker(calibration, setup)
        self._cap = capture if capture is not None else open_camera(camera)
        if not self._cap.isOpened():
            raise UsageError("--camera", camera, "cannot be opened (no such camera, or it is in use)")
        w, h = calibration.image_size
        ok, frame = self._cap.read()
        if not ok or frame is None:
            self._cap.release()
            raise UsageError("--camera", camera, "opened but gives no frame")
        if (frame.shape[1], frame.shape[0]) != (w, h):
            self._cap.release()
            raise UsageError("--calibration", f"{w}x{h}", f"was made for {w}x{h} px frames; camera {camera} "
                                                          f"gives {frame.shape[1]}x{frame.shape[0]}")
        self._first = frame
        self._seq = 0

    def readings(self) -> Iterator[Reading]:
        t0 = time.monotonic()
        frame = self._first
        while True:
            t_ms = round((time.monotonic() - t0) * 1000)
            pose = self.tracker.pose(frame)
            packet = None if pose is None else pose_packet(*pose, self._seq)
            if packet is not None:
                self._seq += 1
            yield Reading(t_ms, packet)
            ok, frame = self._cap.read()
            if not ok or frame is None:
                return  # the camera stopped: the link reports it

    def close(self) -> None:
        self._cap.release()
