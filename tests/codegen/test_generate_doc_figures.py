"""The figures docs/generate.md quotes of the firmware, the pose frame and the `[pins]` and
`[firmware]` tables, each read from the one definition it quotes (the protocol modules, the config's
defaults and ranges, the firmware's own sources). (The PWM figures, the budget line and the RAM
the firmware leaves: tests/codegen/test_generate.py; the SDK builds' sizes: test_generate_sdk.py.)"""

from __future__ import annotations

import re
from pathlib import Path

from tinydsm.config import pins
from tinydsm.config.robot import FIRMWARE_RANGES, load_robot
from tinydsm.model.params import FirmwareConfig, PinMap

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "generate.md").read_text()
TEXT = " ".join(DOC.split())
FIRMWARE = ROOT / "tinydsm" / "codegen" / "firmware"


def _section(heading: str) -> str:
    return DOC.split(f"\n{heading}\n", 1)[1].split("\n## ", 1)[0]


def _constant(source: str, name: str) -> str:
    """The value a firmware source gives a constexpr ``name``."""
    m = re.search(rf"constexpr \w+ {name} = ([^;]+);", (FIRMWARE / source).read_text())
    assert m, f"{source} no longer defines {name}"
    return m.group(1)


def test_the_loop_s_seed_code_and_image_are_the_firmware_s():
    from tinydsm.codegen.pico import firmware_context
    from tinydsm.toolchain.native import STEP_CODES

    c = firmware_context(load_robot())
    io = next(code for code, name in STEP_CODES.items() if name == "IO")
    assert f"(`SEED` is the experiments' default, {c['seed']})" in TEXT
    assert f"runtime's `IO` code ({io}: the link timed out)" in TEXT
    assert f"requires the report's total ({c['image_bytes']} B for the built-in millirobot)" in TEXT


def test_the_link_s_ring_and_the_watchdog_s_feed_are_the_firmware_sources():
    assert f"into a {int(_constant('link.cpp', 'RING_BYTES').rstrip('u'))}-byte ring" in TEXT
    feed = _constant("wait.cpp", "FEED_MS")
    assert feed == "WATCHDOG_MS / 4u"
    assert "every wait feeds it at least every `WATCHDOG_MS / 4`" in TEXT


def test_the_pwm_limits_and_the_usb_wait_are_the_protocol_s():
    from tinydsm.codegen.pico import USB_CONNECT_WAIT_MS
    from tinydsm.protocol.pwm import PWM_DIV_MAX, PWM_TOP_MAX

    assert f"the smallest integer divider (1..{PWM_DIV_MAX}) whose period fits the 16-bit level" in TEXT
    assert PWM_TOP_MAX == (1 << 16) - 1 and PWM_DIV_MAX == (1 << 8) - 1  # the 16-bit period, 8-bit divider
    assert f"(rounded, at most {PWM_TOP_MAX:,}, so a level of `top`, always high, fits)" in TEXT
    assert f"the boot waits up to {USB_CONNECT_WAIT_MS // 1000} s for a host to open the port" in TEXT
    lo, hi = FIRMWARE_RANGES["pwm_hz"]
    assert f"(clocks 12 to 266 MHz, {lo} Hz to {hi // 1000} kHz; hypothesis-drawn forces)" in TEXT
    frame_test = (ROOT / "tests" / "codegen" / "test_generate_frame.py").read_text()
    assert "[12_000_000, " in frame_test and ", 266_000_000]" in frame_test  # the clocks it compares at
    assert f"[{lo:_}, " in frame_test and f", {hi:_}])" in frame_test


def test_the_error_line_s_calls_are_the_protocol_s():
    from tinydsm.protocol.log import CALLS

    cell = next(ln for ln in _section("## The log lines").splitlines() if ln.startswith("| `error` |"))
    listed = dict(re.findall(r"(\d) (?:`(\w+)`|the store overlaps)", cell))
    assert sorted(int(k) for k in listed) == sorted(CALLS)
    assert all(CALLS[int(k)] == name for k, name in listed.items() if name)


def test_the_log_line_example_tables_the_millirobot_led_s_three_actuators():
    robot = load_robot(ROOT / "examples" / "millirobot-led.toml")
    words = {2: "two", 3: "three", 4: "four"}
    assert f"for `examples/millirobot-led.toml` ({words[len(robot.sas_actuators)]} actuators)" in TEXT
    assert "act line has `force2 tau2 duty2` for its LED" in TEXT and len(robot.sas_actuators) == 3


def test_the_frame_is_the_protocol_s():
    from tinydsm.protocol.frame import (FRAME_BYTES, FRAME_CODED, FRAME_PAYLOAD, FRAME_RESULTS, FRAME_STATE,
                                        FRAME_STATE_BYTES, frame_crc)

    section = " ".join(_section("## The pose link's frame").split())
    assert f"one pose packet per frame, {FRAME_BYTES} bytes" in section
    assert f"of the packet and its CRC, {FRAME_CODED} bytes, and a zero byte" in section
    assert f"| 0..{FRAME_PAYLOAD - 1} | `dsm_pose`" in section and f"of bytes 0..{FRAME_PAYLOAD - 1}" in section
    assert f"| {FRAME_PAYLOAD}..{FRAME_PAYLOAD + 1} | CRC-16/CCITT-FALSE" in section
    assert frame_crc(b"123456789") == 0x29B1  # CCITT-FALSE's check value: 0x1021, 0xFFFF, not reflected
    for name, code in FRAME_RESULTS.items():
        assert f"`DSM_FRAME_{name}` ({code}" in section, name
    offsets = ", ".join(str(o) for _, t, o in FRAME_STATE[:4])
    count, coded = FRAME_STATE[4][2], FRAME_STATE[5][2]
    assert (f"The state ({FRAME_STATE_BYTES} bytes: the counters at offsets {offsets}, the count of bytes since the "
            f"last delimiter at {count} and those bytes at {coded})") in section
    frame_test = (ROOT / "tests" / "codegen" / "test_generate_frame.py").read_text()
    examples = re.search(r"@settings\(max_examples=([\d_]+)", frame_test).group(1)
    assert f"over {int(examples):,} hypothesis cases (`settings(max_examples={examples})`)" in section


def test_the_pins_table_s_defaults_are_the_config_s():
    block = re.search(r"```toml\n(\[pins\].*?)```", DOC, re.S).group(1)
    values = dict(re.findall(r"^(\w+) = (\S+)", block, re.M))
    d = PinMap()
    assert values["board"] == f'"{d.board}"'
    assert (int(values["uart"]), int(values["uart_tx"]), int(values["uart_rx"]), int(values["baud"])) == (
        d.uart, d.uart_tx, d.uart_rx, d.baud)
    bauds = re.search(r"baud = \d+ +# ([\d, ]+) or (\d+)", block).groups()
    assert [int(b) for b in bauds[0].split(", ") + [bauds[1]]] == list(pins.BAUDS)
    motors = re.findall(r"^(m\d) = \{ pwm = (\d+), dir = (\d+) \}", block, re.M)
    wiring = load_robot().pins
    assert [n for n, _, _ in motors] == [n for n, _ in wiring.motors]
    assert [(int(p), int(q)) for _, p, q in motors] == [(m.pwm, m.dir) for _, m in wiring.motors]
    assert [(int(p), int(q)) for _, p, q in motors] == [(2 + 2 * k, 3 + 2 * k) for k in range(pins.DEFAULT_MOTORS)]
    assert f"led = {{ pwm = {pins.LED_DEFAULT_PINS[0]} }}" in block
    assert f"light = {{ adc = {pins.ADC_DEFAULT_PINS[0]} }}" in block


def test_the_pins_rules_are_the_config_s():
    section = " ".join(_section("## The `[pins]` table").split())
    leds, adcs = pins.LED_DEFAULT_PINS, pins.ADC_DEFAULT_PINS
    assert leds == tuple(range(leds[0], leds[0] + len(leds))) and adcs == tuple(range(adcs[0], adcs[0] + len(adcs)))
    assert (f"the k-th LED's PWM GPIO {leds[0]} + k (k < {len(leds)}) and the k-th ADC sensor's GPIO {adcs[0]} + k "
            f"(k < {len(adcs)}: GPIO {pins.ADC_PINS[-1]} is the Pico board's VSYS/3 sense") in section
    assert f"every pin is a GPIO of the RP2040, 0..{pins.GPIO_COUNT - 1}" in section
    assert f"an ADC input only on GPIO {pins.ADC_PINS[0]}..{pins.ADC_PINS[-1]}, the RP2040's ADC inputs 0..{len(pins.ADC_PINS) - 1}" in section
    assert f"the {pins.ADC_BITS}-bit counts 0..{(1 << pins.ADC_BITS) - 1}" in section
    for uart, sides in pins.UART_PINS.items():
        tx, rx = (", ".join(map(str, sides[k][:-1])) + f", {sides[k][-1]}" for k in ("tx", "rx"))
        assert f"UART{uart} TX on {'GPIO ' if uart == 0 else ''}{tx} and RX on {rx}" in section, uart


def test_the_firmware_table_s_defaults_and_ranges_are_the_config_s():
    from tinydsm.model.sas import TAU_MAX_MS

    block = re.search(r"```toml\n(\[firmware\].*?)```", DOC, re.S).group(1)
    d = FirmwareConfig()
    assert re.search(rf'^log = "{d.log}" ', block, re.M)
    for key, (lo, hi) in FIRMWARE_RANGES.items():
        assert re.search(rf"^{key} = {getattr(d, key)} +# {lo}\.\.{hi}: ", block, re.M), key
    section = " ".join(_section("## The `[firmware]` table").split())
    lo, hi = FIRMWARE_RANGES["watchdog_ms"]
    assert hi == ((1 << 24) - 1) // 2 // 1000  # a 24-bit count of 0.5 µs ticks (erratum RP2040-E1), in whole ms
    assert f"the watchdog counts at most {hi:,} ms on the RP2040" in section
    assert f"and at least {lo // 1000} s leaves room for a log line blocked on USB" in section
    assert f"a motion's tau (up to {TAU_MAX_MS // 1000} s) are not bound by it" in section


def test_the_pins_refusals_the_text_shows_are_the_loader_s(tmp_path):
    """An LED on GPIO 18 beside m1's PWM on GPIO 2, and a brightness sensor on GPIO 5."""
    import pytest

    from tinydsm.model.errors import ConfigError

    section = " ".join(_section("## The `[pins]` table").split())
    assert pins.pwm_channel(18) == pins.pwm_channel(2)
    for example, entry, quoted in (("millirobot-led.toml", "led = { pwm = 18 }", "GPIO 18 is PWM output 1A, "),
                                   ("led-robot.toml", "light = { adc = 5 }", "GPIO 5 has no ADC input: ")):
        config = tmp_path / example
        config.write_text((ROOT / "examples" / example).read_text() + f"\n[pins]\n{entry}\n")
        with pytest.raises(ConfigError) as e:
            load_robot(config)
        problem = str(e.value).split(": ", 1)[1].split(": GPIO n and n + 16", 1)[0]
        assert problem.startswith(quoted) and f"(`{problem}`" in section, problem


def test_the_rules_figures_are_the_memory_map_s():
    from tinydsm.config import rp2040
    from tinydsm.config.files import NAME_MAX
    from tinydsm.model.memory.requests import MemoryConfig

    rules = " ".join(_section("## The rules").split())
    kib, memory = 1024, MemoryConfig()
    assert (f"the 2 KiB heap in the RP2040's {rp2040.RAM_BYTES // kib} KiB main SRAM "  # the SDK's: test_docs_versions.py
            f"(the two {rp2040.SCRATCH_BYTES // kib} KiB scratch banks hold the stacks), and the default `[memory]` "
            f"budget, {memory.sram_bytes // kib} KiB less {memory.sdk_reserved_bytes // kib} KiB") in rules
    assert f"A path component over {NAME_MAX} bytes, or any other OS error, is one line naming `-o`" in rules
    assert f"`N_init` {load_robot().im.N_init / 65536:g} -> 40 changes the `c.im.N_init` line" in rules


def test_the_motors_default_pins_and_uart1_s_clash_are_the_config_s():
    motors = [(2 + 2 * k, 3 + 2 * k) for k in range(pins.DEFAULT_MOTORS)]
    text = " ".join(DOC.split())
    words = {2: "two", 3: "three"}
    assert (f"{words[pins.DEFAULT_MOTORS]} motors get default pins, "
            f"GPIO {' and '.join(f'{p}/{d}' for p, d in motors)}") in text
    uart1_tx = pins.UART_PINS[1]["tx"][0]
    assert uart1_tx == motors[1][0]
    assert f"UART1's default TX, GPIO {uart1_tx}, is m2's default PWM" in text


def test_the_log_buffer_s_widest_fields_are_32_bit_longs():
    """"a `%lu` 10 digits, a `%ld` 11 characters": a long is 32 bits on the M0+ (and the formats
    cast each value to it), as log_lines.cpp's bound counts them."""
    widest_u, widest_d = len(str((1 << 32) - 1)), len(str(-(1 << 31)))
    source = (FIRMWARE / "log_lines.cpp").read_text()
    assert f"at most {widest_u} digits\n// ({(1 << 32) - 1})" in source and f"a %ld {widest_d} characters" in source
    assert f"(a `%lu` {widest_u} digits, a `%ld` {widest_d} characters)" in TEXT
