"""The firmware's routing on the host: an action's commands reach their actuators' drivers with
the motor's pulse and the LED's latch, and read_scalar reaches the sensor's ADC input.

src/actuators.cpp and src/sensors.cpp of a generated project are compiled with g++ against stub
drivers (tests/codegen/routing_driver.cpp) and a stub pico/time.h, whose clock the waits advance."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from tinydsm.cli import main

HERE = Path(__file__).resolve().parent
#: The millirobot with an LED between its motors and two brightness sensors after its pose sensor.
BODY = (HERE.parent.parent / "examples" / "led-and-motors.toml").read_text().replace(
    'actuators = ["led", "m1", "m2"]', 'actuators = ["m1", "led", "m2"]').replace(
    'sensors = ["pose"]\nactuators', 'sensors = ["pose", "light", "dark"]\nactuators', 1).replace(
    'pose = "pose"', 'pose = "pose"\nlight = "brightness"\ndark = "brightness"', 1)
#: Three motors and an LED: a motor past the two with default pins, on the pins [pins] gives it.
THREE_MOTORS = (HERE.parent.parent / "examples" / "led-and-motors.toml").read_text().replace(
    'actuators = ["led", "m1", "m2"]', 'actuators = ["m1", "led", "m2", "m3"]').replace(
    'm2 = "motor"', 'm2 = "motor"\nm3 = "motor"', 1) + "\n[pins]\nm3 = { pwm = 8, dir = 9 }\n"
STUB_TIME = """#pragma once
#include <stdint.h>
typedef uint64_t absolute_time_t;  // ms, advanced by the stub sleep
absolute_time_t get_absolute_time();
absolute_time_t delayed_by_ms(absolute_time_t t, uint32_t ms);
"""

pytestmark = pytest.mark.skipif(shutil.which("g++") is None, reason="no host g++")


def _build(tmp: Path, body: str) -> Path:
    """The routing driver compiled against the generated project of ``body``."""
    (tmp / "robot.toml").write_text(body)
    assert main(["generate", "--config", str(tmp / "robot.toml"), "-o", str(tmp / "fw")]) == 0
    (tmp / "stub" / "pico").mkdir(parents=True)
    (tmp / "stub" / "pico" / "time.h").write_text(STUB_TIME)
    fw = tmp / "fw"
    includes = [f"-I{d}" for d in (tmp / "stub", fw / "src", fw / "generated", fw / "runtime" / "include",
                                   fw / "runtime" / "src")]
    exe = tmp / "routing"
    subprocess.run(["g++", "-std=c++17", "-Wall", "-Wextra", "-Wconversion", "-Werror", *includes,
                    str(fw / "src" / "actuators.cpp"), str(fw / "src" / "sensors.cpp"), str(HERE / "routing_driver.cpp"),
                    "-o", str(exe)], check=True, capture_output=True, text=True)
    return exe


@pytest.fixture(scope="module")
def driver(tmp_path_factory) -> Path:
    return _build(tmp_path_factory.mktemp("routing"), BODY + "\n[pins]\ndark = { adc = 28 }\n")


@pytest.fixture(scope="module")
def three(tmp_path_factory) -> Path:
    return _build(tmp_path_factory.mktemp("routing3"), THREE_MOTORS)


def _run(exe: Path, *args: object) -> list[str]:
    return subprocess.run([str(exe), *map(str, args)], check=True, capture_output=True, text=True).stdout.splitlines()


def test_each_command_reaches_its_driver_the_motors_pulse_and_the_led_latches(driver):
    # [sas] actuators m1, led, m2: m1 at 0.5 for 100 ms, the LED at 0.25 for 300 ms, m2 at -1 for 200 ms
    assert _run(driver, "act", 32768, 100, 16384, 300, -65536, 200) == [
        "t=0 motor 0 32768", "t=0 led 0 16384", "t=0 motor 1 -65536",  # all start together
        "t=100 motor 0 0", "t=200 motor 1 0",  # each motor rests after its own tau
        "done t=300"]  # the action lasts the longest tau; the LED keeps its duty
    # an LED the action does not command gets (0, 0): dark; the longest tau is a motor's
    assert _run(driver, "act", 65536, 400, 0, 0, 0, 0) == [
        "t=0 motor 0 65536", "t=0 led 0 0", "t=0 motor 1 0", "t=0 motor 1 0", "t=400 motor 0 0", "done t=400"]


def test_read_scalar_reaches_each_sensor_s_adc_input_and_counts_its_readings(driver):
    # [sas] sensors pose (the link), light (ADCS[0], GPIO 26), dark (ADCS[1], GPIO 28)
    assert _run(driver, "read", 1, 2, 1, 0, 3, 255) == [
        f"read 1 rc=0 value={1000 << 16} seq=1", f"read 2 rc=0 value={1001 << 16} seq=1",
        f"read 1 rc=0 value={1000 << 16} seq=2",
        "read 0 rc=1 value=-1 seq=0",  # the pose sensor is read_pose's, not a scalar
        "read 3 rc=1 value=-1 seq=0", "read 255 rc=1 value=-1 seq=0"]  # no such sensor


def test_three_motors_each_get_their_command_and_their_own_tau(three):
    # [sas] actuators m1, led, m2, m3: the motors are units 0, 1, 2 of MOTORS, the LED unit 0
    assert _run(three, "act", 32768, 100, 16384, 50, -65536, 300, 8192, 200) == [
        "t=0 motor 0 32768", "t=0 led 0 16384", "t=0 motor 1 -65536", "t=0 motor 2 8192",
        "t=100 motor 0 0", "t=200 motor 2 0", "t=300 motor 1 0", "done t=300"]
