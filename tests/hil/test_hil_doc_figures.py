"""The figures docs/hil.md quotes of what `tinydsm hil` needs and how its loop paces the link, each
read from the one definition it quotes. (That --rate's default is the camera's:
tests/cli/test_defaults.py; the bench's runs and tables: test_bench_docs.py; the emulator's reply
timeout: test_hil.py; rp2040js's version: tests/test_docs_versions.py.)"""

from __future__ import annotations

import re
from pathlib import Path

from tinydsm.config import rp2040
from tinydsm.hil import bridge

ROOT = Path(__file__).resolve().parents[2]
TEXT = " ".join((ROOT / "docs" / "hil.md").read_text().split())


def test_rp2040js_is_the_version_the_bridge_requires():
    assert f"`package.json` pins rp2040js ({bridge.RP2040JS_VERSION}, exactly)" in TEXT


def test_node_s_version_is_the_one_the_bridge_names():
    least = re.search(r"Node\.js (\d+) or later", (ROOT / "tinydsm" / "hil" / "bridge.py").read_text()).group(1)
    assert f"**Node.js {least} or later and rp2040js.**" in TEXT


def test_the_bootrom_s_sizes_are_the_loader_s():
    assert (f"Both the raw {bridge.BOOTROM_BYTES // 1024} KiB image and rp2040js's `demo/bootrom.ts` "
            f"({bridge.BOOTROM_BYTES // 4:,} words in a `Uint32Array`) are accepted") in TEXT


def test_a_silent_firmware_is_given_the_camera_s_seconds():
    from tinydsm.sim.camera import HUNG_NS

    assert f"A firmware that faults, halts or stays silent for {HUNG_NS // 10**9} emulated seconds" in TEXT


def test_node_s_stderr_is_kept_to_the_size_the_text_says():
    assert re.search(r"^_STDERR_KEPT = 1 << 20$", (ROOT / "tinydsm" / "hil" / "bridge.py").read_text(), re.M)
    assert "in a file emptied past 1 MiB" in TEXT


def test_the_emulated_clock_is_the_sdk_s():
    ns = 1e9 / rp2040.SDK_CLOCK_HZ
    assert f"It advances {ns:g} ns per cycle at {rp2040.SDK_CLOCK_HZ // 1_000_000} MHz" in TEXT


def test_the_link_s_pacing_is_the_camera_s_and_the_frame_s():
    from tinydsm.cli.commands.common import MAX_RATE_HZ
    from tinydsm.hil.lockstep import byte_ns
    from tinydsm.model.params import PinMap
    from tinydsm.protocol.frame import FRAME_BYTES
    from tinydsm.sim.defaults import DEFAULT_RATE_HZ

    fast, slow = PinMap().baud, 9_600
    frame_ms = {b: FRAME_BYTES * byte_ns(b) / 1e6 for b in (fast, slow)}
    assert (f"(default {DEFAULT_RATE_HZ} frames/s; at most {MAX_RATE_HZ}, and no more than the config's `[pins] baud` "
            f"carries: a {FRAME_BYTES}-byte frame takes {frame_ms[fast]:.2f} ms at {fast:,} baud and "
            f"{frame_ms[slow]:.2f} ms at {slow:,}, so {int(1000 // frame_ms[slow])} frames/s there;") in TEXT
    assert byte_ns(10**9) == 10  # a byte is 10 bits: start, 8 data, stop
    assert (f"Its bytes go into UART0's RX one every 10 bits at the link's baud ({byte_ns(fast) / 1000:.1f} µs at "
            f"{fast:,})") in TEXT


def test_the_adc_s_channel_and_sample_time_are_the_bridge_s():
    from tinydsm.config.pins import ADC_PINS

    assert f"(channel = the config's GPIO − {ADC_PINS[0]})" in TEXT
    assert "ADC's 2 us sample time" in (ROOT / "tinydsm" / "hil" / "bridge.mjs").read_text()
    assert "after rp2040js's 2 µs sample time" in TEXT


def test_a_burst_is_the_faults_bytes_and_the_fifo_keeps_32():
    from tinydsm.hil.faults import BURST_BYTES

    assert f"a burst that overruns the FIFO (32 bytes kept of {BURST_BYTES})" in TEXT
    assert f"**`--link-burst AT`:** {BURST_BYTES} noise bytes arrive at once" in TEXT


def test_the_count_of_tests_that_run_the_sdk_firmware_is_test_hil_s():
    source = (ROOT / "tests" / "hil" / "test_hil.py").read_text()
    needs = len(re.findall(r'@pytest\.mark\.skipif\(not \(os\.environ\.get\("PICO_SDK_PATH"\) and '
                           r'os\.environ\.get\("RP2040_BOOTROM"\)\)', source))
    words = {5: "five", 6: "six", 7: "seven", 8: "eight"}
    assert f"The {words[needs]} that run the Pico SDK firmware" in TEXT


def test_a_stop_s_last_pulse_is_one_period_of_the_default_pwm():
    from tinydsm.model.params import FirmwareConfig

    hz = FirmwareConfig().pwm_hz
    assert f"(up to one PWM period, {1e6 / hz:g} µs at {hz // 1000} kHz)" in TEXT


def test_the_bench_s_defaults_are_the_ones_the_text_gives():
    source = (ROOT / "bench" / "bench_hil.py").read_text()
    default = dict(re.findall(r'ap\.add_argument\("--(\w+)", (?:type=\w+, )?default="?([\w.,]+)"?\)', source))
    minutes, seeds, learners = float(default["minutes"]), int(default["seeds"]), default["learners"].split(",")
    assert (f"bench/bench_hil.py [--minutes {minutes:g}] [--seeds {seeds}] [--learners {default['learners']}] "
            f"[--workers {default['workers']}]") in TEXT
    assert (f"The bench runs {' and '.join(x.upper() for x in learners)} on seeds 1 to {seeds} for {minutes:g} "
            "emulated minutes each") in TEXT
