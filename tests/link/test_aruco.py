"""The aruco source: its accuracy on synthetic frames, lost frames, and its refusals."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from tinydsm.model.errors import UsageError

from tests.bench_module import load_bench


def _bench():
    return load_bench("bench_aruco")


def test_without_opencv_the_source_says_how_to_install_it(monkeypatch):
    from tinydsm.link.aruco import require_cv2

    monkeypatch.setitem(sys.modules, "cv2", None)  # import cv2 now raises ImportError
    with pytest.raises(UsageError) as exc:
        require_cv2()
    assert "pip install 'tinydsm[camera]'" in str(exc.value) and "--source = 'aruco'" in str(exc.value)


cv2 = pytest.importorskip("cv2", reason="OpenCV (the [camera] extra) is not installed")


@pytest.mark.parametrize("condition", [1, 2])
def test_a_synthetic_sequence_is_tracked_within_1_mm_and_1_degree(condition):
    """Acceptance: at the working distance (1 m above the 880 x 580 mm arena), the bench's
    setup, a short run of its sequence, with the world marker."""
    bench = _bench()
    _, blur, noise = bench.CONDITIONS[condition]
    res = bench.measure(12, blur, noise)
    assert res["lost"]["world"] == 0
    e = res["world"]
    assert e[:, 0].max() <= 1.0 and e[:, 1].max() <= 1.0


def test_the_first_pose_mode_puts_the_first_reading_at_the_origin():
    from tinydsm.link.aruco import ArucoTracker, MarkerSetup
    from tinydsm.link.synthetic import marker_plane, overhead_camera, render

    cam = overhead_camera()
    tracker = ArucoTracker(cam.calibration(), MarkerSetup(robot_id=3, world_frames=2))
    frame = render(cam, [marker_plane("DICT_4X4_50", 3, 25.0, (300.0, 200.0, 30.0, 40.0))])
    assert tracker.pose(frame) is None  # the first of the two frames that fix the world
    x, y, psi = tracker.pose(frame)
    assert abs(x - 440.0) < 0.5 and abs(y - 290.0) < 0.5 and abs(psi) < 0.5
    moved = render(cam, [marker_plane("DICT_4X4_50", 3, 25.0, (300.0, 250.0, 30.0, 130.0))])
    x, y, psi = tracker.pose(moved)  # 50 mm from the first pose, turned by 90 deg
    assert abs(psi - 90.0) < 0.5
    assert abs(np.hypot(x - 440.0, y - 290.0) - 50.0) < 0.5


class _Capture:
    def __init__(self, frames, opened=True):
        self.frames, self.opened, self.released = list(frames), opened, False

    def isOpened(self):
        return self.opened

    def read(self):
        return (True, self.frames.pop(0)) if self.frames else (False, None)

    def release(self):
        self.released = True


def test_a_frame_without_the_marker_is_lost_never_a_stale_pose():
    from tinydsm.link.aruco import ArucoSource, MarkerSetup
    from tinydsm.link.synthetic import marker_plane, overhead_camera, render

    cam = overhead_camera()
    seen = render(cam, [marker_plane("DICT_4X4_50", 0, 25.0, (440.0, 290.0, 30.0, 0.0))])
    empty = render(cam, [])
    src = ArucoSource(0, cam.calibration(), MarkerSetup(world_frames=1), capture=_Capture([seen, empty, seen]))
    got = list(src.readings())
    assert [r.packet is None for r in got] == [False, True, False]
    assert [r.packet.seq for r in got if r.packet] == [0, 1]  # a lost frame takes no packet number
    src.close()


def test_a_camera_that_does_not_open_or_gives_another_size_is_refused():
    from tinydsm.link.aruco import ArucoSource
    from tinydsm.link.synthetic import overhead_camera

    cal = overhead_camera().calibration()
    with pytest.raises(UsageError, match="--camera = 4: cannot be opened"):
        ArucoSource(4, cal, capture=_Capture([], opened=False))
    cap = _Capture([np.zeros((480, 640), np.uint8)])
    with pytest.raises(UsageError, match="made for 1920x1080 px frames; camera 0 gives 640x480"):
        ArucoSource(0, cal, capture=cap)
    assert cap.released
    with pytest.raises(UsageError, match="gives no frame"):
        ArucoSource(0, cal, capture=_Capture([]))


def test_a_marker_the_tracker_could_never_see_is_refused():
    """An id outside the dictionary is never detected (every frame would be lost, silently),
    and a world marker that is the robot's own would fix the arena to the robot."""
    from tinydsm.link.aruco import ArucoTracker, MarkerSetup
    from tinydsm.link.synthetic import overhead_camera

    cal = overhead_camera().calibration()
    for setup, match in ((MarkerSetup(robot_id=50), r"--marker-id = 50: is no marker of DICT_4X4_50 \(its ids are 0 "
                                                    r"to 49\)"),
                         (MarkerSetup(robot_id=-1), "--marker-id = -1: is no marker"),
                         (MarkerSetup(dictionary="DICT_6X6_250", world_id=250),
                          "--world-marker-id = 250: is no marker"),
                         (MarkerSetup(robot_id=3, world_id=3), "--world-marker-id = 3: is the robot's marker")):
        with pytest.raises(UsageError, match=match):
            ArucoTracker(cal, setup)
    ArucoTracker(cal, MarkerSetup(dictionary="DICT_6X6_250", robot_id=249, world_id=0))
