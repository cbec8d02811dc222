"""``tinydsm link`` end to end against the fake firmware, and its refusals."""

from __future__ import annotations

import functools
import json
import sys
from pathlib import Path

import pytest
import serial

from tinydsm.cli import main
from tinydsm.config.experiment import ExperimentConfig
from tinydsm.config.robot import load_robot
from tinydsm.experiments.development import Development
from tinydsm.link import session as session_mod

from .fake_firmware import FakeFirmware

ROBOT = load_robot(None)


@pytest.fixture
def fast(monkeypatch):
    """The fake firmware's taus take no time: so does the host's wait for them."""
    monkeypatch.setattr(session_mod, "LinkSettings",
                        functools.partial(session_mod.LinkSettings, tau_scale=0.0, resend_ms=5000, boot_s=5.0))


def _ports(path: str) -> list[str]:
    """--port and --log-port on one pty: the built-in robot's firmware logs on USB
    ([firmware] log = "usb"), and the fake firmware writes its log where it reads the frames."""
    return ["--port", path, "--log-port", path]


def _rows(path):
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_link_sim_writes_what_run_writes(tmp_path, capsys, fast):
    out = tmp_path / "out"
    with FakeFirmware(ROBOT) as fw:
        rc = main(["link", *_ports(fw.path), "--source", "sim", "--minutes", "0.5", "--rate", "0",
                   "--settle-ms", "0", "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    text = capsys.readouterr().out
    assert "tinydsm link: robot millirobot" in text and "frames sent" in text
    want = list(Development(ROBOT, ExperimentConfig(minutes=0.5, seed=1)).rows())
    assert _rows(out / "trace.jsonl") == json.loads(json.dumps(want))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] == len(want) and summary["link"]["end"] == "time"
    assert summary["link"]["frames_accepted"] == summary["link"]["frames_sent"] > 0
    assert (out / "development.png").stat().st_size > 10_000


def test_link_replay_of_a_run_makes_the_firmware_repeat_it(tmp_path, capsys, fast):
    """A run's trace, replayed into a firmware of the same seed, gives the run's decisions and
    images, step for step (only the world's fields, unknown to a replay, differ)."""
    assert main(["run", "--minutes", "0.4", "--out", str(tmp_path / "run")]) == 0
    run_rows = _rows(tmp_path / "run" / "trace.jsonl")
    with FakeFirmware(ROBOT) as fw:
        rc = main(["link", *_ports(fw.path), "--source", "replay", "--file", str(tmp_path / "run" / "trace.jsonl"),
                   "--rate", "0", "--settle-ms", "0", "--minutes", "60", "--out", str(tmp_path / "link")])
    assert rc == 0, capsys.readouterr().err
    rows = _rows(tmp_path / "link" / "trace.jsonl")
    assert json.loads((tmp_path / "link" / "summary.json").read_text())["link"]["end"] == "ended"
    # the replay ends on the last run step's last packet; the firmware's next step gets none
    assert len(rows) == len(run_rows)
    for r, w in zip(rows, run_rows):
        assert (r["step"], r["selected"], r["packets"], r["motor"], r["image"], r["skills"]) == \
            (w["step"], w["selected"], w["packets"], w["motor"], w["image"], w["skills"])
        assert r["true_pose"] is None and r["payload_g"] is None


def test_ctrl_c_sends_nothing_more_says_so_and_writes_nothing(tmp_path, capsys, fast, monkeypatch):
    from tinydsm.link.sim import SimSource

    base = SimSource.readings

    def interrupted(self):
        for i, reading in enumerate(base(self)):
            if i == 5:
                raise KeyboardInterrupt
            yield reading

    monkeypatch.setattr(SimSource, "readings", interrupted)
    out = tmp_path / "out"
    with FakeFirmware(ROBOT) as fw:
        rc = main(["link", *_ports(fw.path), "--source", "sim", "--rate", "0", "--out", str(out)])
        sent = fw.counts["frames_ok"]
    assert rc == 130
    err = capsys.readouterr()
    assert "stopped sending; the firmware stops the motors after its link timeout (1000 ms)" in err.out
    assert "interrupted; nothing written" in err.err
    assert sent == 5 and not out.exists() and not list(tmp_path.iterdir())


def test_a_firmware_that_stops_answering_keeps_what_it_did(tmp_path, capsys, fast, monkeypatch):
    monkeypatch.setattr(session_mod, "LinkSettings", functools.partial(
        session_mod.LinkSettings, tau_scale=0.0, resend_ms=5000, quiet_s=0.5))
    with FakeFirmware(ROBOT, silent_after=4) as fw:
        rc = main(["link", *_ports(fw.path), "--source", "sim", "--rate", "0", "--out", str(tmp_path / "o")])
    assert rc == 1
    assert "the firmware stopped answering after step 3" in capsys.readouterr().out
    assert len(_rows(tmp_path / "o" / "trace.jsonl")) == 4
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["link"]["end"] == "silent"


@pytest.mark.parametrize("line, end, said", [
    (None, "restarted", "the firmware restarted after step 3 (a 'tinydsm' line): its DSM state is lost"),
    ("error step=4 call=2 code=72", "halted", "the firmware halted at step 4: call 2 (dsm_step) returned code 72"),
])
def test_a_firmware_that_restarts_or_halts_keeps_what_it_did(tmp_path, capsys, fast, line, end, said):
    from tinydsm.codegen.pico import budget_line

    with FakeFirmware(ROBOT, after_step=(3, line or budget_line(ROBOT))) as fw:
        rc = main(["link", *_ports(fw.path), "--source", "sim", "--rate", "0", "--out", str(tmp_path / "o")])
    out = capsys.readouterr()
    assert rc == 1, out.err
    assert f"tinydsm link: {said}" in out.out
    assert len(_rows(tmp_path / "o" / "trace.jsonl")) == 4
    link = json.loads((tmp_path / "o" / "summary.json").read_text())["link"]
    assert (link["end"], link["why"]) == (end, said)


def test_a_port_that_goes_away_keeps_what_it_did(tmp_path, capsys, fast):
    """A USB adapter pulled out mid-session: one line saying so, the steps before it written."""
    with FakeFirmware(ROBOT, unplug_after=3) as fw:
        rc = main(["link", *_ports(fw.path), "--source", "sim", "--rate", "0", "--out", str(tmp_path / "o")])
    out = capsys.readouterr()
    assert rc == 1, out.err
    assert "Traceback" not in out.err
    assert f"tinydsm link: --port {fw.path} failed after step 3" in out.out and "was it unplugged?" in out.out
    assert len(_rows(tmp_path / "o" / "trace.jsonl")) == 4
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["link"]["end"] == "port-lost"


def test_a_session_in_which_every_step_timed_out_is_a_result_exit_1(tmp_path, capsys, fast, monkeypatch):
    """The robot out of the camera's view for all of --minutes: every attempt ends in a
    timeout line. Like tinydsm hil's run in which no step completed: one line, exit 1 (a
    result, not bad input), nothing written."""
    import time

    from tinydsm.link.sim import SimSource
    from tinydsm.link.sources import Reading

    def out_of_view(self):
        while True:
            time.sleep(0.01)
            yield Reading(0, None)

    monkeypatch.setattr(SimSource, "readings", out_of_view)
    monkeypatch.setattr(SimSource, "clock_ms", lambda self: None)  # the wall's clock, as a camera's
    with FakeFirmware(ROBOT, link_timeout_ms=200) as fw:
        rc = main(["link", *_ports(fw.path), "--source", "sim", "--minutes", "0.02", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 1 and len(err.splitlines()) == 1, err
    assert err.startswith("tinydsm link: no step completed in 0.02 min: the firmware printed no step line, only ")
    assert "timeout lines (0 frames sent, 0 accepted, 0 rejected, " in err and err.endswith("lost); nothing written\n")
    assert not (tmp_path / "o").exists() and not list(tmp_path.iterdir())


def test_frames_the_firmware_rejects_every_one_of_ask_for_the_baud(tmp_path, capsys, fast, monkeypatch):
    """Frames sent and every one bad (what a radio at another baud gives the firmware): the
    line that no step completed asks whether --baud and --port are the firmware's."""
    from tinydsm.protocol.frame import encode_frame

    def garbled(*packet):
        frame = bytearray(encode_frame(*packet))
        frame[3] ^= 0x55  # a byte the CRC does not match
        return bytes(frame)

    monkeypatch.setattr(session_mod, "encode_frame", garbled)
    with FakeFirmware(ROBOT, link_timeout_ms=200) as fw:
        rc = main(["link", *_ports(fw.path), "--source", "sim", "--rate", "20", "--minutes", "0.02",
                   "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 1 and len(err.splitlines()) == 1, err
    assert " 0 accepted, " in err and " 0 rejected" not in err
    assert err.endswith("readings lost): is --baud the firmware's, and --port its radio?; nothing written\n")


def test_a_firmware_of_another_seed_diverges_at_once(tmp_path, capsys, fast):
    with FakeFirmware(ROBOT, seed=2) as fw:
        rc = main(["link", *_ports(fw.path), "--source", "sim", "--rate", "0", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and "no step completed: step 0: the firmware's" in err and len(err.splitlines()) == 1
    assert err.endswith("(a firmware of another --seed than 1, or of another config?)\n")
    assert not (tmp_path / "o").exists()


def _one_line(capsys, *argv):
    rc = main(["link", *argv])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.splitlines()) == 1, err
    return err


def test_bad_ports_and_bauds_are_one_line(tmp_path, capsys):
    none = str(tmp_path / "ttyNONE")
    assert "does not exist" in _one_line(capsys, "--source", "sim", *_ports(none))
    assert "--baud = 1234: must be one of" in _one_line(capsys, "--source", "sim", *_ports("x"), "--baud", "1234")
    with FakeFirmware(ROBOT) as fw:
        held = serial.Serial(fw.path, 115200, exclusive=True)
        assert "is busy" in _one_line(capsys, "--source", "sim", *_ports(fw.path))
        held.close()
    assert "is not a serial port" in _one_line(capsys, "--source", "sim", *_ports(str(tmp_path)))
    (tmp_path / "file").write_text("")
    assert "is not a serial port" in _one_line(capsys, "--source", "sim", *_ports(str(tmp_path / "file")))
    assert not list(tmp_path.glob(".*partial"))


def test_a_config_whose_firmware_prints_no_log_is_refused_before_the_port(tmp_path, capsys):
    """[firmware] log = "none": the firmware prints nothing for the link to follow, so it is
    refused at once, not after waiting 10 s for a budget line that never comes."""
    examples = Path(__file__).resolve().parents[2] / "examples"
    config = tmp_path / "quiet.toml"
    config.write_text((examples / "led-and-motors.toml").read_text() + '\n[firmware]\nlog = "none"\n')
    err = _one_line(capsys, "--config", str(config), "--source", "sim", "--port", str(tmp_path / "ttyNONE"))
    assert "firmware.log = 'none': the firmware prints no log" in err and "does not exist" not in err


def test_ports_not_where_the_firmware_logs_are_refused_before_they_open(tmp_path, capsys):
    """log = "usb" (the default) prints on the board's USB port: without --log-port the host
    would wait 10 s for a budget line on the radio. log = "link" prints on --port: a
    --log-port beside it would never see a line."""
    none = str(tmp_path / "ttyNONE")
    err = _one_line(capsys, "--source", "sim", "--port", none)
    assert "--log-port: required: [firmware] log = \"usb\" prints the log on the board's USB port" in err
    config = tmp_path / "link.toml"
    config.write_text((Path(__file__).resolve().parents[2] / "examples" / "led-and-motors.toml").read_text()
                      + '\n[firmware]\nlog = "link"\n')
    err = _one_line(capsys, "--config", str(config), "--source", "sim", "--port", none, "--log-port", "/dev/ttyACM0")
    assert "--log-port = '/dev/ttyACM0': [firmware] log = \"link\" prints the log on --port" in err
    assert "does not exist" in _one_line(capsys, "--config", str(config), "--source", "sim", "--port", none)
    assert not list(tmp_path.glob(".*partial")) and not (tmp_path / "out").exists()


@pytest.mark.parametrize("source, option, value, goes", [
    ("sim", "--file", "t.csv", "replay"), ("replay", "--calibration", "cal.json", "aruco"),
    ("aruco", "--rate", "10", "replay or sim"), ("sim", "--world-marker-id", "1", "aruco"),
    ("replay", "--marker-height-mm", "12", "aruco")])
def test_an_option_of_another_source_is_refused_not_ignored(tmp_path, capsys, source, option, value, goes):
    """A --file beside --source sim would replay nothing; the camera paces itself (--rate): each
    is refused naming the source it goes with, before the port, the file or the camera is opened."""
    err = _one_line(capsys, "--source", source, option, value, "--port", "p", "--out", str(tmp_path / "out"))
    assert f"{option} = " in err and f"goes with --source {goes} only" in err, err
    assert list(tmp_path.iterdir()) == []


def test_a_bad_emulator_option_is_one_line(tmp_path, capsys):
    out = str(tmp_path / "out")
    (tmp_path / "t.csv").write_text("0,1,2,3\n")
    assert "--emulator = 'x': goes with --source sim only" in _one_line(
        capsys, "--source", "replay", "--file", str(tmp_path / "t.csv"), "--emulator", "x", "--port", "p", "--out", out)
    assert "--rate = 0: must be in [1, 500] frames/s (a 21-byte frame takes 1.82 ms at the config's 115,200 " \
           "baud)" in _one_line(capsys, "--source", "sim", "--emulator", "x", "--rate", "0", "--port", "p", "--out", out)
    assert "--rate = 2.5: with --emulator, must be a whole number of frames/s" in _one_line(
        capsys, "--source", "sim", "--emulator", "x", "--rate", "2.5", "--port", "p", "--out", out)
    slow = tmp_path / "slow.toml"  # hil's bound: what the config's baud carries
    slow.write_text((Path(__file__).resolve().parents[2] / "examples" / "led-and-motors.toml").read_text()
                    + "\n[pins]\nbaud = 9600\n")
    assert "--rate = 100: must be in [1, 45] frames/s (a 21-byte frame takes 21.87 ms at the config's 9,600 baud)" \
        in _one_line(capsys, "--config", str(slow), "--source", "sim", "--emulator", "x", "--rate", "100", "--port",
                     "p", "--out", out)
    assert "--log-port = 'q': an emulated board's log is on its link" in _one_line(
        capsys, "--source", "sim", "--emulator", "x", "--log-port", "q", "--port", "p", "--out", out)
    assert f"--emulator = '{tmp_path}/none': is no emulated board's side channel" in _one_line(
        capsys, "--source", "sim", "--emulator", str(tmp_path / "none"), "--port", "p", "--out", out)
    assert not (tmp_path / "out").exists() and not list(tmp_path.glob(".*partial"))


def test_sources_are_checked_before_the_port_is_opened(tmp_path, capsys, monkeypatch):
    assert "--source: required" in _one_line(capsys, *_ports("x"))
    assert "--source = 'cam'" in _one_line(capsys, *_ports("x"), "--source", "cam")
    assert "--file: required" in _one_line(capsys, *_ports("x"), "--source", "replay")
    (tmp_path / "p.csv").write_text("0,1,2,3\n0.1,1,x,3\n")
    assert "line 2, y" in _one_line(capsys, *_ports("x"), "--source", "replay", "--file", str(tmp_path / "p.csv"))
    monkeypatch.setitem(sys.modules, "cv2", None)
    err = _one_line(capsys, *_ports("x"), "--source", "aruco")
    assert "pip install 'tinydsm[camera]'" in err


def test_a_camera_that_does_not_open_is_one_line(tmp_path, capsys):
    pytest.importorskip("cv2", reason="OpenCV (the [camera] extra) is not installed")
    from tinydsm.link.synthetic import overhead_camera

    overhead_camera().calibration().save(tmp_path / "cal.json")
    err = _one_line(capsys, *_ports("x"), "--source", "aruco", "--camera", "97", "--calibration",
                    str(tmp_path / "cal.json"), "--out", str(tmp_path / "o"))
    assert "--camera = 97: cannot be opened" in err
    assert "--calibration: required" in _one_line(capsys, *_ports("x"), "--source", "aruco")
    # OpenCV crashes (SIGSEGV) on a negative index and raises on one beyond a C int: refused first
    for index in ("-1", str(1 << 40)):
        assert f"--camera = {index}: must be a camera's index, 0 or more" in _one_line(
            capsys, *_ports("x"), "--source", "aruco", "--camera", index, "--calibration", str(tmp_path / "cal.json"),
            "--out", str(tmp_path / "o"))
        assert f"--camera = {index}: must be a camera's index" in _one_line(
            capsys, "calibrate", "--camera", index, "-o", str(tmp_path / "cam.json"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cal.json"]


@pytest.mark.parametrize("flag, value, said", [
    ("--world-marker-at", "1,2,nan", "must be X,Y,PSI (mm, mm, deg), three finite numbers"),
    ("--world-marker-at", "inf,2,3", "must be X,Y,PSI (mm, mm, deg), three finite numbers"),
    ("--marker-height-mm", "nan", "must be a finite number (mm)"),
    ("--marker-height-mm", "-1", "must be positive"),
    ("--marker-height-mm", "0", "must be positive"),
    ("--marker-mm", "inf", "must be a finite number (mm)"),
    ("--world-marker-mm", "nan", "must be a finite number (mm)"),
    ("--marker-id", "50", "is no marker of DICT_4X4_50 (its ids are 0 to 49)"),
    ("--world-marker-id", "0", "is the robot's marker (--marker-id)"),
    ("--marker-height-mm", "12", "goes with --world-marker-id only"),  # the first pose's plane: height 0
])
def test_a_marker_setup_the_camera_could_not_track_is_one_line(tmp_path, capsys, flag, value, said):
    """A NaN or an infinity would make every pose NaN (every frame lost), a marker outside the
    dictionary is never seen: refused before the camera or the port is opened."""
    pytest.importorskip("cv2", reason="OpenCV (the [camera] extra) is not installed")
    from tinydsm.link.synthetic import overhead_camera

    overhead_camera().calibration().save(tmp_path / "cal.json")
    none = str(tmp_path / "ttyNONE")
    err = _one_line(capsys, *_ports(none), "--source", "aruco", "--camera", "97",
                    "--calibration", str(tmp_path / "cal.json"), flag, value, "--out", str(tmp_path / "o"))
    assert f"{flag} = " in err and said in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cal.json"]


def test_link_calibrate_from_images_and_the_printed_board(tmp_path, capsys):
    cv2 = pytest.importorskip("cv2", reason="OpenCV (the [camera] extra) is not installed")
    from .test_calibration import _views

    _, frames = _views(10)
    (tmp_path / "views").mkdir()
    for i, f in enumerate(frames):
        cv2.imwrite(str(tmp_path / "views" / f"{i:02}.png"), f)
    assert main(["link", "calibrate", "--images", str(tmp_path / "views"), "-o", str(tmp_path / "cam.json")]) == 0
    assert "reprojection error" in capsys.readouterr().out
    from tinydsm.link.calibration import CameraCalibration

    assert CameraCalibration.load(tmp_path / "cam.json").views >= 8
    assert main(["link", "calibrate", "--print-board", str(tmp_path / "board.png")]) == 0
    assert cv2.imread(str(tmp_path / "board.png")).shape[:2] == (1700, 2300)
    assert "--camera = 97: cannot be opened" in _one_line(capsys, "calibrate", "--camera", "97")
    assert "--squares = '7'" in _one_line(capsys, "calibrate", "--squares", "7")
    # an empty path is no path: not the camera (nor the images of the current folder), not a calibration
    assert "--images = '': is not a folder" in _one_line(capsys, "calibrate", "--camera", "97", "--images", "",
                                                          "-o", str(tmp_path / "cam2.json"))
    assert "--print-board = '': must name a file" in _one_line(capsys, "calibrate", "--camera", "97",
                                                                "--print-board", "")
    assert not (tmp_path / "cam2.json").exists()


def test_link_calibrate_refuses_a_board_it_cannot_make(tmp_path, capsys):
    """A board with more markers than its dictionary, one too large to print, a board file
    OpenCV has no writer for: one line each, not OpenCV's traceback (or its memory error)."""
    pytest.importorskip("cv2", reason="OpenCV (the [camera] extra) is not installed")
    board = str(tmp_path / "board.png")
    assert "--squares = '30x30': has 450 markers; DICT_5X5_100 holds 100" in _one_line(
        capsys, "calibrate", "--squares", "30x30", "--print-board", board)
    assert "--squares = '99999x99999'" in _one_line(capsys, "calibrate", "--squares", "99999x99999", "--print-board",
                                                    board)
    big = _one_line(capsys, "calibrate", "--square-mm", "1e6", "--marker-mm", "10", "--print-board", board)
    assert "--square-mm = 1000000.0: the board would be 7000000 x 5000000 mm; --print-board draws at most 1200 mm" in big
    assert f"--print-board = '{tmp_path}/board.txt': cannot be written (a .png path?)" in _one_line(
        capsys, "calibrate", "--print-board", str(tmp_path / "board.txt"))
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_link_calibrate_checks_its_file_before_the_camera_is_opened(tmp_path, capsys):
    """Taking the views takes minutes of showing the board: a calibration file that cannot be
    written is refused before the camera is opened, and an existing file is left as it was."""
    pytest.importorskip("cv2", reason="OpenCV (the [camera] extra) is not installed")
    err = _one_line(capsys, "calibrate", "--camera", "97", "-o", str(tmp_path / "none" / "cam.json"))
    assert f"--out = '{tmp_path}/none/cam.json': cannot be written (No such file" in err and "--camera" not in err
    assert "Is a directory" in _one_line(capsys, "calibrate", "--camera", "97", "-o", str(tmp_path))
    assert "--out = '': must name a file" in _one_line(capsys, "calibrate", "--camera", "97", "-o", "")
    (tmp_path / "cam.json").write_text("old")
    assert "--camera = 97: cannot be opened" in _one_line(capsys, "calibrate", "--camera", "97", "-o",
                                                          str(tmp_path / "cam.json"))
    assert [p.name for p in tmp_path.iterdir()] == ["cam.json"] and (tmp_path / "cam.json").read_text() == "old"
    # fewer views than a calibration needs: refused before they are shown, not after
    assert "--views = 5: must be at least 8" in _one_line(capsys, "calibrate", "--camera", "97", "--views", "5",
                                                        "-o", str(tmp_path / "cam.json"))


@pytest.mark.parametrize("before", [["--source", "sim"], ["--camera", "2"], ["--marker-mm", "22"], ["--out", "o"]])
def test_an_option_of_link_before_calibrate_is_refused_not_ignored(tmp_path, capsys, before):
    """Before the word calibrate an option is link's: calibrate has its own --camera, --marker-mm,
    --dictionary and --out, and would take its default (the value given equal to it or not)."""
    board = tmp_path / "board.png"
    err = _one_line(capsys, *before, "calibrate", "--print-board", str(board))
    assert err.startswith(f"tinydsm link: error: {before[0]} = ") and "given before calibrate" in err, err
    assert not board.exists()


def test_a_port_the_user_may_not_open_is_one_line():
    """Root opens any port: run as nobody (setpriv) to see the permission error."""
    import os
    import shutil
    import subprocess
    import tempfile
    from pathlib import Path

    if os.geteuid() != 0 or shutil.which("setpriv") is None:
        pytest.skip("needs root and setpriv to run the case as an unprivileged user")
    master, slave = os.openpty()
    try:
        path = os.ttyname(slave)  # mode 0600, root's
        home = Path(tempfile.mkdtemp(prefix="tinydsm-link-"))  # pytest's tmp_path is root's alone
        home.chmod(0o777)
        out = home / "out"
        env = dict(os.environ, HOME=str(home), MPLCONFIGDIR=str(home))
        r = subprocess.run(["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", sys.executable, "-m",
                            "tinydsm", "link", "--source", "sim", *_ports(path), "--out", str(out)],
                           capture_output=True, text=True, cwd=Path(__file__).resolve().parents[2], env=env)
    finally:
        os.close(master)
        os.close(slave)
    written = out.exists()
    shutil.rmtree(home)
    assert r.returncode == 2 and r.stderr.splitlines() == [
        f"tinydsm link: error: --port = '{path}': cannot be opened: permission denied (add yourself to the dialout group)"]
    assert not written


@pytest.mark.slow
def test_link_sim_drives_the_generated_sdk_firmware_in_rp2040js_in_lockstep(tmp_path, capsys):
    """The real firmware (the Pico SDK build, log on the link) in an emulated RP2040 behind a
    pseudo-terminal: tinydsm link --source sim develops the robot for half a simulated minute,
    the model agreeing with every act and step line. Skips without the SDK, the bootrom or
    rp2040js."""
    import os

    from tinydsm.hil import bridge

    sdk, rom = os.environ.get("PICO_SDK_PATH"), os.environ.get("RP2040_BOOTROM")
    if not sdk or not rom:
        pytest.skip("needs PICO_SDK_PATH (the Pico SDK) and RP2040_BOOTROM (the B1 bootrom)")
    if not bridge.available():
        pytest.skip(bridge.why_unavailable())
    from tinydsm.toolchain.sdk_build import build

    from .pty_bridge import PtyBridge

    elf = build(ROBOT, 1, sdk)
    with PtyBridge(elf, ROBOT, bridge.load_bootrom(rom)) as board:
        rc = main(["link", *_ports(board.path), "--source", "sim", "--minutes", "0.5", "--out", str(tmp_path)])
    out = capsys.readouterr()
    assert rc == 0, out.err + out.out
    rows = _rows(tmp_path / "trace.jsonl")
    summary = json.loads((tmp_path / "summary.json").read_text())["link"]
    assert len(rows) > 5 and summary["end"] == "time" and summary["frames_rejected"] == 0
    # every frame the firmware took is a packet of a row, or of a step its link timeout ended
    timed_out = sum(int(e.split(":")[1]) for r in rows for e in r["events"] if e.startswith("link-timeout:"))
    assert summary["frames_accepted"] == sum(len(r["packets"]) for r in rows) + timed_out
