"""The Pico SDK firmware project of a robot: every file ``tinydsm generate`` writes, by path.

The project is self-contained: a copy of the ``csrc/`` runtime (``runtime/``), the robot's
generated tables (``generated/``: render_all's files and ``dsm_firmware.hpp``, the wiring
and the budget) and the firmware (``src/``: the HAL and the DSM loop in ``main.cpp``, the
pose link's frame parser in ``uart_frame.*``), with ``CMakeLists.txt`` and ``README.md``.
Everything is rendered from ``codegen/templates/pico/`` through render.py's strict
environment, so the same config gives the same bytes, and a changed parameter changes
only the lines of its tables.

The pose link's frame (defined here once; the templates and ``encode_frame`` use it):
``FRAME_SYNC``, a length byte (``FRAME_PAYLOAD``), the payload of ``dsm_pose`` (x, y, psi
int32 and seq uint32, little-endian) and a CRC-16/CCITT-FALSE (polynomial 0x1021, initial
0xFFFF) of the length and payload bytes, little-endian.
"""

from __future__ import annotations

import binascii
import struct
from pathlib import Path

from tinydsm.config import MAX_MOTORS, ExperimentConfig, RobotConfig
from tinydsm.errors import ConfigError
from tinydsm.naming import c_identifier

from .abi import ABI_HEADER, RUNTIME_ABI
from .render import GENERATED_FILES, GENERATOR, render, render_all

__all__ = ["FRAME_SYNC", "FRAME_PAYLOAD", "FRAME_BYTES", "FRAME_RESULTS", "FRAME_STATE", "PWM_WRAP",
           "PWM_CLOCK_HZ", "PROJECT_TEMPLATES", "RUNTIME_DIR", "firmware_context", "encode_frame",
           "frame_crc", "render_project", "budget_line"]

#: The first byte of every frame.
FRAME_SYNC = 0xA5
#: The payload's bytes: dsm_pose's four 32-bit words.
FRAME_PAYLOAD = 16
#: sync + length + payload + CRC-16.
FRAME_BYTES = 1 + 1 + FRAME_PAYLOAD + 2
#: dsm_frame_feed's results by name (csrc-independent: src/uart_frame.hpp).
FRAME_RESULTS = {"MORE": 0, "POSE": 1, "BAD_CRC": 2, "BAD_LENGTH": 3, "ARGUMENT": 4}
#: dsm_frame_state's fields: (name, C type, offset); the template pins them with static_asserts,
#: so a harness can read the counters at these offsets.
FRAME_STATE = (("frames_ok", "uint32_t", 0), ("frames_bad_crc", "uint32_t", 4),
               ("frames_bad_length", "uint32_t", 8), ("bytes_skipped", "uint32_t", 12),
               ("crc", "uint16_t", 16), ("crc_rx", "uint16_t", 18), ("phase", "uint8_t", 20),
               ("index", "uint8_t", 21), ("payload[16]", "uint8_t", 22))
FRAME_STATE_BYTES = 40
#: The PWM counter wraps at this: clock divider 1 at the RP2040's default 125 MHz gives
#: 125e6 / (PWM_WRAP + 1) = 20 kHz, above hearing, and 6,250 duty steps.
PWM_CLOCK_HZ = 125_000_000
PWM_WRAP = 6249
#: Template (under codegen/templates/pico/) -> path in the project, in writing order.
PROJECT_TEMPLATES = {"CMakeLists.txt": "CMakeLists.txt", "README.md": "README.md",
                     "dsm_firmware.hpp": "generated/dsm_firmware.hpp", "main.cpp": "src/main.cpp",
                     "uart_frame.hpp": "src/uart_frame.hpp", "uart_frame.cpp": "src/uart_frame.cpp"}
#: Where the copy of csrc/ goes.
RUNTIME_DIR = "runtime"
_CSRC = Path(__file__).resolve().parent.parent / "csrc"


def frame_crc(data: bytes) -> int:
    """CRC-16/CCITT-FALSE of ``data`` (binascii.crc_hqx with the initial value 0xFFFF)."""
    return binascii.crc_hqx(data, 0xFFFF)


def encode_frame(x: int, y: int, psi: int, seq: int) -> bytes:
    """One frame of the pose link, as the base station sends it (Q16.16 x, y in mm, psi in
    degrees; seq the packet number). Raises struct.error for a value outside its C type."""
    body = bytes([FRAME_PAYLOAD]) + struct.pack("<iiiI", x, y, psi, seq)
    return bytes([FRAME_SYNC]) + body + struct.pack("<H", frame_crc(body))


def runtime_files(csrc: Path = _CSRC) -> dict[str, bytes]:
    """The runtime's sources (what native_build compiles) by path under RUNTIME_DIR, sorted."""
    return {f"{RUNTIME_DIR}/{p.relative_to(csrc).as_posix()}": p.read_bytes()
            for p in sorted(csrc.rglob("*")) if p.suffix in (".h", ".hpp", ".cpp")}


def budget_line(robot: RobotConfig) -> str:
    """The boot line: the DSM image's bytes per module, from the memory model's report.

    Raises BudgetError naming the region when the plan is over budget (memory_map).
    """
    from tinydsm.agent import memory_map

    report = memory_map(robot).report()
    parts = [f"{row.name} {row.used_bytes}" for row in report.rows]
    if report.unallocated_bytes:
        parts.append(f"unallocated {report.unallocated_bytes}")
    return (f"tinydsm {robot.name}: DSM image {report.total_bytes} B = {' + '.join(parts)} "
            f"(budget {report.budget_bytes} B, policy {report.policy})")


def firmware_context(robot: RobotConfig, seed: int | None = None) -> dict[str, object]:
    """The variables of the pico/ templates; ``seed`` the DSM's (default the experiments'
    default seed, as ``tinydsm run``). O(plan).

    Raises ConfigError for a name that is no C identifier or a body the firmware cannot
    drive (no motor, or more than MAX_MOTORS), BudgetError for a plan over budget.
    """
    from tinydsm.agent import memory_map

    name = c_identifier("name", robot.name)
    pins = robot.pins
    if not pins.motors:
        raise ConfigError("sas.actuators", list(robot.sas_actuators), "the firmware drives 1 or 2 motors; "
                                                                      "this body has none")
    if len(robot.sas_actuators) > MAX_MOTORS:
        raise ConfigError("sas.actuators", list(robot.sas_actuators),
                          f"the firmware drives at most {MAX_MOTORS} motors (a dsm_io command has two)")
    report = memory_map(robot).report()
    modules = [(row.name, row.used_bytes) for row in report.rows]
    if sum(b for _, b in modules) + report.unallocated_bytes != report.total_bytes:
        raise AssertionError("the budget report's rows do not add up to its total")  # a model defect
    sources = sorted(p for p in runtime_files() if p.endswith(".cpp"))
    return {
        "generator": GENERATOR, "robot": name, "abi": RUNTIME_ABI, "abi_header": ABI_HEADER,
        "board": pins.board, "uart": pins.uart, "uart_tx": pins.uart_tx, "uart_rx": pins.uart_rx,
        "baud": pins.baud, "motors": [{"name": n, "pwm": m.pwm, "dir": m.dir} for n, m in pins.motors],
        "seed": ExperimentConfig().seed if seed is None else seed, "image_bytes": report.total_bytes, "modules": modules,
        "unallocated_bytes": report.unallocated_bytes, "budget_bytes": report.budget_bytes,
        "policy": report.policy, "budget_line": budget_line(robot),
        "pwm_wrap": PWM_WRAP, "pwm_clock_hz": PWM_CLOCK_HZ, "pwm_hz": PWM_CLOCK_HZ // (PWM_WRAP + 1),
        "frame_sync": FRAME_SYNC, "frame_payload": FRAME_PAYLOAD, "frame_bytes": FRAME_BYTES,
        "frame_results": FRAME_RESULTS, "frame_state": FRAME_STATE, "frame_state_bytes": FRAME_STATE_BYTES,
        "runtime_sources": sources, "generated_sources": [f"generated/{n}" for n in GENERATED_FILES
                                                          if n.endswith(".cpp")],
    }


def render_project(robot: RobotConfig, seed: int | None = None) -> dict[str, bytes]:
    """Every file of the project by path (POSIX, relative), in a stable order. O(plan + runtime).

    Raises what firmware_context raises; renders everything before anything is written.
    """
    context = firmware_context(robot, seed)
    files = {path: render(f"pico/{template}", context).encode() for template, path in PROJECT_TEMPLATES.items()}
    files |= {f"generated/{n}": text.encode() for n, text in render_all(robot).items()}
    files |= runtime_files()
    return dict(sorted(files.items()))
