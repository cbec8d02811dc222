"""``tinydsm generate``: the Pico project is deterministic, minimal in its diffs, compiles
for the host and the Cortex-M0+, and bad input writes nothing (exit 2, one line)."""

from __future__ import annotations

import hashlib
import re
import shutil
import subprocess
from importlib import resources
from pathlib import Path

import jinja2
import pytest

from tinydsm.codegen.pico import PROJECT_TEMPLATES, firmware_context, firmware_routes, render_project
from tinydsm.codegen.render import render
from tinydsm.model.agent import memory_map
from tinydsm.cli import main
from tinydsm.cli.commands.generate import MANIFEST, read_manifest
from tinydsm.config.robot import load_robot
from tinydsm.model.errors import BudgetError, ConfigError
from tinydsm.toolchain.native_build import TARGET_FLAGS
from tinydsm.plan.report import budget_report

BUILTIN = resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text()
TEMPLATES = Path(__file__).resolve().parents[2] / "tinydsm" / "codegen" / "templates" / "pico"
HOST_FLAGS = ("-std=c++17", "-Wall", "-Wextra", "-Wconversion", "-Werror", "-fno-exceptions", "-fno-rtti")


def config(tmp_path: Path, text: str, name: str = "robot.toml") -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def generate(tmp_path: Path, *argv: str) -> tuple[int, Path]:
    out = tmp_path / "fw"
    return main(["generate", "-o", str(out), *argv]), out


def tree(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def project(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("gen") / "fw"
    assert main(["generate", "-o", str(out)]) == 0
    return out


# -- the contents --------------------------------------------------------------------------

def test_the_project_holds_the_runtime_the_tables_and_the_firmware(project):
    files = tree(project)
    csrc = Path(__file__).resolve().parents[2] / "csrc"
    for src in csrc.rglob("*"):
        rel = src.relative_to(csrc).as_posix()
        if src.suffix in (".h", ".hpp", ".cpp") and not _unit_hook_source(rel):
            assert files[f"runtime/{rel}"] == src.read_bytes()


def _unit_hook_source(rel: str) -> bool:
    """A csrc/ file of the equality tests' unit hooks (host and bare test image only)."""
    return rel.startswith("test/") or rel == "include/tinydsm_test.h"


def test_the_firmware_has_no_unit_test_hook(project):
    """Without the SDK: the project copies no hook source nor their header, its CMake lists
    none, and no source it builds includes the header (the SDK test checks the ELF)."""
    files = tree(project)
    assert not [p for p in files if p.startswith("runtime/") and _unit_hook_source(p.removeprefix("runtime/"))]
    assert {p for p in files if p.startswith("runtime/api/")} == {"runtime/api/agent.cpp", "runtime/api/codes.cpp"}
    cmake = files["CMakeLists.txt"].decode()
    core = cmake[cmake.index("add_library(tinydsm_core"):].split(")", 1)[0].split()[2:]
    assert core and not [s for s in core if "test" in s.split("/")]
    assert {s for s in core if s.startswith("runtime/")} == {p for p in files if p.startswith("runtime/")
                                                            and p.endswith(".cpp")}
    assert not [p for p, data in files.items()
                if p.endswith((".h", ".hpp", ".cpp")) and b'#include "tinydsm_test.h"' in data]
    for path in (*PROJECT_TEMPLATES.values(), "generated/dsm_layouts.hpp", "generated/dsm_config.hpp",
                 "generated/dsm_config.cpp", MANIFEST):
        assert path in files
    assert read_manifest(project) == {p: hashlib.sha256(d).hexdigest() for p, d in files.items() if p != MANIFEST}


def test_the_cmake_project_uses_the_sdk_by_reference(project):
    cmake = (project / "CMakeLists.txt").read_text()
    assert re.search(r"if\(NOT DEFINED ENV\{PICO_SDK_PATH\} AND NOT DEFINED PICO_SDK_PATH\)\s*\n\s*message\(FATAL_ERROR",
                     cmake)
    assert cmake.index("set(PICO_BOARD pico)") < cmake.index('include("${PICO_SDK_PATH}/external/pico_sdk_import.cmake")')
    assert "add_library(tinydsm_core STATIC" in cmake and "pico_add_extra_outputs(millirobot_firmware)" in cmake
    assert re.search(r"target_link_libraries\(millirobot_firmware tinydsm_core .*pico_stdlib hardware_pwm hardware_uart "
                     r"hardware_flash pico_flash\)",
                     cmake)
    listed = set(re.findall(r"^\s+(runtime/\S+\.cpp)$", cmake, re.M))
    assert listed == {p for p in tree(project) if p.startswith("runtime/") and p.endswith(".cpp")}
    assert not any(name.endswith("pico_sdk_import.cmake") for name in tree(project))


def test_the_image_and_the_budget_line_are_the_reports():
    robot = load_robot()
    report = budget_report(memory_map(robot))
    header = render_project(robot)["generated/dsm_firmware.hpp"].decode()
    assert f"constexpr uint32_t IMAGE_BYTES = {report.total_bytes}u;" in header
    for row in report.rows:
        assert f"constexpr uint32_t {row.name.upper()}_BYTES = {row.used_bytes}u;" in header
        assert f"{row.name} {row.used_bytes}" in header
    assert "uint8_t dsm_image[fw::IMAGE_BYTES];" in render_project(robot)["src/main.cpp"].decode()


def test_the_budget_line_and_pwm_figures_docs_generate_md_quotes_are_computed():
    """docs/generate.md's budget line is the built-in robot's, and its PWM figures are
    tinydsm.protocol.pwm's: 6,250 and 10,000 steps at 20 kHz (125 and 200 MHz), and at least
    120 anywhere in [firmware] pwm_hz's range at clk_sys 12 to 266 MHz."""
    from tinydsm.codegen.pico import budget_line
    from tinydsm.config.robot import FIRMWARE_RANGES
    from tinydsm.protocol.pwm import pwm_setup

    doc = (Path(__file__).resolve().parents[2] / "docs" / "generate.md").read_text()
    assert f"\n{budget_line(load_robot())}\n" in doc
    assert pwm_setup(125_000_000, 20_000) == (1, 6250) and pwm_setup(200_000_000, 20_000) == (1, 10_000)
    assert "20 kHz: divider 1, 6,250 steps; at SDK 2.x's optional 200 MHz: divider 1, 10,000 steps." in doc
    lo, hi = FIRMWARE_RANGES["pwm_hz"]
    steps = min(pwm_setup(clk, hz)[1] for clk in (12_000_000, 266_000_000) for hz in (lo, hi))
    assert steps == 120 and all(pwm_setup(clk, hz)[0] for clk in (12_000_000, 266_000_000) for hz in (lo, hi))
    assert f"{lo} Hz to {hi // 1000} kHz is" in doc and f"at least {steps} duty steps" in doc


def test_an_image_the_board_s_ram_cannot_hold_beside_the_firmware_is_refused():
    """The plan fits the default budget (264 KiB - 16 KiB), but the SDK's linker puts the image,
    .data, .bss and the heap in the 256 KiB main SRAM: the millirobot with 2,463 more ML skills
    (a 253,912 B image) does not link with the USB log (region RAM overflowed, in an SDK build). The
    generator refuses it, naming the reservation that would size the plan for the firmware."""
    import dataclasses

    from tinydsm.codegen.pico import FIRMWARE_RAM_BYTES, check_ram
    from tinydsm.config import rp2040
    from tinydsm.plan.scale import with_copies

    robot = with_copies(load_robot(), "ML", 2463)
    with pytest.raises(BudgetError) as e:
        render_project(robot)
    assert e.value.key == "memory.sdk_reserved_bytes" and e.value.value == 16_384
    assert "DSM image of 253,912 B" in str(e.value) and "reserve 20,480 B or more" in str(e.value)
    for log, room in FIRMWARE_RAM_BYTES.items():
        body = dataclasses.replace(robot, firmware=dataclasses.replace(robot.firmware, log=log))
        check_ram(body, rp2040.RAM_BYTES - room)  # the largest image that links
        with pytest.raises(BudgetError):
            check_ram(body, rp2040.RAM_BYTES - room + 1)
    # the reservation it names sizes the budget to what links: the plan is then over budget
    reserved = dataclasses.replace(robot, memory=dataclasses.replace(robot.memory, sdk_reserved_bytes=20_480))
    assert reserved.memory.budget_bytes == rp2040.RAM_BYTES - FIRMWARE_RAM_BYTES["usb"]
    with pytest.raises(BudgetError, match="budget"):
        render_project(reserved)
    doc = " ".join((Path(__file__).resolve().parents[2] / "docs" / "generate.md").read_text().split())
    assert (f"{FIRMWARE_RAM_BYTES['usb']:,} B with the USB log, {FIRMWARE_RAM_BYTES['link']:,} B with the link's "
            f"or none" in doc and FIRMWARE_RAM_BYTES["none"] == FIRMWARE_RAM_BYTES["link"])
    assert "2,463 more ML skills (253,912 B)" in doc and "`reserve 20,480 B or more`" in doc


def test_the_readme_tables_the_pins(project):
    readme = (project / "README.md").read_text()
    for row in ("| motor `m1` PWM (duty) | 2 |", "| motor `m2` direction (high: negative force) | 5 |",
                "| link UART0 TX (to the radio's RX) | 0 |", "| link UART0 RX (from the radio's TX) | 1 |"):
        assert row in readme


@pytest.mark.parametrize("example", [None, "led-robot.toml", "millirobot-led.toml"])
def test_the_readme_names_every_line_the_firmware_prints(example):
    """The README's "What it prints" names each of tinydsm.protocol.log's lines the firmware
    can print (the scalar line only for a body with an ADC sensor; the pose and timeout lines,
    and the pose link's frame, only for one with a sensor on the link) and shows the budget
    line; a link timeout stops the motors only of a body that has them."""
    from tinydsm.protocol import log

    robot = load_robot(None if example is None else Path(__file__).resolve().parents[2] / "examples" / example)
    readme = render_project(robot)["README.md"].decode()
    link, prints = readme.split("## The pose link", 1)[1].split("## What it prints", 1)
    routes = firmware_routes(robot)
    adc, pose = bool(routes.adcs), any(source == "link" for _, _, source, _ in routes.sensors)
    for tag in (*log.LINES, *log.STORE_LINES):
        assert (f"`{tag}" in prints) == {"scalar": adc, "pose": pose, "timeout": pose}.get(tag, True), tag
    assert f"\n{log.BUDGET_TAG} {robot.name}: DSM image " in prints
    assert ("CRC-16/CCITT-FALSE" in link) == pose and ("never asks for a pose" in link) == (not pose)
    assert ("the motors stop" in link) == (pose and bool(routes.motors))


@pytest.mark.parametrize("template", sorted(PROJECT_TEMPLATES))
def test_a_missing_variable_is_an_error(template):
    context = firmware_context(load_robot())
    used = [k for k in context if re.search(rf"\b{k}\b", (TEMPLATES / f"{template}.j2").read_text())]
    assert used, template
    del context[used[0]]
    with pytest.raises(jinja2.UndefinedError):
        render(f"pico/{template}", context)


# -- determinism and minimal diffs ----------------------------------------------------------

def test_generating_twice_gives_identical_bytes(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["generate", "-o", str(a)]) == 0 and main(["generate", "-o", str(b)]) == 0
    assert tree(a) == tree(b)
    first = tree(a)
    assert main(["generate", "-o", str(a)]) == 0  # over its own earlier output
    assert tree(a) == first


def test_a_changed_parameter_changes_only_its_tables(tmp_path):
    edited = BUILTIN.replace("N_init = 50.0", "N_init = 40.0", 1)
    assert edited != BUILTIN
    a = render_project(load_robot(config(tmp_path, BUILTIN, "a.toml")))
    b = render_project(load_robot(config(tmp_path, edited, "b.toml")))
    changed = {p for p in a if a[p] != b[p]}
    # the IM table's entry, and the plan hash, which covers the config (an image of
    # another config is refused: dsm_check_image)
    assert changed == {"generated/dsm_config.cpp", "generated/dsm_config.hpp"}
    diffs = {}
    for path in changed:
        old, new = a[path].decode().splitlines(), b[path].decode().splitlines()
        assert len(old) == len(new)
        diffs[path] = [(o, n) for o, n in zip(old, new) if o != n]
    assert diffs["generated/dsm_config.cpp"] == [("    c.im.N_init = 3276800;", "    c.im.N_init = 2621440;")]
    assert [o.split(" = ")[0] for o, _ in diffs["generated/dsm_config.hpp"]] == ["constexpr uint32_t PLAN_HASH"]


def test_a_moved_pin_changes_only_its_lines(tmp_path):
    a = render_project(load_robot())
    b = render_project(load_robot(config(tmp_path, BUILTIN + "\n[pins]\nm2 = { pwm = 6, dir = 7 }\n")))
    changed = {p for p in a if a[p] != b[p]}
    assert changed == {"generated/dsm_firmware.hpp", "README.md"}
    lines = {"generated/dsm_firmware.hpp": 1, "README.md": 2}  # the MOTORS entry; the pin table's rows
    for path in changed:
        old, new = a[path].decode().splitlines(), b[path].decode().splitlines()
        assert len(old) == len(new)
        assert all("4" in o or "5" in o for o, n in zip(old, new) if o != n)
        assert sum(o != n for o, n in zip(old, new)) == lines[path]


# -- the [pins] table -------------------------------------------------------------------------

def test_the_default_pins_are_the_millirobots():
    pins = load_robot().pins
    assert (pins.board, pins.uart, pins.uart_tx, pins.uart_rx, pins.baud) == ("pico", 0, 0, 1, 115_200)
    assert [(n, m.pwm, m.dir) for n, m in pins.motors] == [("m1", 2, 3), ("m2", 4, 5)]


@pytest.mark.parametrize("table, key", [
    ("m1 = { pwm = 2, dir = 2 }", "pins.m1.dir"),
    ("m2 = { pwm = 3, dir = 5 }", "pins.m2.pwm"),
    ("m1 = { pwm = 0, dir = 3 }", "pins.m1.pwm"),
    ("m1 = { pwm = 30, dir = 3 }", "pins.m1.pwm"),
    ("uart_tx = 4", "pins.uart_tx"),
    ("uart = 1", "pins.m2.pwm"),  # UART1's default TX, GPIO 4, is m2's default PWM
    ("uart = 2", "pins.uart"),
    ("baud = 1234", "pins.baud"),
    ("m3 = { pwm = 8, dir = 9 }", "pins.m3"),
    ("m1 = { pwm = 8, dir = 9, brake = 10 }", "pins.m1.brake"),
    ("board = \"a b\"", "pins.board"),
])
def test_bad_pins_are_refused_naming_the_key(tmp_path, table, key):
    with pytest.raises(ConfigError) as exc:
        load_robot(config(tmp_path, BUILTIN + f"\n[pins]\n{table}\n"))
    assert exc.value.key == key


def test_the_uart_pins_follow_the_gpio_function_table(tmp_path):
    robot = load_robot(config(tmp_path, BUILTIN + "\n[pins]\nuart = 1\nuart_tx = 8\nuart_rx = 9\n"))
    assert (robot.pins.uart, robot.pins.uart_tx, robot.pins.uart_rx) == (1, 8, 9)
    with pytest.raises(ConfigError, match="UART1 RX is on GPIO 5, 9, 21, 25 only"):
        load_robot(config(tmp_path, BUILTIN + "\n[pins]\nuart = 1\nuart_tx = 8\nuart_rx = 1\n"))


# -- bad input: exit 2, one line, nothing written ------------------------------------------------

@pytest.mark.parametrize("text, key", [
    (BUILTIN.replace('name = "millirobot"', 'name = "two words"', 1), "name"),
    (BUILTIN + "\n[pins]\nm2 = { pwm = 2, dir = 7 }\n", "pins.m2.pwm"),
    (BUILTIN.replace("[memory]\n", "[memory]\nsram_bytes = 17000\n", 1), "memory.sram_bytes"),
])
def test_bad_input_writes_nothing(tmp_path, capsys, text, key):
    rc, out = generate(tmp_path, "--config", config(tmp_path, text))
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and f"error: {key}" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["robot.toml"]  # no staging folder left either


def test_an_over_budget_config_names_the_region(tmp_path, capsys):
    path = config(tmp_path, BUILTIN.replace("[memory]\n", "[memory]\nsram_bytes = 17000\n", 1))
    assert generate(tmp_path, "--config", path)[0] == 2
    with pytest.raises(BudgetError) as exc:  # the memory map's own refusal, word for word
        memory_map(load_robot(path))
    err = capsys.readouterr().err
    assert "does not fit: region " in str(exc.value) and f"error: {exc.value}" in err


# -- it compiles: host and Cortex-M0+ ----------------------------------------------------------------

def _sources(project: Path) -> list[Path]:
    """The core's and the parser's sources: everything but main.cpp, which needs the SDK."""
    return [*sorted((project / "runtime").rglob("*.cpp")), project / "generated" / "dsm_config.cpp",
            project / "generated" / "dsm_skills.cpp", project / "src" / "uart_frame.cpp"]


def _includes(project: Path) -> list[str]:
    return [f"-I{project / d}" for d in ("runtime/include", "runtime/src", "generated", "src")]


@pytest.mark.skipif(shutil.which("g++") is None, reason="no host g++")
def test_the_core_and_the_parser_compile_for_the_host(project, tmp_path):
    probe = tmp_path / "firmware_header.cpp"  # the firmware header's static_asserts, too
    probe.write_text('#include "dsm_firmware.hpp"\n#include "uart_frame.hpp"\n')
    for src in [*_sources(project), probe]:
        subprocess.run(["g++", *HOST_FLAGS, *_includes(project), "-c", str(src), "-o", str(tmp_path / "x.o")],
                       check=True, capture_output=True, text=True)


@pytest.mark.skipif(shutil.which("arm-none-eabi-g++") is None, reason="no arm-none-eabi-g++ (scripts/toolchain)")
def test_the_core_and_the_parser_cross_compile_for_the_m0plus(project, tmp_path):
    flags = ("-mcpu=cortex-m0plus", "-mthumb", "-Os", "-Wall", "-Wextra", "-Werror", "-fno-exceptions", "-fno-rtti",
             "-std=c++17")
    assert set(flags) <= set(TARGET_FLAGS) | {"-std=c++17"}
    probe = tmp_path / "firmware_header.cpp"
    probe.write_text('#include "dsm_firmware.hpp"\n')
    for src in [*_sources(project), probe]:
        subprocess.run(["arm-none-eabi-g++", *flags, *_includes(project), "-c", str(src),
                        "-o", str(tmp_path / "x.o")], check=True, capture_output=True, text=True)


# -- what the firmware drives: the actuators of type motor -----------------------------------------

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
LED_AND_MOTORS = (EXAMPLES / "led-and-motors.toml").read_text()


def test_a_led_beside_the_motors_is_driven(tmp_path, capsys):
    rc, out = generate(tmp_path, "--config", str(EXAMPLES / "led-and-motors.toml"))
    printed = capsys.readouterr().out
    assert rc == 0 and "left out" not in printed
    header = (out / "generated" / "dsm_firmware.hpp").read_text()
    assert "constexpr uint32_t N_MOTORS = 2u;" in header and "constexpr uint32_t N_LEDS = 1u;" in header
    assert "{/*pwm=*/2u, /*dir=*/3u},  // m1" in header and "{/*pwm=*/4u, /*dir=*/5u},  // m2" in header
    assert "{/*pwm=*/6u},  // led" in header  # the first LED's default, past the motors' pins
    # command k drives the k-th [sas] actuator: led, m1, m2
    routes = header[header.index("ACTUATORS = {{"):].split("}};")[0]
    assert re.findall(r"\{Driver::(\w+), (\d+)u\},  // (\w+)", routes) == [("LED", "0", "led"), ("MOTOR", "0", "m1"),
                                                                          ("MOTOR", "1", "m2")]
    readme = (out / "README.md").read_text()
    assert "Left out" not in readme and "| LED `led` PWM (duty) | 6 |" in readme
    assert "| motor `m1` PWM (duty) | 2 |" in readme and "| motor `m2` PWM (duty) | 4 |" in readme


#: An actuator of a type a user declares in [types]: the firmware has no driver for it.
LAMP_TYPE = """
[types.actuators.lamp]
command = { level = { format = "q16", range = [0.0, 1.0] }, tau_ms = { format = "int", range = [0, 8000] } }
"""


def test_an_actuator_the_firmware_has_no_driver_for_is_left_out_and_said_so(tmp_path, capsys):
    text = LED_AND_MOTORS.replace('led = "led"', 'led = "lamp"').replace("[[skills]]", LAMP_TYPE + "\n[[skills]]", 1)
    rc, out = generate(tmp_path, "--config", config(tmp_path, text))
    printed = capsys.readouterr().out
    assert rc == 0 and "left out led (type lamp): the firmware drives actuators of type 'motor' and 'led' only" in printed
    header = (out / "generated" / "dsm_firmware.hpp").read_text()
    assert "{Driver::NONE, 0u},  // led (type lamp)" in header and "constexpr uint32_t N_LEDS = 0u;" in header
    assert "Left out: `led` (type `lamp`)." in (out / "README.md").read_text()
    with pytest.raises(ConfigError) as exc:
        load_robot(config(tmp_path, text + "\n[pins]\nled = { pwm = 8 }\n"))
    assert exc.value.key == "pins.led" and "type 'lamp', which the firmware has no driver for" in str(exc.value)


def test_the_motors_get_the_default_pins_wherever_the_led_is_listed(tmp_path):
    for order in ('["m1", "led", "m2"]', '["m1", "m2", "led"]'):
        robot = load_robot(config(tmp_path, LED_AND_MOTORS.replace('["led", "m1", "m2"]', order)))
        assert [(n, m.pwm, m.dir) for n, m in robot.pins.motors] == [("m1", 2, 3), ("m2", 4, 5)]
        assert robot.pins.leds == (("led", 6),) and firmware_routes(robot).left_out == ()
    robot = load_robot(config(tmp_path, LED_AND_MOTORS + "\n[pins]\nm2 = { pwm = 2, dir = 3 }\nm1 = { pwm = 6, dir = 7 }\n"
                                                         "led = { pwm = 8 }\n"))
    assert [(n, m.pwm, m.dir) for n, m in firmware_routes(robot).motors] == [("m1", 6, 7), ("m2", 2, 3)]


@pytest.mark.parametrize("actuators, problem", [
    ('["led"]', "robot led_and_motors has nothing the firmware can drive: it drives actuators of type 'motor' "
                "and 'led', and led is type 'lamp'"),
    ("[]", "robot led_and_motors has nothing the firmware can drive: it drives actuators of type 'motor' "
           "and 'led', and the body has no actuator"),
])
def test_a_body_with_nothing_to_drive_is_refused_naming_it(tmp_path, capsys, actuators, problem):
    text = LED_AND_MOTORS.replace('led = "led"', 'led = "lamp"').replace("[[skills]]", LAMP_TYPE + "\n[[skills]]", 1)
    path = config(tmp_path, text.replace('actuators = ["led", "m1", "m2"]', f"actuators = {actuators}"))
    rc, out = generate(tmp_path, "--config", path)
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and f"error: sas.actuators = {actuators.replace(chr(34), chr(39))}: {problem}" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["robot.toml"]


def test_three_motors_are_driven_each_on_its_pins(tmp_path, capsys):
    """A motor past the two with default pins needs its [pins]; then each is a route of its own."""
    three = LED_AND_MOTORS.replace('led = "led"', 'led = "motor"')
    with pytest.raises(ConfigError, match=r"pins.m2: is required: the firmware drives this motor"):
        render_project(load_robot(config(tmp_path, three)))
    robot = load_robot(config(tmp_path, three + "\n[pins]\nm2 = { pwm = 6, dir = 7 }\n"))
    routes = firmware_routes(robot)
    assert [(n, m.pwm, m.dir) for n, m in routes.motors] == [("led", 2, 3), ("m1", 4, 5), ("m2", 6, 7)]
    assert [(d, u) for _, _, d, u in routes.actuators] == [("motor", 0), ("motor", 1), ("motor", 2)]
    header = render_project(robot)["generated/dsm_firmware.hpp"].decode()
    assert "constexpr uint32_t N_MOTORS = 3u;" in header


@pytest.mark.parametrize("entry, missing", [("{ pwm = 10 }", "dir"), ("{ dir = 11 }", "pwm")])
def test_a_motor_past_the_defaults_gets_no_pin_it_was_not_given(tmp_path, capsys, entry, missing):
    """Only the first two motors have default pins: a third one's entry names both, rather than
    wiring the missing one to a GPIO the user never chose (GPIO 6 or 7, the LEDs' defaults)."""
    three = LED_AND_MOTORS.replace('led = "led"', 'led = "motor"')
    path = config(tmp_path, three + f"\n[pins]\nm2 = {entry}\n")
    rc, out = generate(tmp_path, "--config", path)
    assert rc == 2 and capsys.readouterr().err == f"tinydsm generate: error: pins.m2.{missing}: is required\n"
    assert not out.exists()


def test_the_firmware_includes_the_runtime_as_the_host_build_does():
    """The project's include path under runtime/ is native_build's under csrc/ (codegen may not
    import the build, which imports codegen: the two are checked equal here)."""
    from tinydsm.codegen.pico import RUNTIME_INCLUDE_DIRS
    from tinydsm.toolchain.native_build import INCLUDE_DIRS

    assert RUNTIME_INCLUDE_DIRS == INCLUDE_DIRS


# -- the LED and the brightness sensor: a PWM output and an ADC input ------------------------------

LED_ROBOT = Path(__file__).resolve().parent / "led-robot.toml"


def test_the_led_robot_drives_its_led_and_reads_its_brightness_on_the_adc():
    robot = load_robot(LED_ROBOT)
    routes = firmware_routes(robot)
    assert routes.actuators == (("led", "led", "led", 0),) and routes.leds == (("led", 6),) and routes.motors == ()
    assert routes.sensors == (("light", "brightness", "adc", 0),) and routes.adcs == (("light", 26),)
    files = render_project(robot)
    header = files["generated/dsm_firmware.hpp"].decode()
    assert "{Driver::LED, 0u},  // led (type led)" in header and "{Source::ADC, 0u},  // light (type brightness)" in header
    assert "{/*gpio=*/26u},  // light: ADC input 0" in header and "constexpr uint32_t N_MOTORS = 0u;" in header
    cmake = files["CMakeLists.txt"].decode()
    assert "target_link_libraries(led_robot_firmware hardware_adc)" in cmake and "    src/adc.cpp\n" in cmake
    readme = files["README.md"].decode()
    assert "| LED `led` PWM (duty) | 6 |" in readme and "| sensor `light` ADC input 0 | 26 |" in readme


def test_hardware_adc_is_linked_only_for_a_sensor_on_an_adc_pin(project):
    cmake = (project / "CMakeLists.txt").read_text()
    assert "hardware_adc" not in cmake and "src/adc.cpp" not in cmake
    assert (project / "src" / "adc.cpp").is_file()  # the sources are the same for every robot
    header = (project / "generated" / "dsm_firmware.hpp").read_text()
    assert "{Source::LINK, 0u},  // pose (type pose)" in header and "constexpr uint32_t N_ADCS = 0u;" in header


def test_the_led_and_brightness_defaults(tmp_path):
    text = LED_ROBOT.read_text().replace("led = { pwm = 6 }\nlight = { adc = 26 }\n", "")
    robot = load_robot(config(tmp_path, text))
    assert robot.pins.leds == (("led", 6),) and robot.pins.adcs == (("light", 26),)
    two = text.replace('sensors = ["light"]', 'sensors = ["light", "dark"]').replace(
        'light = "brightness"', 'light = "brightness"\ndark = "brightness"')
    assert load_robot(config(tmp_path, two)).pins.adcs == (("light", 26), ("dark", 27))


@pytest.mark.parametrize("pins, key, problem", [
    ("led = { pwm = 6 }\nlight = { adc = 5 }", "pins.light.adc", "GPIO 5 has no ADC input: only GPIO 26-29 have one"),
    ("led = { pwm = 6 }\nlight = { adc = 30 }", "pins.light.adc", "must be in [0, 29]"),
    ("led = { pwm = 26 }\nlight = { adc = 26 }", "pins.light.adc", "GPIO 26 is already used by pins.led.pwm"),
    ("led = { pwm = 0 }", "pins.led.pwm", "GPIO 0 is already used by pins.uart_tx"),
    ("led = { pwm = 6, dir = 7 }", "pins.led.dir", "is not a known key"),
    ("light = { adc = 26, pwm = 3 }", "pins.light.pwm", "is not a known key"),
    ("pose = { adc = 27 }", "pins.pose", "is not a key of [pins] or an actuator or sensor of [sas] (led, light)"),
    ("m1 = { pwm = 2, dir = 3 }", "pins.m1", "is not a key of [pins] or an actuator or sensor of [sas] (led, light)"),
])
def test_bad_led_and_adc_pins_are_refused_naming_the_key(tmp_path, capsys, pins, key, problem):
    text = LED_ROBOT.read_text().replace("led = { pwm = 6 }\nlight = { adc = 26 }\n", pins + "\n")
    rc, out = generate(tmp_path, "--config", config(tmp_path, text))
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and f"error: {key}" in err and problem in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["robot.toml"]


@pytest.mark.parametrize("pins, key, problem", [
    # GPIO n and n + 16 are one PWM output: the LED would follow m1's duty
    ("led = { pwm = 18 }", "pins.led.pwm", "GPIO 18 is PWM output 1A, already pins.m1.pwm's (GPIO 2)"),
    # the LED's default, GPIO 6, is the output m2 moved to (its default is checked like a given pin)
    ("m2 = { pwm = 22, dir = 5 }", "pins.led.pwm", "GPIO 6 is PWM output 3A, already pins.m2.pwm's (GPIO 22)"),
    ("led = { pwm = 3 }", "pins.led.pwm", "GPIO 3 is already used by pins.m1.dir"),
    ("light = { adc = 26 }", "pins.light", "is a sensor on the pose link"),
])
def test_a_pwm_output_twice_or_pins_for_the_link_s_sensor_are_refused(tmp_path, pins, key, problem):
    text = LED_AND_MOTORS.replace('actuators = ["led", "m1", "m2"]', 'actuators = ["m1", "m2", "led"]')
    text = text.replace('pose = "pose"', 'pose = "pose"\nlight = "pose"').replace('sensors = ["pose"]\nactuators = ["m1"',
                                                                                 'sensors = ["pose", "light"]\nactuators = ["m1"', 1)
    with pytest.raises(ConfigError) as exc:
        load_robot(config(tmp_path, text + f"\n[pins]\n{pins}\n"))
    assert exc.value.key == key and problem in str(exc.value), str(exc.value)


def test_an_adc_sensor_type_must_hold_the_adc_s_counts(tmp_path):
    narrow = """
[types.sensors.dial]
source = "adc"
reasoner = "scalar"
packet = { v = { format = "q16", range = [0.0, 1.0] } }
"""
    text = LED_ROBOT.read_text().replace('light = "brightness"', 'light = "dial"').replace("[pins]", narrow + "\n[pins]")
    with pytest.raises(ConfigError) as exc:
        load_robot(config(tmp_path, text))
    assert exc.value.key == "kg.sensors.light" and "12-bit counts 0..4095" in str(exc.value)


@pytest.mark.skipif(shutil.which("g++") is None, reason="no host g++")
@pytest.mark.parametrize("robot", ["millirobot", "led-robot"])
def test_the_routing_tables_and_read_scalar_compile_for_the_host_and_the_m0plus(tmp_path, robot):
    """dsm_firmware.hpp's tables and their static_asserts, and sensors.cpp's routing (no HAL),
    with and without an ADC sensor and with no motor at all."""
    out = tmp_path / "fw"
    assert main(["generate", "-o", str(out), *(["--config", str(LED_ROBOT)] if robot == "led-robot" else [])]) == 0
    probe = tmp_path / "firmware_header.cpp"
    probe.write_text('#include "dsm_firmware.hpp"\n#include "actuators.hpp"\n#include "led.hpp"\n#include "adc.hpp"\n')
    compilers = [("g++", (*HOST_FLAGS, "-Wsign-conversion"))]
    if shutil.which("arm-none-eabi-g++"):
        compilers.append(("arm-none-eabi-g++", ("-mcpu=cortex-m0plus", "-mthumb", "-Os", "-Wall", "-Wextra", "-Werror",
                                                "-fno-exceptions", "-fno-rtti", "-std=c++17")))
    for cxx, flags in compilers:
        for src in (out / "src" / "sensors.cpp", probe):
            subprocess.run([cxx, *flags, *_includes(out), "-c", str(src), "-o", str(tmp_path / "x.o")],
                           check=True, capture_output=True, text=True)


@pytest.mark.parametrize("types, kind", [
    ("", "nosuch"),  # no such type (the model leaves the refusal of a sensor with no source to its own check)
    ('\n[types.sensors.beacon]\nsource = "uart"\nreasoner = "scalar"\n'
     'packet = { v = { format = "q16", range = [0.0, 1.0] } }\n', "beacon"),  # the link carries pose frames only
])
def test_a_sensor_the_firmware_has_no_source_for_is_refused(tmp_path, capsys, types, kind):
    text = LED_ROBOT.read_text().replace('light = "brightness"', f'light = "{kind}"').replace(
        "light = { adc = 26 }\n", "").replace("[pins]", types + "\n[pins]")
    rc, out = generate(tmp_path, "--config", config(tmp_path, text))
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1, err
    assert f"error: sas.sensors = 'light': has type '{kind}', which the firmware has no source for" in err


def test_the_store_a_large_image_is_told_to_take_is_one_the_config_accepts(tmp_path, capsys):
    """An image past 128 KiB needs more than 64 sectors for its two slots: the sectors the error
    asks for are within [persist] sectors' range, and with them the project is generated. Any
    image the RP2040's RAM can hold gets its two slots within that range."""
    from tinydsm.config import rp2040
    from tinydsm.model.params import PERSIST_MAX_SECTORS
    from tinydsm.model.persist import SECTOR, geometry
    from tinydsm.plan.scale import scaled_toml

    largest = geometry(0, PERSIST_MAX_SECTORS * SECTOR, rp2040.RAM_BYTES)
    doc = " ".join((Path(__file__).resolve().parents[2] / "docs" / "persistence.md").read_text().split())
    assert (f"at most {PERSIST_MAX_SECTORS}, half the flash, the other half left to the firmware: two slots of the "
            f"largest image the RP2040's RAM can hold take {2 * largest.group_bytes // SECTOR})") in doc
    path = tmp_path / "big.toml"
    path.write_text(scaled_toml(BUILTIN, load_robot(), "ML", 1300))
    rc, out = generate(tmp_path, "--config", str(path))
    err = capsys.readouterr().err
    asked = re.fullmatch(r"tinydsm generate: error: persist\.sectors = 4: .* set \[persist\] sectors = (\d+) or more\n", err)
    assert rc == 2 and asked and int(asked[1]) > 64 and not out.exists()
    path.write_text(path.read_text() + f"\n[persist]\nsectors = {asked[1]}\n")
    rc, out = generate(tmp_path, "--config", str(path))
    assert rc == 0 and f"constexpr uint32_t PERSIST_SECTORS = {asked[1]}u;" in (out / "generated" / "dsm_config.hpp").read_text()


@pytest.mark.parametrize("seed", [-1, 1 << 64])
def test_a_seed_the_firmware_s_uint64_cannot_hold_is_refused(seed):
    """SEED is a uint64_t literal (`{{ seed }}u`): -1 would silently be 2**64 - 1."""
    with pytest.raises(ConfigError, match=r"seed = .*must be in \[0, 2\*\*64\)"):
        render_project(load_robot(None), seed=seed)
    assert b"SEED = 18446744073709551615u;" in render_project(load_robot(None), seed=(1 << 64) - 1)[
        "generated/dsm_firmware.hpp"]
