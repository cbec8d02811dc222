"""The camera's calibration file, and ChArUco calibration on synthetic renders."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tinydsm.model.errors import UsageError
from tinydsm.link.calibration import CameraCalibration

CAL = CameraCalibration(image_size=(1920, 1080), camera_matrix=((1400.0, 0.0, 959.5), (0.0, 1401.0, 539.5),
                                                                (0.0, 0.0, 1.0)),
                        dist_coeffs=(0.1, -0.2, 0.001, 0.0, 0.05), rms_px=0.31, views=20,
                        board={"kind": "charuco", "squares": [7, 5]})


def test_the_calibration_file_round_trips(tmp_path):
    path = tmp_path / "cal.json"
    CAL.save(path)
    assert CameraCalibration.load(path) == CAL
    assert json.loads(path.read_text())["format"] == "tinydsm-camera-calibration"
    assert not list(tmp_path.glob(".*partial"))


@pytest.mark.parametrize("edit, field", [
    (lambda d: d.update(format="opencv"), "format"),
    (lambda d: d.update(version=2), "version"),
    (lambda d: d.update(image_size=[1920]), "image_size"),
    (lambda d: d.update(image_size=[0, 1080]), "image_size"),
    (lambda d: d.update(camera_matrix=[[1, 0, 0], [0, 1, 0]]), "camera_matrix"),
    (lambda d: d.update(camera_matrix=[[-1, 0, 0], [0, 1, 0], [0, 0, 1]]), "camera_matrix"),
    (lambda d: d.update(camera_matrix=[[1, 0, 0], [0, 1, 0], [0, 0, "x"]]), "camera_matrix"),
    (lambda d: d.update(dist_coeffs=[0, 0, 0]), "dist_coeffs"),
    (lambda d: d.update(rms_px=-1), "rms_px"),
    (lambda d: d.update(views=1.5), "views"),
])
def test_a_bad_field_is_refused_by_name(tmp_path, edit, field):
    data = CAL.to_json()
    edit(data)
    path = tmp_path / "cal.json"
    path.write_text(json.dumps(data))
    with pytest.raises(UsageError) as exc:
        CameraCalibration.load(path)
    assert f": {field}" in str(exc.value)


def test_a_missing_or_foreign_file_is_refused(tmp_path):
    with pytest.raises(UsageError, match="No such file"):
        CameraCalibration.load(tmp_path / "none.json")
    (tmp_path / "x.yml").write_text("%YAML:1.0\n")
    with pytest.raises(UsageError, match="not a JSON calibration"):
        CameraCalibration.load(tmp_path / "x.yml")


def _views(n: int):
    """n renders of the default ChArUco board in front of a known camera, at varied tilts."""
    from tinydsm.link.calibrate import BoardSpec, make_board
    from tinydsm.link.synthetic import PinholeCamera, charuco_plane, render, rotation

    spec = BoardSpec()
    board = make_board(spec)
    cam = PinholeCamera((1280, 720), 1000.0, np.eye(3), np.zeros(3))
    rng = np.random.default_rng(3)
    w, h = (k * spec.square_mm for k in spec.squares)
    frames = []
    for i in range(n):
        r = rotation("x", rng.uniform(-35, 35)) @ rotation("y", rng.uniform(-35, 35)) @ rotation("z", rng.uniform(-20, 20))
        centre = np.array([rng.uniform(-60, 60), rng.uniform(-40, 40), rng.uniform(450, 650)])
        t = centre - r @ np.array([w / 2, h / 2, 0])
        frames.append(render(cam, [charuco_plane(board, r, t)], background=120, noise=1.0, blur_px=0.6, seed=i))
    return cam, frames


def test_charuco_calibration_recovers_a_known_camera_and_its_file_reads_back(tmp_path):
    pytest.importorskip("cv2", reason="OpenCV (the [camera] extra) is not installed")
    from tinydsm.link.calibrate import calibrate

    cam, frames = _views(12)
    cal = calibrate(frames)
    k = np.array(cal.camera_matrix)
    assert cal.views >= 10 and cal.image_size == (1280, 720)
    assert abs(k[0, 0] / 1000.0 - 1) < 0.01 and abs(k[1, 1] / 1000.0 - 1) < 0.01
    assert abs(k[0, 2] - 639.5) < 3 and abs(k[1, 2] - 359.5) < 3
    assert cal.rms_px < 0.5
    cal.save(tmp_path / "cal.json")
    assert CameraCalibration.load(tmp_path / "cal.json") == cal


def test_too_few_views_are_refused():
    pytest.importorskip("cv2", reason="OpenCV (the [camera] extra) is not installed")
    from tinydsm.link.calibrate import calibrate

    _, frames = _views(3)
    with pytest.raises(UsageError, match="at least 8"):
        calibrate(frames)


@pytest.mark.parametrize("stop", [KeyboardInterrupt, OSError])
def test_a_save_stopped_before_its_rename_leaves_the_old_file_and_no_temporary_one(tmp_path, monkeypatch, stop):
    path = tmp_path / "cal.json"
    path.write_text("old\n")

    def replace(src, dst):
        raise stop(28, "No space left on device")

    monkeypatch.setattr("os.replace", replace)
    with pytest.raises(KeyboardInterrupt if stop is KeyboardInterrupt else UsageError):
        CAL.save(path)
    assert [p.name for p in tmp_path.iterdir()] == ["cal.json"] and path.read_text() == "old\n"


@pytest.mark.parametrize("umask", [0o022, 0o077])
def test_a_saved_file_has_the_mode_a_plain_write_gives(tmp_path, umask):
    import os

    old = os.umask(umask)
    try:
        CAL.save(tmp_path / "cal.json")
    finally:
        os.umask(old)
    assert (tmp_path / "cal.json").stat().st_mode & 0o777 == 0o666 & ~umask
