"""The link session against a fake firmware on a pseudo-terminal (tests/link/fake_firmware.py)."""

from __future__ import annotations

import json
import threading
import time

import pytest
import serial

from tinydsm.config.experiment import ExperimentConfig
from tinydsm.config.robot import load_robot
from tinydsm.experiments.development import Development
from tinydsm.link.session import LinkError, LinkSession, LinkSettings, FirmwareSilent
from tinydsm.link.sim import SimSource

from .fake_firmware import FakeFirmware

FAST = LinkSettings(settle_ms=0, tau_scale=0.0, resend_ms=5000, rate_hz=0.0, boot_s=5.0, quiet_s=5.0)


def _port(path):
    return serial.Serial(path, 115200, timeout=0.02)


def test_the_sim_source_through_the_link_develops_as_tinydsm_run_does():
    """The fake firmware is the model itself, so what the link records of it must be what
    tinydsm run records of the same seed: row for row, every field, world and all."""
    robot = load_robot(None)
    minutes = 1.0
    with FakeFirmware(robot) as fw:
        port = _port(fw.path)
        session = LinkSession(robot, port, SimSource(robot, 1), settings=FAST)
        rows: list = []
        assert session.run(minutes, lambda row, s: rows.append(row)) == "time"
        port.close()
    want = list(Development(robot, ExperimentConfig(minutes=minutes, seed=1)).rows())
    assert len(rows) == len(want) > 10
    assert [json.dumps(r, sort_keys=True) for r in rows] == [json.dumps(r, sort_keys=True) for r in want]
    assert session.counts.frames_sent == session.counts.frames_accepted == sum(len(r["packets"]) for r in rows)


def test_a_firmware_of_another_config_is_refused_with_one_line():
    robot = load_robot(None)
    with FakeFirmware(robot, budget="tinydsm other: DSM image 1 B = Agent 1 (budget 2 B, policy compact)") as fw:
        port = _port(fw.path)
        with pytest.raises(LinkError, match="another config: its budget line 'tinydsm other"):
            LinkSession(robot, port, SimSource(robot, 1), settings=FAST).wait_for_boot()
        port.close()


def test_a_firmware_already_running_is_told_to_reset():
    robot = load_robot(None)
    with FakeFirmware(robot, started=True, link_timeout_ms=200) as fw:
        port = _port(fw.path)
        with pytest.raises(LinkError, match="already running .* reset the board"):
            LinkSession(robot, port, SimSource(robot, 1), settings=FAST).wait_for_boot()
        port.close()


def test_no_firmware_line_names_the_baud():
    robot = load_robot(None)
    with FakeFirmware(robot, started=True, max_steps=0, noise=bytes(range(128, 256)) * 4) as fw:
        port = _port(fw.path)
        settings = LinkSettings(boot_s=1.0)
        with pytest.raises(LinkError, match="no budget line .* is --baud its baud"):
            LinkSession(robot, port, SimSource(robot, 1), settings=settings).wait_for_boot()
        port.close()


def test_a_firmware_that_stops_answering_is_reported_with_its_last_step():
    robot = load_robot(None)
    with FakeFirmware(robot, silent_after=3) as fw:
        port = _port(fw.path)
        settings = LinkSettings(settle_ms=0, tau_scale=0.0, resend_ms=5000, rate_hz=0.0, quiet_s=0.5)
        session = LinkSession(robot, port, SimSource(robot, 1), settings=settings)
        with pytest.raises(FirmwareSilent, match="after step 2"):
            session.run(15, lambda row, s: None)
        port.close()


def test_lost_readings_send_nothing_and_a_long_loss_times_the_step_out_in_lockstep(tmp_path):
    """A replayed CSV with lost frames: none is sent; ten in a row (0.5 s at 20 Hz) outlast the
    firmware's 200 ms link timeout, its step ends there, is retried, and the model follows."""
    from tinydsm.link.sources import ReplaySource

    robot = load_robot(None)
    lines = ["t,x,y,psi"]
    for i in range(40):
        lines.append(f"{i * 0.05:.2f},{440 + i * 0.5},{290 - i * 0.25},{i % 7}")
        if i == 3:
            lines += [f"{i * 0.05:.2f},,," for _ in range(10)]
    (tmp_path / "p.csv").write_text("\n".join(lines) + "\n")
    source = ReplaySource(tmp_path / "p.csv")
    settings = LinkSettings(settle_ms=0, tau_scale=0.0, resend_ms=5000, rate_hz=20.0)
    with FakeFirmware(robot, link_timeout_ms=200) as fw:
        port = _port(fw.path)
        session = LinkSession(robot, port, source, settings=settings)
        rows: list = []
        assert session.run(60, lambda row, s: rows.append(row)) == "ended"
        port.close()
        fw_steps = list(fw.steps)
    c = session.counts
    assert c.lost == 10 and c.timeouts >= 1 and c.frames_sent == 40
    timeouts = [r for r in rows if "selected" not in r]  # a row of its own per link timeout, as hil writes
    assert len(timeouts) == c.timeouts and all(r["events"][0].startswith("link-timeout:") for r in timeouts)
    rows = [r for r in rows if "selected" in r]
    assert {r["step"] for r in timeouts} <= {r["step"] for r in rows}  # the step that timed out, made again
    assert [r["step"] for r in rows] == [s.step for s in fw_steps[:len(rows)]]
    assert [r["selected"] for r in rows] == [robot.skills[s.selected].name for s in fw_steps[:len(rows)]]


@pytest.mark.parametrize("config,minutes", [(None, 0.2), ("noisy-body.toml", 0.08)])
def test_a_frame_sent_as_a_slow_firmware_takes_the_last_one_is_not_the_one_it_read(config, minutes):
    """A firmware slower to answer a read than the host's resend: the host sends the next
    frame just after the firmware took one, and the firmware drops it. The model must still
    be fed the frame the firmware read, so every step agrees; also with 9 reads a reading."""
    from pathlib import Path

    robot = load_robot(None if config is None else Path(__file__).resolve().parents[2] / "examples" / config)
    settings = LinkSettings(settle_ms=0, tau_scale=0.0, resend_ms=40, rate_hz=0.0, boot_s=5.0, quiet_s=5.0)
    with FakeFirmware(robot, answer_s=0.1) as fw:
        port = _port(fw.path)
        session = LinkSession(robot, port, SimSource(robot, 1), settings=settings)
        rows: list = []
        assert session.run(minutes, lambda row, s: rows.append(row)) == "time"
        port.close()
        fw_steps = list(fw.steps)
    assert len(rows) > 3 and session.counts.frames_sent > session.counts.frames_accepted
    assert [r["step"] for r in rows] == [s.step for s in fw_steps[:len(rows)]]


def test_a_camera_that_stops_giving_frames_ends_the_session_with_its_last_step():
    """A live source (a camera) never runs out; when it does (unplugged: VideoCapture.read
    fails), the session says so with its last step, not as a replay's normal end."""
    class Camera(SimSource):  # the sim's poses, read as a camera's: live, and it stops
        name, live = "aruco", True

        def readings(self):
            for i, reading in enumerate(super().readings()):
                if i == 40:
                    return
                time.sleep(0.01)  # a camera's frame rate
                yield reading

    ended, rows = _run_until_ended(Camera, r"the aruco source gave no more readings after step \d+")
    assert ended.end == "source-stopped" and rows and f"after step {rows[-1]['step']}" in str(ended)


def _run_until_ended(source_class, match: str, settings=FAST):
    """A session of ``source_class(robot, 1)`` on the fake firmware, run until it ends by a
    SessionEnded whose message matches ``match``: that error and the rows before it."""
    from tinydsm.link.session import SessionEnded

    robot = load_robot(None)
    with FakeFirmware(robot) as fw:
        port = _port(fw.path)
        session = LinkSession(robot, port, source_class(robot, 1), settings=settings)
        rows: list = []
        with pytest.raises(SessionEnded, match=match) as exc:
            session.run(15, lambda row, s: rows.append(row))
        port.close()
    return exc.value, rows


@pytest.mark.parametrize("tag", ["pose", "act", "step"])
def test_a_garbled_firmware_line_ends_the_session_saying_so_not_as_a_divergence(tag):
    """A corrupt byte in one of the firmware's lines (a noisy radio carrying the log): the
    session ends naming the line, after the last step it saw whole, not with a divergence
    of the model's that is none."""
    from tinydsm.link.session import GarbledLine

    class Noisy(FakeFirmware):
        def _print(self, text):
            if text.startswith(tag + " ") and len(self.steps) == 3 and not getattr(self, "garbled", False):
                self.garbled, text = True, text.replace("=", "#", 1)
            super()._print(text)

    robot = load_robot(None)
    with Noisy(robot) as fw:
        port = _port(fw.path)
        session = LinkSession(robot, port, SimSource(robot, 1), settings=FAST)
        rows: list = []
        last = 1 if tag == "step" else 2  # the fake counts a step made before it prints its line
        with pytest.raises(GarbledLine, match=rf"garbled after step {last}: not a '{tag}' line .*'{tag} step#") as exc:
            session.run(15, lambda row, s: rows.append(row))
        port.close()
    assert exc.value.end == "garbled" and len(rows) == last + 1 and session.counts.noise_lines == 1


def test_minutes_end_the_session_when_every_step_times_out():
    """A robot out of the camera's view: every reading lost, every attempt a link timeout.
    The session still ends when --minutes have passed, as on an emulated board's clock,
    instead of running until Ctrl-C (which writes nothing)."""
    from tinydsm.link.sources import PoseSource, Reading

    class OutOfView(PoseSource):
        def readings(self):
            while True:
                time.sleep(0.01)
                yield Reading(0, None)

    robot = load_robot(None)
    with FakeFirmware(robot, link_timeout_ms=200) as fw:
        port = _port(fw.path)
        session = LinkSession(robot, port, OutOfView(), settings=FAST)
        rows: list = []
        t0 = time.monotonic()
        assert session.run(0.02, lambda row, s: rows.append(row)) == "time"  # 1.2 s
        took = time.monotonic() - t0
        port.close()
    assert took < 5 and rows and all("selected" not in r for r in rows)
    assert session.counts.timeouts == len(rows) and session.counts.frames_sent == 0


def test_a_camera_that_hangs_ends_the_session_with_its_last_step():
    """A camera whose driver stops delivering frames without an error (a hung USB camera):
    after stall_s without a reading the session ends saying so, instead of waiting forever."""
    class Hung(SimSource):
        name, live = "aruco", True

        def readings(self):
            for i, reading in enumerate(super().readings()):
                if i == 40:
                    threading.Event().wait()  # the driver's read never returns
                time.sleep(0.01)
                yield reading

    settings = LinkSettings(settle_ms=0, tau_scale=0.0, resend_ms=5000, boot_s=5.0, stall_s=0.5)
    ended, rows = _run_until_ended(Hung, r"the aruco source gave no reading for 0.5 s after step \d+", settings)
    assert ended.end == "source-stopped" and rows
