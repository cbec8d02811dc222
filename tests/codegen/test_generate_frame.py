"""The firmware's HAL-free parts, as the project holds them: the pose link's frame parser
(src/uart_frame.cpp), the PWM's period and duty (src/pwm.hpp) and the log lines
(src/log_lines.cpp), each checked against its one definition in tinydsm.link. On the host
(g++: a driver over stdin, and the same driver as a shared library loaded with cffi, which
parses a whole stream per call) and on the bare Cortex-M0+ image in unicorn."""

from __future__ import annotations

import shutil
import struct
import subprocess
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tinydsm.codegen.pico import LINK_SOURCES, firmware_routes, render_project
from tinydsm.config.robot import load_robot
from tinydsm.protocol import log
from tinydsm.protocol.frame import (
    FRAME_BYTES,
    FRAME_CODED,
    FRAME_DELIMITER,
    FRAME_PAYLOAD,
    FRAME_RESULTS,
    FRAME_STATE,
    FRAME_STATE_BYTES,
    cobs_decode,
    cobs_encode,
    encode_frame,
    frame_crc,
)
from tinydsm.protocol.pwm import PWM_DIV_MAX, PWM_TOP_MAX, duty_level, led_level, pwm_setup

DRIVER = Path(__file__).with_name("frame_driver.cpp")
HOST_FLAGS = ("-std=c++17", "-O1", "-Wall", "-Wextra", "-Wconversion", "-Wsign-conversion", "-Werror",
              "-fno-exceptions", "-fno-rtti")
CSRC = Path(__file__).resolve().parents[2] / "csrc"
GOOD = encode_frame(-5 << 16, 1234567, 90 << 16, 7)
POSE_GOOD = f"pose {-5 << 16} 1234567 {90 << 16} 7"
OFFSET = {name.split("[")[0]: offset for name, _, offset in FRAME_STATE}
I32 = st.integers(-(1 << 31), (1 << 31) - 1)
U32 = st.integers(0, (1 << 32) - 1)


def corrupt(frame: bytes, at: int) -> bytes:
    return frame[:at] + bytes([frame[at] ^ 0x10]) + frame[at + 1:]


def bad_crc(x: int, y: int, psi: int, seq: int) -> bytes:
    """A well-formed frame whose CRC is one bit off: the parser must say BAD_CRC."""
    payload = struct.pack("<iiiI", x, y, psi, seq)
    coded = cobs_encode(payload + struct.pack("<H", frame_crc(payload) ^ 1))
    return bytes([FRAME_DELIMITER]) + coded + bytes([FRAME_DELIMITER])


def test_the_frame_is_the_documented_bytes():
    assert len(GOOD) == FRAME_BYTES == 21 and GOOD[0] == GOOD[-1] == FRAME_DELIMITER == 0
    assert len(GOOD[1:-1]) == FRAME_CODED == 19 and 0 not in GOOD[1:-1]
    decoded = cobs_decode(GOOD[1:-1])
    assert decoded is not None and len(decoded) == FRAME_PAYLOAD + 2
    assert struct.unpack("<iiiI", decoded[:16]) == (-5 << 16, 1234567, 90 << 16, 7)
    assert frame_crc(b"123456789") == 0x29B1  # the CRC-16/CCITT-FALSE check value
    assert struct.unpack("<H", decoded[16:])[0] == frame_crc(decoded[:16])


@given(st.binary(max_size=300))
def test_cobs_round_trips_without_a_zero(data):
    coded = cobs_encode(data)
    assert 0 not in coded and cobs_decode(coded) == data


#: The robot the host driver is built for: three actuators (two motors and an LED), the
#: number the log lines' buffer is sized by (dsm_firmware.hpp's N_ACTUATORS).
DRIVER_ROBOT = Path(__file__).resolve().parents[2] / "examples" / "millirobot-led.toml"


@pytest.fixture(scope="module")
def parser_dir(tmp_path_factory) -> Path:
    """The project's HAL-free sources and its generated headers, as generated."""
    folder = tmp_path_factory.mktemp("frame")
    files = render_project(load_robot(DRIVER_ROBOT))
    for name in ("uart_frame.hpp", "pwm.hpp", "log_lines.hpp", *LINK_SOURCES):
        (folder / name).write_bytes(files[f"src/{name}"])
    for name in (n for n in files if n.startswith("generated/") and n.endswith(".hpp")):
        (folder / Path(name).name).write_bytes(files[name])
    return folder


def _compile(parser_dir: Path, out: Path, *extra: str) -> Path:
    if shutil.which("g++") is None:
        pytest.skip("no host g++")
    sources = [str(DRIVER), *(str(parser_dir / n) for n in LINK_SOURCES)]
    subprocess.run(["g++", *HOST_FLAGS, *extra, f"-I{parser_dir}", f"-I{CSRC / 'include'}", f"-I{CSRC / 'src'}",
                    *sources, "-o", str(out)], check=True, capture_output=True, text=True)
    return out


@pytest.fixture(scope="module")
def driver(parser_dir) -> Path:
    return _compile(parser_dir, parser_dir / "frame_driver")


@pytest.fixture(scope="module")
def lib(parser_dir):
    """The driver as a shared library: one call parses a whole stream."""
    import cffi

    path = _compile(parser_dir, parser_dir / "libframe_driver.so", "-shared", "-fPIC", "-DFRAME_DRIVER_LIBRARY")
    ffi = cffi.FFI()
    ffi.cdef("""
        typedef struct { uint32_t result; int32_t x, y, psi; uint32_t seq; } frame_event;
        uint32_t frame_driver_feed(const uint8_t *data, uint32_t n, frame_event *events, uint32_t cap,
                                   uint32_t *counters);
        uint32_t frame_driver_pwm(uint32_t clk_hz, uint32_t pwm_hz, int32_t force, uint32_t top, uint32_t *out);
        uint32_t frame_driver_led(int32_t duty, uint32_t top);
    """)
    return ffi, ffi.dlopen(str(path))


def feed_host(exe: Path, data: bytes) -> list[str]:
    out = subprocess.run([str(exe)], input=data, capture_output=True, check=True)
    return out.stdout.decode().splitlines()


def feed_lib(lib, data: bytes) -> tuple[list[tuple], tuple[int, ...]]:
    """(events, counters) of a fresh parser fed ``data``: ("pose", x, y, psi, seq) or ("drop", code)."""
    ffi, c = lib
    cap = len(data) + 1
    events, counters = ffi.new("frame_event[]", cap), ffi.new("uint32_t[4]")
    n = c.frame_driver_feed(data, len(data), events, cap, counters)
    out = [("pose", e.x, e.y, e.psi, e.seq) if e.result == FRAME_RESULTS["POSE"] else ("drop", e.result)
           for e in events[0:n]]
    return out, tuple(counters)


def test_the_parser_is_the_frame_module_s(driver):
    """The static header's constants and state layout are tinydsm.protocol.frame's."""
    line = subprocess.run([str(driver), "layout"], capture_output=True, text=True, check=True).stdout.split()
    fields = dict(item.split("=") for item in line[1:])
    results = ",".join(str(FRAME_RESULTS[k]) for k in ("MORE", "POSE", "BAD_CRC", "BAD_LENGTH", "ARGUMENT"))
    assert (fields["delimiter"], fields["payload"], fields["coded_bytes"], fields["bytes"], fields["results"],
            fields["size"]) == (str(FRAME_DELIMITER), str(FRAME_PAYLOAD), str(FRAME_CODED), str(FRAME_BYTES), results,
                                str(FRAME_STATE_BYTES))
    for name, _, offset in FRAME_STATE:
        assert fields[name.split("[")[0]].split("/")[0] == str(offset), name
    assert fields["coded"] == f"{OFFSET['coded']}/{FRAME_CODED}"


def test_a_corrupt_frame_is_dropped_and_the_next_good_one_accepted_on_the_host(driver):
    lines = feed_host(driver, bad_crc(1, 2, 3, 4) + GOOD)
    assert lines == [f"drop {FRAME_RESULTS['BAD_CRC']}", POSE_GOOD, "counters 1 1 0 0"]


def test_noise_is_counted_and_ends_at_the_next_frame(driver):
    """Bytes before the first delimiter are skipped; a run between delimiters that is no
    frame is a bad length, its bytes skipped."""
    lines = feed_host(driver, b"\x11\x22" + GOOD + b"\x33\x44\x55" + GOOD)
    assert lines == [POSE_GOOD, f"drop {FRAME_RESULTS['BAD_LENGTH']}", POSE_GOOD, "counters 2 0 1 5"]


def test_stray_delimiters_are_idle_bytes(driver):
    lines = feed_host(driver, b"\x00" + GOOD + b"\x00\x00" + GOOD)
    assert lines == [POSE_GOOD, POSE_GOOD, "counters 2 0 0 0"]


@pytest.mark.parametrize("cut", range(1, FRAME_BYTES))
def test_a_cut_frame_does_not_swallow_the_next(driver, cut):
    """A frame cut short ends at the next frame's first byte, a delimiter: it is dropped (or,
    cut only of its closing delimiter, still whole) and the next frame is accepted."""
    lines = feed_host(driver, GOOD + encode_frame(1, 2, 3, 4)[:cut] + GOOD)
    whole = cut == FRAME_BYTES - 1
    middle = ["pose 1 2 3 4"] if whole else [f"drop {FRAME_RESULTS['BAD_LENGTH']}"] if cut > 1 else []
    assert lines == [POSE_GOOD, *middle, POSE_GOOD,
                     f"counters {2 + whole} 0 {int(1 < cut < FRAME_BYTES - 1)} {cut - 1 if not whole else 0}"]


@given(st.lists(st.tuples(I32, I32, I32, U32, st.integers(0, FRAME_BYTES)), min_size=1, max_size=8))
def test_every_frame_is_accepted_intact_or_dropped(lib, frames):
    """A frame with one flipped bit is never accepted (CRC-16 detects every 1-bit error);
    each intact frame after it arrives whole. position FRAME_BYTES: not corrupted."""
    data, expected = b"", []
    for x, y, psi, seq, at in frames:
        frame = encode_frame(x, y, psi, seq)
        if at < FRAME_BYTES:
            data += corrupt(frame, at)
        else:
            data += frame
            expected.append(("pose", x, y, psi, seq))
    assert [e for e in feed_lib(lib, data)[0] if e[0] == "pose"] == expected


def link_stream(script: bytes) -> tuple[bytes, list[tuple]]:
    """(the bytes on the link, the poses of the valid frames in it) for a script of tokens.

    Each token is a byte k and what it needs: k % 6 == 0 random bytes (the next (k // 6) % 13
    of the script); 1 a stray delimiter; 2 the end of a frame without its start (16 bytes,
    then where it starts); 3 a valid frame (the pose: the next 16 bytes); 4 a frame cut short
    (16 bytes, then the cut); 5 a frame with a flipped bit (16 bytes, then where). So any
    noise, including the pieces of frames that fool a parser most, lies between the frames,
    and hypothesis draws (and shrinks) one string."""
    data, sent, i = b"", [], 0
    while i < len(script):
        k = script[i]
        i += 1
        kind = k % 6
        if kind == 0:
            n = (k // 6) % 13
            data, i = data + script[i:i + n], i + n
        elif kind == 1:
            data += bytes([FRAME_DELIMITER])
        else:
            raw = script[i:i + 17].ljust(17, b"\0")
            i += 17
            pose = struct.unpack("<iiiI", raw[:16])
            frame = encode_frame(*pose)
            if kind == 2:
                data += frame[1 + raw[16] % (FRAME_BYTES - 1):]
            elif kind == 3:
                data += frame
                sent.append(("pose", *pose))
            elif kind == 4:
                data += frame[:1 + raw[16] % (FRAME_BYTES - 1)]
            else:
                at = raw[16] % FRAME_BYTES
                data += frame[:at] + bytes([frame[at] ^ 1 << (raw[16] >> 5)]) + frame[at + 1:]
    return data, sent


def _is_subsequence(wanted: list, got: list) -> bool:
    it = iter(got)
    return all(any(w == g for g in it) for w in wanted)


@settings(max_examples=10_000, deadline=None)
@given(st.binary(max_size=320))
def test_noise_between_frames_loses_no_frame(lib, script):
    """Any noise between frames loses no valid frame the noise does not overlap: every frame
    sent comes out, in order. (Noise may itself hold a frame whose CRC passes, which the
    parser rightly hands on; it is never one of these.) 10^4 cases, one stream per call."""
    data, sent = link_stream(script)
    events, counters = feed_lib(lib, data)
    poses = [e for e in events if e[0] == "pose"]
    assert _is_subsequence(sent, poses)
    assert counters[0] == len(poses)
    assert counters[1] == sum(e == ("drop", FRAME_RESULTS["BAD_CRC"]) for e in events)


def test_the_noise_script_makes_every_kind_of_noise():
    data, sent = link_stream(bytes([6 * 2, 7, 8, 1, 2]) + bytes(16) + b"\x04" + bytes([3]) + bytes(17) + bytes([4])
                             + bytes(16) + b"\x05" + bytes([5]) + bytes(16) + b"\x23")
    frame = encode_frame(0, 0, 0, 0)
    assert sent == [("pose", 0, 0, 0, 0)]
    assert data == (b"\x07\x08" + bytes([FRAME_DELIMITER]) + frame[5:] + frame + frame[:6]
                    + frame[:14] + bytes([frame[14] ^ 2]) + frame[15:])


# -- the PWM and the log lines: the C side against tinydsm.link ------------------------------------

@pytest.mark.parametrize("clk_hz", [12_000_000, 48_000_000, 125_000_000, 133_000_000, 200_000_000, 266_000_000])
@pytest.mark.parametrize("pwm_hz", [100, 1_000, 1_907, 1_908, 20_000, 25_000, 100_000])
def test_the_pwm_setup_is_the_model_s(lib, clk_hz, pwm_hz):
    ffi, c = lib
    out = ffi.new("uint32_t[2]")
    c.frame_driver_pwm(clk_hz, pwm_hz, 0, 1, out)
    div, top = pwm_setup(clk_hz, pwm_hz)
    assert (out[0], out[1]) == (div, top)
    assert 1 <= div <= PWM_DIV_MAX and 2 <= top <= PWM_TOP_MAX
    assert abs(clk_hz / (div * top) - pwm_hz) <= pwm_hz * 0.01  # within 1 % of the config's


@given(I32, st.integers(2, PWM_TOP_MAX))
def test_the_duty_level_is_the_model_s(lib, force, top):
    ffi, c = lib
    out = ffi.new("uint32_t[2]")
    assert c.frame_driver_pwm(125_000_000, 20_000, force, top, out) == duty_level(force, top)


@given(I32, st.integers(2, PWM_TOP_MAX))
def test_the_led_level_is_the_model_s(lib, duty, top):
    ffi, c = lib
    assert c.frame_driver_led(duty, top) == led_level(duty, top)


def test_the_duty_level_s_endpoints():
    assert duty_level(0, 6250) == 0 and duty_level(0x10000, 6250) == duty_level(-0x10000, 6250) == 6250
    assert duty_level(0x8000, 6250) == 3125 and duty_level(-(1 << 31), 6250) == 6250


def test_the_log_lines_are_the_log_module_s(driver):
    """Each C log function prints its line in tinydsm.protocol.log's format, every field in its
    place (each value is distinct), and the parser reads it back."""
    text = subprocess.run([str(driver), "log"], capture_output=True, text=True, check=True).stdout
    lines = [log.parse_line(line) for line in text.splitlines()]
    assert [line.tag for line in lines] == [log.BUDGET_TAG, "boot", "act", "step", "timeout", "error", "pose", "step",
                                            "scalar", "restored", "clean"]
    assert lines[0].text.startswith("tinydsm probe: DSM image 1 B")
    assert lines[1].values == {"watchdog": 1, **{f: 1001 + i for i, f in enumerate(log.LINES["boot"].fields[1:])}}
    members = {"act": 3, "step": 2}  # the driver's actions: three commands, then two
    for line, base in zip(lines[2:7], (2000, 3000, 5000, 6000, 7000)):
        fields = log.LINES[line.tag].names(members.get(line.tag, 0))
        signed = {f for f in fields if f in ("skill", "f") or f.startswith("force")}
        # each signed field is negative in the driver but force1 (a reverse motor's sign)
        want = {f: (-1 if f in signed and f != "force1" else 1) * (base + i) for i, f in enumerate(fields)}
        if line.tag in ("step", "timeout"):  # the counters: 4000..4004
            want |= {f: 4000 + i for i, f in enumerate(fields[-5:])}
        assert line.values == want, line.tag
    assert lines[7]["step"] == (1 << 32) - 1 and lines[7]["skill"] == -(1 << 31) and lines[7]["f"] == (1 << 31) - 1
    assert lines[7].commands == [(0, 0, 0)]
    assert lines[8].values == {"step": 8000, "sensor": 8001, "seq": 8002, "value": -8003}
    assert text.splitlines()[9:] == [log.render_restored(9000, "B2"), log.render_clean("no snapshot in flash")]
    source = _c_strings(render_project(load_robot())["src/log_lines.cpp"].decode())
    for tag, fmt in log.LINES.items():
        for part in (fmt.c_formats() if fmt.group else (fmt.c_format(),)):
            assert part in source, tag
    for tag, (fmt, pattern) in log.STORE_LINES.items():  # the store's boot line, and the model's
        assert fmt in _c_strings(render_project(load_robot())["src/log_lines.cpp"].decode()), tag
    assert log.parse_line(log.render_restored(7, "B2")) == log.LogLine("restored", {"generation": 7}, "B2")
    assert log.parse_line(log.render_clean("no snapshot in flash")).text == "no snapshot in flash"


def test_every_log_line_is_formatted_by_log_lines_cpp_and_written_by_puts(parser_dir, tmp_path):
    """The file formats every line itself (one reading of its formats, one buffer) and writes
    each with one puts: it calls no printf, whose formats the SDK's and the bare test firmware's
    stdio would read in their own ways."""
    if shutil.which("g++") is None or shutil.which("nm") is None:
        pytest.skip("no host g++ or nm")
    obj = tmp_path / "log_lines.o"
    subprocess.run(["g++", *HOST_FLAGS, f"-I{parser_dir}", f"-I{CSRC / 'include'}", f"-I{CSRC / 'src'}", "-c",
                    str(parser_dir / "log_lines.cpp"), "-o", str(obj)], check=True, capture_output=True, text=True)
    undefined = subprocess.run(["nm", "-u", "-C", str(obj)], check=True, capture_output=True, text=True).stdout.split()
    assert "puts" in undefined
    assert not [name for name in undefined if "printf" in name or name in ("putchar", "fputs", "fwrite")]


def test_the_error_line_s_calls_are_the_log_module_s():
    """log_lines.hpp's CALL_<X> is tinydsm.protocol.log.CALLS' code of the call named X (less
    its dsm_ prefix), one for one: a host reads an error line's call by CALLS."""
    import re

    header = render_project(load_robot())["src/log_lines.hpp"].decode()
    calls = {name: int(code) for name, code in re.findall(r"constexpr uint32_t CALL_(\w+) = (\d+)u;", header)}
    assert len(calls) == len(log.CALLS)
    for name, code in calls.items():
        assert log.CALLS[code].removeprefix("dsm_").startswith(name.lower()), (name, code, log.CALLS[code])


def test_the_longest_log_lines_fit_their_buffer_and_a_longer_one_is_cut(driver):
    """The act and step lines of the robot's actuators with every field at its widest are
    printed whole. The buffer holds the step line's formats at their widest (a %lu 10
    digits, a %ld 11 characters, the command numbers too): a step line of two commands more
    exceeds it and is cut at its end, its newline kept."""
    n = len(firmware_routes(load_robot(DRIVER_ROBOT)).actuators)
    assert n == 3
    text = subprocess.run([str(driver), "widest"], capture_output=True, text=True, check=True).stdout
    act, step, cut = text.split("\n")[:3]

    def widest(tag: str, members: int) -> str:
        fmt = log.LINES[tag]
        names = fmt.names(members)
        signed = {f for f in names if f in fmt.signed or (f not in fmt.fields and f.rstrip("0123456789") in fmt.signed)}
        return log.render_line(tag, **{f: -(1 << 31) if f in signed else (1 << 32) - 1 for f in names})

    assert act == widest("act", n) and step == widest("step", n)
    head, group, tail = log.LINES["step"].c_formats()
    bound = sum(len(part) + part.count("%lu") * 7 + part.count("%ld") * 8 for part in (head, *[group] * n, tail))
    assert len(step) < bound < len(widest("step", n + 2))
    assert cut == widest("step", n + 2)[:bound] and text.count("\n") == 3


def _c_strings(source: str) -> str:
    """The C source's string literals, adjacent ones joined, escapes for newline undone."""
    import re

    joined = re.sub(r'"\s*\n\s*"', "", source)
    return "\n".join(m.replace("\\n", "\n") for m in re.findall(r'"((?:[^"\\]|\\.)*)"', joined))


def test_a_log_line_round_trips_and_a_bad_one_is_refused():
    values = {f: i for i, f in enumerate(log.LINES["timeout"].fields)}
    line = log.render_line("timeout", **values)
    assert log.parse_line(line + "\r\n").values == values
    assert log.parse_line("hello from the SDK") is None
    with pytest.raises(log.LogLineError, match="not a 'timeout' line"):
        log.parse_line(line.replace("ms=", "tau="))
    with pytest.raises(log.LogLineError, match="outside its 32-bit type"):
        log.parse_line(log.render_line("error", step=1, call=2, code=3).replace("code=3", "code=4294967296"))


# -- on the bare target image -----------------------------------------------------------------

@pytest.fixture(scope="module")
def target(parser_dir):
    from tinydsm.toolchain import target_build

    if not target_build.available():
        pytest.skip(f"no {target_build.CXX} (scripts/toolchain)")
    from tinydsm.toolchain.target import Target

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
    events, counters = feed_target(target, bad_crc(1, 2, 3, 4) + GOOD)
    assert events == [("drop", FRAME_RESULTS["BAD_CRC"]), ("pose", -5 << 16, 1234567, 90 << 16, 7)]
    assert counters == {"frames_ok": 1, "frames_bad_crc": 1, "frames_bad_length": 0, "bytes_skipped": 0}


def test_the_target_and_the_host_agree(target, driver):
    data = b"\x01" + GOOD + corrupt(GOOD, 3) + b"\x00\xc8\x00" + bad_crc(5, 6, 7, 8) + GOOD + encode_frame(1, 2, 3, 4)
    events, counters = feed_target(target, data)
    host = feed_host(driver, data)
    assert [" ".join(map(str, e)) for e in events] == host[:-1]
    assert host[-1] == "counters " + " ".join(str(counters[k]) for k in
                                              ("frames_ok", "frames_bad_crc", "frames_bad_length", "bytes_skipped"))
