"""The firmware's PWM on the host: one set-up (src/pwm.cpp's pwm_start) is every output's, so
each motor's and LED's slice is set to its divider and period and each driver's level is of its
top, as tinydsm.protocol.pwm computes them.

src/pwm.cpp, motors.cpp and led.cpp of a generated project are compiled with g++
over a stub SDK (hardware/gpio.h, hardware/pwm.h) that prints what the registers are told
(tests/codegen/pwm_driver.cpp)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from tinydsm.cli import main
from tinydsm.config.robot import load_robot
from tinydsm.protocol.pwm import duty_level, led_level, pwm_setup

HERE = Path(__file__).resolve().parent
ROBOT = HERE.parent.parent / "examples" / "led-and-motors.toml"
STUB_GPIO = """#pragma once
#include <stdint.h>
typedef unsigned int uint;
enum gpio_function { GPIO_FUNC_PWM = 4 };
#define GPIO_OUT true
void gpio_set_function(uint gpio, gpio_function fn);
void gpio_init(uint gpio);
void gpio_set_dir(uint gpio, bool out);
void gpio_put(uint gpio, bool value);
"""
STUB_PWM = """#pragma once
#include "hardware/gpio.h"
inline uint pwm_gpio_to_slice_num(uint gpio) { return (gpio >> 1u) & 7u; }
void pwm_set_clkdiv_int_frac(uint slice, uint8_t integer, uint8_t fract);
void pwm_set_wrap(uint slice, uint16_t wrap);
void pwm_set_gpio_level(uint gpio, uint16_t level);
void pwm_set_enabled(uint slice, bool enabled);
"""
VALUES = (0x8000, -0x4000, 0x10000, -0x10000, 1, 0)

pytestmark = pytest.mark.skipif(shutil.which("g++") is None, reason="no host g++")


@pytest.fixture(scope="module")
def driver(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("pwm")
    assert main(["generate", "--config", str(ROBOT), "-o", str(tmp / "fw")]) == 0
    for name, text in (("hardware/gpio.h", STUB_GPIO), ("hardware/pwm.h", STUB_PWM)):
        (tmp / "stub" / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp / "stub" / name).write_text(text)
    fw = tmp / "fw"
    includes = [f"-I{d}" for d in (tmp / "stub", fw / "src", fw / "generated", fw / "runtime" / "include",
                                   fw / "runtime" / "src")]
    exe = tmp / "pwm"
    subprocess.run(["g++", "-std=c++17", "-Wall", "-Wextra", "-Wconversion", "-Werror", *includes,
                    *(str(fw / "src" / n) for n in ("pwm.cpp", "motors.cpp", "led.cpp")), str(HERE / "pwm_driver.cpp"),
                    "-o", str(exe)], check=True, capture_output=True, text=True)
    return exe


@pytest.mark.parametrize("clk_hz", [125_000_000, 48_000_000, 133_000_000])
def test_every_output_runs_at_the_one_set_up_and_each_driver_drives_its_levels(driver, clk_hz):
    robot = load_robot(ROBOT)
    div, top = pwm_setup(clk_hz, robot.firmware.pwm_hz)
    motors, led = dict(robot.pins.motors), dict(robot.pins.leds)["led"]
    motor = motors["m1"]
    out = subprocess.run([str(driver), str(clk_hz), *map(str, VALUES)], check=True, capture_output=True,
                         text=True).stdout.splitlines()
    start = out.index(f"start {div} {top} top={top}")
    before, setup, after = out[:start], out[start + 1:], []
    # before pwm_start the period is 0: every level is 0 and no direction pin moves
    assert [ln for ln in before if not ln.startswith("drive")] == [f"level {p} 0" for _ in VALUES
                                                                    for p in (motor.pwm, led)]
    first = next(i for i, ln in enumerate(setup) if ln.startswith("drive"))
    setup, after = setup[:first], setup[first:]
    pins = [*(m.pwm for m in motors.values()), led]
    for pin in pins:  # every motor's and LED's slice at the one divider and period
        assert f"div {(pin >> 1) & 7} {div} 0" in setup and f"wrap {(pin >> 1) & 7} {top - 1}" in setup
    levels = [ln for ln in after if ln.startswith("level")]
    assert levels == [f"level {p} {lvl}" for v in VALUES
                      for p, lvl in ((motor.pwm, duty_level(v, top)), (led, led_level(v, top)))]
