"""The Pico SDK firmware project of a robot: every file ``tinydsm generate`` writes, by path.

The project is self-contained: a copy of the ``csrc/`` runtime (``runtime/``: the C API's
header, ``src/`` and ``api/``; never the unit-test hooks of ``csrc/test/`` and
``tinydsm_test.h``, which the firmware must not link), the robot's
generated tables (``generated/``: render_all's files and ``dsm_firmware.hpp``, the wiring,
the link's timings and the budget) and the firmware (``src/``: the DSM loop, the HAL and the
pose link's frame parser). The firmware's sources are plain files, the same for every robot,
copied from ``tinydsm/codegen/firmware/``; only what varies per robot is rendered from
``tinydsm/codegen/templates/pico/`` (``dsm_firmware.hpp``, ``CMakeLists.txt``, ``README.md``)
through render.py's strict environment. So the same config gives the same bytes, and a
changed parameter changes only the lines of its tables.

The pose link's frame and the firmware's log lines are defined once, in ``tinydsm.link``
(frame.py, log.py); the PWM's period and duty in ``tinydsm.protocol.pwm``. The names are
re-exported here for the generator's users.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from tinydsm.config import rp2040
from tinydsm.config.naming import c_identifier
from tinydsm.config.pins import ADC_BITS, ADC_PINS
from tinydsm.config.experiment import ExperimentConfig
from tinydsm.model.errors import BudgetError, ConfigError
from tinydsm.model.kg import MOTOR, POSE_SENSOR
from tinydsm.model.memory.regions import MemoryMap
from tinydsm.model.params import MotorPins, RobotConfig
from tinydsm.plan.report import BudgetReport, budget_report
from tinydsm.protocol.frame import (
    FRAME_BYTES,
    FRAME_CODED,
    FRAME_DELIMITER,
    FRAME_PAYLOAD,
    FRAME_RESULTS,
    FRAME_STATE,
    FRAME_STATE_BYTES,
    encode_frame,
    frame_crc,
)
from tinydsm.protocol.pwm import pwm_setup

from .abi import ABI_HEADER, RUNTIME_ABI
from .render import GENERATED_FILES, GENERATOR, render, render_all

__all__ = ["FRAME_DELIMITER", "FRAME_CODED", "FRAME_PAYLOAD", "FRAME_BYTES", "FRAME_RESULTS", "FRAME_STATE", "FRAME_STATE_BYTES",
           "PROJECT_TEMPLATES", "FIRMWARE_DIR", "FIRMWARE_SOURCES", "LINK_SOURCES", "RUNTIME_DIR", "RUNTIME_PARTS",
           "RUNTIME_INCLUDE_DIRS", "RUNTIME_CALLS", "USB_CONNECT_WAIT_MS", "FIRMWARE_RAM_BYTES", "ram_spare", "check_ram",
           "Routes", "firmware_routes", "DRIVER_NAMES", "SOURCE_NAMES", "firmware_context", "firmware_files", "encode_frame", "frame_crc", "render_project", "budget_line"]

#: Template (under tinydsm/codegen/templates/pico/) -> path in the project, in writing order.
PROJECT_TEMPLATES = {"CMakeLists.txt": "CMakeLists.txt", "README.md": "README.md",
                     "dsm_firmware.hpp": "generated/dsm_firmware.hpp"}
#: The firmware's plain sources, copied into src/ as they are.
FIRMWARE_DIR = Path(__file__).resolve().parent / "firmware"
FIRMWARE_SOURCES = tuple(sorted(p.name for p in FIRMWARE_DIR.iterdir() if p.suffix in (".hpp", ".cpp")))
#: Those of them with no HAL (the tinydsm_link library): they also build for the host.
LINK_SOURCES = ("log_lines.cpp", "uart_frame.cpp")
#: The ADC's driver: built (with hardware_adc) only for a body with a sensor on an ADC pin.
ADC_SOURCE = "adc.cpp"
#: Where the copy of csrc/ goes.
RUNTIME_DIR = "runtime"
#: What of csrc/ the firmware is built from (the rest is the host's and the test image's: the
#: unit-test hooks), and its include path under RUNTIME_DIR (as native_build.INCLUDE_DIRS).
RUNTIME_PARTS = ("include/tinydsm.h", "src/", "api/")
RUNTIME_INCLUDE_DIRS = ("include", "src")
#: The tinydsm.h functions the firmware calls (main.cpp, store.cpp): what its link keeps of the
#: runtime, so the DSM core's flash is measured on them (toolchain.target_build, ``api``).
#: tests/codegen/test_firmware_calls.py reads the sources and the SDK build's ELF against it.
RUNTIME_CALLS = ("dsm_init", "dsm_step", "dsm_persist_boot", "dsm_persist_save")
#: With the USB log, how long the boot waits for a host to open the CDC port, so the budget
#: and boot lines are not lost to a terminal opened a moment late.
USB_CONNECT_WAIT_MS = 2_000
#: The most RAM the SDK firmware takes beside the DSM image, by [firmware] log: the vector
#: table, .data (with the SDK's RAM functions: tinyusb's too with the USB log), the rest of
#: .bss and the SDK's 2 KiB heap. The SDK's linker script puts all of them and the image in
#: the 256 KiB main SRAM (the two 4 KiB scratch banks hold the stacks), so an image larger than
#: the rest does not link, whatever the [memory] budget says. The bounds are the SDK builds'
#: figures with room for more actuators' log and routing buffers; tests/codegen/test_generate_sdk.py
#: checks every build it makes is within its bound ("none" has the link's: no stdio driver).
FIRMWARE_RAM_BYTES = {"usb": 12_288, "link": 6_144, "none": 6_144}
_CSRC = Path(__file__).resolve().parents[2] / "csrc"
#: The PWM figures the README quotes: at the RP2040's default clk_sys (the firmware derives
#: its own from clock_get_hz at boot).
_DEFAULT_CLK_SYS_HZ = rp2040.SDK_CLOCK_HZ


def firmware_files() -> dict[str, bytes]:
    """The firmware's plain sources by path under src/, sorted."""
    return {f"src/{name}": (FIRMWARE_DIR / name).read_bytes() for name in FIRMWARE_SOURCES}


def runtime_files(csrc: Path = _CSRC) -> dict[str, bytes]:
    """The firmware's runtime sources (RUNTIME_PARTS of csrc/) by path under RUNTIME_DIR, sorted."""
    rel = ((p, p.relative_to(csrc).as_posix()) for p in sorted(csrc.rglob("*")) if p.suffix in (".h", ".hpp", ".cpp"))
    return {f"{RUNTIME_DIR}/{r}": p.read_bytes() for p, r in rel if r.startswith(RUNTIME_PARTS)}


def budget_line(robot: RobotConfig, report: BudgetReport | None = None) -> str:
    """The boot line: the DSM image's bytes per module, from the memory model's report
    (``report``, the robot's own when not given: the plan is not placed twice).

    Raises BudgetError naming the region when the plan is over budget (memory_map).
    """
    from tinydsm.model.agent import memory_map

    report = budget_report(memory_map(robot)) if report is None else report
    parts = [f"{row.name} {row.used_bytes}" for row in report.rows]
    if report.unallocated_bytes:
        parts.append(f"unallocated {report.unallocated_bytes}")
    return (f"tinydsm {robot.name}: DSM image {report.total_bytes} B = {' + '.join(parts)} "
            f"(budget {report.budget_bytes} B, policy {report.policy})")


def ram_spare(robot: RobotConfig, image_bytes: int) -> int:
    """Bytes of the RP2040's main SRAM left beside a DSM image of ``image_bytes`` and the
    firmware's own RAM (FIRMWARE_RAM_BYTES of its log); negative when the project would not
    link (``tinydsm budget`` reports it, check_ram refuses it). O(1)."""
    return rp2040.RAM_BYTES - FIRMWARE_RAM_BYTES[robot.firmware.log] - image_bytes


def check_ram(robot: RobotConfig, image_bytes: int) -> None:
    """Raise BudgetError naming ``memory.sdk_reserved_bytes`` when a DSM image of
    ``image_bytes`` and the firmware's own RAM (FIRMWARE_RAM_BYTES of its log) exceed the
    RP2040's main SRAM: the project would not link. The reservation that sizes every plan
    for the firmware is named. O(1)."""
    need = image_bytes + FIRMWARE_RAM_BYTES[robot.firmware.log]
    if ram_spare(robot, image_bytes) < 0:
        reserve = robot.memory.sram_bytes - (rp2040.RAM_BYTES - FIRMWARE_RAM_BYTES[robot.firmware.log])
        raise BudgetError("memory.sdk_reserved_bytes", robot.memory.sdk_reserved_bytes,
                          f"leaves the firmware too little RAM: its DSM image of {image_bytes:,} B and the "
                          f"firmware's own (at most {FIRMWARE_RAM_BYTES[robot.firmware.log]:,} B with [firmware] log "
                          f"= '{robot.firmware.log}') need {need:,} B of the RP2040's {rp2040.RAM_BYTES:,} B main "
                          f"SRAM, where the image must lie; reserve {reserve:,} B or more, or shrink the body")


@dataclass(frozen=True)
class Routes:
    """What the firmware drives and reads, from the config's [sas], KG types and [pins]:
    ``actuators`` and ``sensors`` are the routing tables, one row per [sas] entry in [sas]
    order (the index a dsm_io command and read_scalar use): (name, type, driver, unit), the
    driver one of DRIVER_NAMES and the unit its index among that driver's pins; the sensors'
    driver is one of SOURCE_NAMES: ``link`` (the pose UART) or ``adc``."""

    motors: tuple[tuple[str, MotorPins], ...]  #: the H-bridges, in [sas] order
    leds: tuple[tuple[str, int], ...]  #: the LEDs' PWM GPIOs, in [sas] order
    adcs: tuple[tuple[str, int], ...]  #: the ADC sensors' GPIOs, in [sas] order
    actuators: tuple[tuple[str, str, str, int], ...]
    sensors: tuple[tuple[str, str, str, int], ...]
    left_out: tuple[tuple[str, str], ...]  #: (name, type) of the actuators with no driver


#: The routing tables' drivers (dsm_firmware.hpp's Driver and Source enums, in this order).
DRIVER_NAMES = ("none", "motor", "led")
SOURCE_NAMES = ("link", "adc")


def firmware_routes(robot: RobotConfig) -> Routes:
    """The robot's drivers and routing tables (Routes). O(actuators + sensors).

    A [sas] actuator of type 'motor' is an H-bridge, one of type 'led' a PWM output; one of
    another type has no driver and is left out. A sensor whose type's source is 'adc' is read on
    its ADC pin, a 'uart' one on the pose link. Any number of motors: each is a (PWM, direction)
    pin pair and a command of its own. Raises ConfigError naming the robot when it has no
    actuator the firmware can drive, or naming ``pins.<name>`` when an actuator or ADC sensor
    has no pins.
    """
    types = dict(robot.kg_actuators)
    pins = robot.pins
    motors, leds, adcs = dict(pins.motors), dict(getattr(pins, "leds", ())), dict(getattr(pins, "adcs", ()))
    actuators, left_out, counts = [], [], {"motor": 0, "led": 0}
    for a in robot.sas_actuators:
        kind = types.get(a, "?")
        if kind not in counts:
            actuators.append((a, kind, "none", 0))
            left_out.append((a, kind))
            continue
        if a not in (motors if kind == MOTOR else leds):
            raise ConfigError(f"pins.{a}", None, f"is required: the firmware drives this {kind}")
        actuators.append((a, kind, kind, counts[kind]))
        counts[kind] += 1
    if not counts["motor"] + counts["led"]:
        body = ", ".join(f"{a} is type '{t}'" for a, t in left_out) or "the body has no actuator"
        raise ConfigError("sas.actuators", list(robot.sas_actuators),
                          f"robot {robot.name} has nothing the firmware can drive: it drives actuators of "
                          f"type '{MOTOR}' and 'led', and {body}")
    sensor_types, sources = dict(robot.kg_sensors), dict(getattr(pins, "sources", ()))
    sensors = []
    for s in robot.sas_sensors:
        kind, source = sensor_types.get(s, "?"), sources.get(s, "uart" if sensor_types.get(s) == POSE_SENSOR else "?")
        if source == "adc":
            if s not in adcs:
                raise ConfigError(f"pins.{s}", None, "is required: the firmware reads this sensor on an ADC pin")
            sensors.append((s, kind, "adc", list(adcs).index(s)))
        elif kind == POSE_SENSOR:
            sensors.append((s, kind, "link", 0))
        else:
            raise ConfigError("sas.sensors", s, f"has type '{kind}', which the firmware has no source for: it "
                                                 f"reads pose packets on the UART link and scalars on an ADC pin")
    return Routes(motors=tuple((m, motors[m]) for m, _, d, _ in actuators if d == MOTOR),
                  leds=tuple((n, leds[n]) for n, _, d, _ in actuators if d == "led"),
                  adcs=tuple((n, adcs[n]) for n, _, d, _ in sensors if d == "adc"),
                  actuators=tuple(actuators), sensors=tuple(sensors), left_out=tuple(left_out))


def firmware_context(robot: RobotConfig, seed: int | None = None, memory: MemoryMap | None = None) -> dict[str, object]:
    """The variables of the pico/ templates; ``seed`` the DSM's (default the experiments'
    default seed, as ``tinydsm run``); ``memory`` the robot's placed plan (memory_map), made
    here when not given. O(plan).

    Raises ConfigError for a name that is no C identifier, a seed outside uint64, or a body the firmware cannot
    drive (firmware_routes), BudgetError for a plan over budget or an image the board's RAM
    cannot hold beside the firmware (check_ram).
    """
    from tinydsm.model import persist
    from tinydsm.model.agent import EVENTS, memory_map

    name = c_identifier("name", robot.name)
    if seed is not None and not 0 <= seed < 1 << 64:  # SEED is a uint64_t literal: -1 would be 2**64 - 1
        raise ConfigError("seed", seed, "must be in [0, 2**64)")
    pins = robot.pins
    routes = firmware_routes(robot)
    report = budget_report(memory_map(robot) if memory is None else memory)
    check_ram(robot, report.total_bytes)
    modules = [(row.name, row.used_bytes) for row in report.rows]
    if sum(b for _, b in modules) + report.unallocated_bytes != report.total_bytes:
        raise AssertionError("the budget report's rows do not add up to its total")  # a model defect
    sources = sorted(p for p in runtime_files() if p.endswith(".cpp"))
    geo = persist.robot_geometry(robot, report.total_bytes)
    fw = robot.firmware
    div, top = pwm_setup(_DEFAULT_CLK_SYS_HZ, fw.pwm_hz)
    return {
        "generator": GENERATOR, "robot": name, "abi": RUNTIME_ABI, "abi_header": ABI_HEADER,
        "board": pins.board, "uart": pins.uart, "uart_tx": pins.uart_tx, "uart_rx": pins.uart_rx,
        "baud": pins.baud, "motors": [{"name": n, "pwm": m.pwm, "dir": m.dir} for n, m in routes.motors],
        "leds": [{"name": n, "pwm": p} for n, p in routes.leds],
        "adcs": [{"name": n, "pin": p, "input": p - ADC_PINS[0]} for n, p in routes.adcs],
        "actuator_routes": [{"name": n, "type": t, "driver": d, "unit": u} for n, t, d, u in routes.actuators],
        "sensor_routes": [{"name": n, "type": t, "source": d, "unit": u} for n, t, d, u in routes.sensors],
        # a body with no sensor on the link never reads a frame (nor times out waiting for one)
        "pose_link": any(d == "link" for _, _, d, _ in routes.sensors),
        "driver_names": DRIVER_NAMES, "source_names": SOURCE_NAMES, "adc_bits": ADC_BITS,
        "left_out": [{"name": n, "type": t} for n, t in routes.left_out],
        "seed": ExperimentConfig().seed if seed is None else seed, "image_bytes": report.total_bytes, "modules": modules,
        "unallocated_bytes": report.unallocated_bytes, "budget_bytes": report.budget_bytes,
        "policy": report.policy, "budget_line": budget_line(robot, report),
        "pwm_hz": fw.pwm_hz, "pwm_clock_hz": _DEFAULT_CLK_SYS_HZ, "pwm_top": top, "pwm_div": div,
        "log": fw.log, "link_timeout_ms": fw.link_timeout_ms, "watchdog_ms": fw.watchdog_ms,
        "usb_connect_wait_ms": USB_CONNECT_WAIT_MS,
        "frame_payload": FRAME_PAYLOAD, "frame_coded": FRAME_CODED, "frame_bytes": FRAME_BYTES,
        "store_slots": [geo.slot_name(i) for i in range(geo.slots)],
        "boot_reasons": [persist.BOOT_REASONS[k] for k in sorted(persist.BOOT_REASONS)],
        "snapshot_events": [EVENTS.index(e) + 1 for e in persist.LEARNING_EVENTS],
        "runtime_sources": sources, "runtime_include_dirs": [f"{RUNTIME_DIR}/{d}" for d in RUNTIME_INCLUDE_DIRS],
        "generated_sources": [f"generated/{n}" for n in GENERATED_FILES if n.endswith(".cpp")],
        "link_sources": [f"src/{n}" for n in LINK_SOURCES],
        # the ADC's driver (and hardware_adc) only for a body with a sensor on an ADC pin
        "firmware_sources": [f"src/{n}" for n in FIRMWARE_SOURCES if n.endswith(".cpp") and n not in LINK_SOURCES
                             and (n != ADC_SOURCE or routes.adcs)],
    }


def render_project(robot: RobotConfig, seed: int | None = None) -> dict[str, bytes]:
    """Every file of the project by path (POSIX, relative), in a stable order. O(plan + runtime).

    Raises what firmware_context raises; renders everything before anything is written.
    """
    from tinydsm.model.agent import memory_map

    memory = memory_map(robot)  # the plan computed whole, sized and placed once, for every file
    context = firmware_context(robot, seed, memory)
    files = {path: render(f"pico/{template}", context).encode() for template, path in PROJECT_TEMPLATES.items()}
    files |= {f"generated/{n}": text.encode() for n, text in render_all(robot, memory=memory).items()}
    files |= firmware_files()
    files |= runtime_files()
    return dict(sorted(files.items()))
