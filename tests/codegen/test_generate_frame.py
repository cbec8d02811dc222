"""The pose link's frame parser (the generated src/uart_frame.cpp): a corrupt frame is
counted and dropped, never handed on, and a good one after it is accepted, on the host
(g++, a driver over stdin) and on the bare Cortex-M0+ image in unicorn."""

from __future__ import annotations

import shutil
import struct
import subprocess
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from codegen.pico import FRAME_BYTES, FRAME_RESULTS, FRAME_STATE, FRAME_SYNC, encode_frame, frame_crc, render_project
from tinydsm.config import load_robot

DRIVER = Path(__file__).with_name("frame_driver.cpp")
HOST_FLAGS = ("-std=c++17", "-O1", "-Wall", "-Wextra", "-Wconversion", "-Wsign-conversion", "-Werror",
              "-fno-exceptions", "-fno-rtti")
CSRC = Path(__file__).resolve().parents[2] / "csrc"
GOOD = encode_frame(-5 << 16, 1234567, 90 << 16, 7)
OFFSET = {name.split("[")[0]: offset for name, _, offset in FRAME_STATE}


def corrupt(frame: bytes, at: int) -> bytes:
    return frame[:at] + bytes([frame[at] ^ 0x10]) + frame[at + 1:]


def test_the_frame_is_the_documented_bytes():
    assert len(GOOD) == FRAME_BYTES == 20 and GOOD[0] == FRAME_SYNC and GOOD[1] == 16
    assert struct.unpack("<iiiI", GOOD[2:18]) == (-5 << 16, 1234567, 90 << 16, 7)
    assert frame_crc(b"123456789") == 0x29B1  # the CRC-16/CCITT-FALSE check value
    assert struct.unpack("<H", GOOD[18:])[0] == frame_crc(GOOD[1:18])


@pytest.fixture(scope="module")
def parser_dir(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("frame")
    files = render_project(load_robot())
    for name in ("src/uart_frame.hpp", "src/uart_frame.cpp"):
        (folder / Path(name).name).write_bytes(files[name])
    return folder


@pytest.fixture(scope="module")
def driver(parser_dir) -> Path:
    if shutil.which("g++") is None:
        pytest.skip("no host g++")
    exe = parser_dir / "frame_driver"
    subprocess.run(["g++", *HOST_FLAGS, f"-I{parser_dir}", f"-I{CSRC}", str(DRIVER), str(parser_dir / "uart_frame.cpp"),
                    "-o", str(exe)], check=True, capture_output=True, text=True)
    return exe


def feed_host(exe: Path, data: bytes) -> list[str]:
    out = subprocess.run([str(exe)], input=data, capture_output=True, check=True)
    return out.stdout.decode().splitlines()


def test_a_corrupt_frame_is_dropped_and_the_next_good_one_accepted_on_the_host(driver):
    bad = corrupt(GOOD, 9)  # a payload bit: the CRC disagrees
    lines = feed_host(driver, bad + GOOD)
    assert lines == [f"drop {FRAME_RESULTS['BAD_CRC']}", f"pose {-5 << 16} 1234567 {90 << 16} 7", "counters 1 1 0 0"]


def test_a_wrong_length_and_noise_are_counted(driver):
    lines = feed_host(driver, b"\x00\x11" + bytes([FRAME_SYNC, 15]) + GOOD)
    assert lines == [f"drop {FRAME_RESULTS['BAD_LENGTH']}", f"pose {-5 << 16} 1234567 {90 << 16} 7",
                     "counters 1 0 1 2"]


@given(st.lists(st.tuples(st.integers(-(1 << 31), (1 << 31) - 1), st.integers(-(1 << 31), (1 << 31) - 1),
                          st.integers(-(1 << 31), (1 << 31) - 1), st.integers(0, (1 << 32) - 1),
                          st.integers(0, FRAME_BYTES)), min_size=1, max_size=8))
def test_every_frame_is_accepted_intact_or_dropped(driver, frames):
    """A frame with one flipped bit is never accepted (CRC-16 detects every 1-bit error);
    each intact frame after it arrives whole. position FRAME_BYTES: not corrupted."""
    data, expected = b"", []
    for x, y, psi, seq, at in frames:
        frame = encode_frame(x, y, psi, seq)
        if at < FRAME_BYTES:
            data += corrupt(frame, at) + b"\x00" * FRAME_BYTES  # idle bytes after a broken frame resync it
        else:
            data += frame
            expected.append(f"pose {x} {y} {psi} {seq}")
    assert [line for line in feed_host(driver, data) if line.startswith("pose")] == expected


# -- on the bare target image -----------------------------------------------------------------

@pytest.fixture(scope="module")
def target(parser_dir):
    from tinydsm import target_build

    if not target_build.available():
        pytest.skip(f"no {target_build.CXX} (scripts/toolchain)")
    from emulator.target import Target

    built = target_build.build(load_robot(), extra_sources=(parser_dir / "uart_frame.cpp",),
                               keep=("dsm_frame_init", "dsm_frame_feed"))
    return Target(built.elf)


def feed_target(target, data: bytes) -> tuple[list[tuple], dict[str, int]]:
    state, pose = target.alloc(64), target.alloc(16)
    target.call("dsm_frame_init", state)
    events = []
    for byte in data:
        result = target.call("dsm_frame_feed", state, byte, pose)[0] & 0xFF
        if result == FRAME_RESULTS["POSE"]:
            events.append(("pose", *struct.unpack("<iiiI", target.read(pose, 16))))
        elif result != FRAME_RESULTS["MORE"]:
            events.append(("drop", result))
    counters = {name: target.read_u32(state + OFFSET[name])
                for name in ("frames_ok", "frames_bad_crc", "frames_bad_length", "bytes_skipped")}
    target.release_all()
    return events, counters


def test_a_corrupt_frame_is_dropped_on_the_target(target):
    events, counters = feed_target(target, corrupt(GOOD, 18) + GOOD)  # a CRC byte flipped
    assert events == [("drop", FRAME_RESULTS["BAD_CRC"]), ("pose", -5 << 16, 1234567, 90 << 16, 7)]
    assert counters == {"frames_ok": 1, "frames_bad_crc": 1, "frames_bad_length": 0, "bytes_skipped": 0}


def test_the_target_and_the_host_agree(target, driver):
    data = b"\x01" + corrupt(GOOD, 3) + bytes([FRAME_SYNC, 200]) + GOOD + encode_frame(1, 2, 3, 4)
    events, counters = feed_target(target, data)
    host = feed_host(driver, data)
    assert [" ".join(map(str, e)) for e in events] == host[:-1]
    assert host[-1] == "counters " + " ".join(str(counters[k]) for k in
                                              ("frames_ok", "frames_bad_crc", "frames_bad_length", "bytes_skipped"))
