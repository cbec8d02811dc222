"""The lighting robots' Pico SDK firmware in the loop (tinydsm/hil/): its ADC reads answered by
the light world on the emulated clock, its LEDs measured at their pins, and every step compared
with the model fed the same readings, image for image.

They need node with rp2040js, PICO_SDK_PATH and RP2040_BOOTROM; without them they skip, saying
which is missing (CI has neither). The bare test firmware drives motors and the pose link only,
and refuses these robots in one line (checked without the SDK)."""

from __future__ import annotations

import os

import pytest

from tinydsm.cli import main
from tinydsm.config.experiment import ExperimentConfig
from tinydsm.config.robot import load_robot
from tinydsm.hil import bridge
from tinydsm.hil.lockstep import Hil, HilError
from tinydsm.model.kg import MOTOR
from tinydsm.sim.world import LED
from tinydsm.protocol.pwm import led_level
from tinydsm.toolchain import testfw

LED_ROBOT = load_robot("examples/led-robot.toml")
MILLIROBOT_LED = load_robot("examples/millirobot-led.toml")

needs_node = pytest.mark.skipif(not bridge.available(), reason=bridge.why_unavailable() or "")
needs_sdk = pytest.mark.skipif(not (os.environ.get("PICO_SDK_PATH") and os.environ.get("RP2040_BOOTROM")),
                               reason="PICO_SDK_PATH and RP2040_BOOTROM are not both set: no Pico SDK firmware to "
                                      "run (docs/hil.md)")


def _hil(robot, minutes: float, seed: int, **kw) -> Hil:
    from tinydsm.toolchain.sdk_build import build

    rom = bridge.load_bootrom(os.environ["RP2040_BOOTROM"])
    return Hil(robot, ExperimentConfig(minutes=minutes, seed=seed), build(robot, seed), bootrom=rom, entry="boot2",
               **kw)


def _led_levels(robot, h: Hil, steps) -> list[tuple[int, int]]:
    """(commanded level, the pin's level at the action's end) of every LED command."""
    leds = robot.actuator_indices(LED)
    out = []
    for st in steps:
        for action, pins in zip(st.result.actions, st.motions):
            for j in leds:
                want = led_level(action[j].value, h.pwm_top)
                out.append((want, pins[str(j)]["level"]))
    return out


@needs_node
@needs_sdk
@pytest.mark.parametrize("seed", [1, 2])
def test_the_led_robot_s_firmware_develops_image_for_image_with_the_model(seed):
    """No motors, no pose link: two ADC reads a step, each the world's reading of its moment;
    the LED's level at its pin is the commanded one; Python = C++ = Cortex-M0+ = firmware."""
    from tinydsm.toolchain.verify import HOST, TARGET

    with _hil(LED_ROBOT, 1.0, seed, sides=(HOST, TARGET)) as h:
        steps = [s for s in h.steps() if s.result is not None]
        assert h.divergence is None, h.divergence.line()
        assert len(steps) >= 80 and h.counts["frames_sent"] == 0  # a lighting robot: no camera
        assert all(len(s.scalars) == len(s.result.scalars) >= 2 for s in steps)
        assert [p.seq for s in steps for p in s.scalars] == list(range(1, 1 + sum(len(s.scalars) for s in steps)))
        levels = _led_levels(LED_ROBOT, h, steps)
        assert all(want == shown for want, shown in levels)
        assert len({want for want, _ in levels}) > 5  # LB explores its duty: many levels
        assert {s.result.selected for s in steps} >= {0, 1}  # LB and a pulse built on it


@needs_node
@needs_sdk
@pytest.mark.parametrize("learner", ["sa", "q"])
def test_the_millirobot_with_an_led_develops_image_for_image_with_the_model(learner):
    """Motors and poses over the link, an LED and an ADC sensor beside them: both kinds of
    action and both kinds of reading in one run, identical to the model."""
    robot = MILLIROBOT_LED.with_learner(learner)
    with _hil(robot, 1.0, 1) as h:
        steps = [s for s in h.steps() if s.result is not None]
        assert h.divergence is None, h.divergence.line()
        assert len(steps) >= 40 and h.counts["corrupt_accepted"] == 0
        assert any(s.scalars for s in steps) and any(s.accepted for s in steps)
        motors = robot.actuator_indices(MOTOR)
        assert any(str(j) in m for s in steps for m in s.motions for j in motors)  # a motor ran
        assert any(want > 0 and want == shown for want, shown in _led_levels(robot, h, steps))


@needs_node
@needs_sdk
@pytest.mark.parametrize("robot", [LED_ROBOT, MILLIROBOT_LED], ids=["led-robot", "millirobot-led"])
def test_the_command_counts_the_adc_reads_of_a_lighting_robot(robot, tmp_path, capsys):
    """tinydsm hil's link line shows, for a body with a sensor on an ADC pin, the conversions
    the light world answered: every scalar packet of the trace, as the summary counts them;
    sizes and counts with thousands separators (millirobot-led's image is 1,360 bytes)."""
    import json

    from tinydsm.model.agent import Agent

    out = tmp_path / "hil"
    config = f"examples/{robot.name.replace('_', '-')}.toml"
    argv = ["hil", "--config", config, "--minutes", "0.3", "--model-only", "--out", str(out)]
    assert main(argv) == 0
    text = capsys.readouterr().out
    rows = [json.loads(r) for r in (out / "trace.jsonl").read_text().splitlines()]
    reads = sum(len(r.get("scalars", ())) for r in rows)
    steps = sum("selected" in r for r in rows)
    assert reads > 0 and (reads >= 2 * steps or robot is MILLIROBOT_LED)  # two a lighting step
    assert json.loads((out / "summary.json").read_text())["hil"]["link"]["adc_reads"] == reads
    (line,) = [t for t in text.splitlines() if t.startswith("emulated ")]
    assert line.endswith(f", reversed stop pulses 0, ADC reads {reads:,}"), line
    image = len(Agent(robot, 1).memory.sram)
    assert text.splitlines()[-1] == (f"identical: {steps:,} steps (Python = firmware), {image:,}-byte image")
    assert robot is LED_ROBOT or image >= 1000


@needs_node
@needs_sdk
def test_a_reading_the_firmware_did_not_get_is_caught(monkeypatch):
    """The ADC is answered one count off the world's reading from step 3: the firmware's scalar
    line no longer carries the world's value, and the run stops there."""
    with _hil(LED_ROBOT, 0.5, 1) as h:
        real = h.bridge.adc
        monkeypatch.setattr(h.bridge, "adc", lambda v: real(v + 1 if h.agent.step_count >= 3 else v))
        with pytest.raises(HilError, match="scalar read 0 of step 3"):
            list(h.steps())


@needs_node
@needs_sdk
def test_an_led_that_shows_another_level_is_caught(monkeypatch):
    """The LED's pin is reported one level off from step 2: a divergence of the pins at step 2."""
    with _hil(LED_ROBOT, 0.5, 1) as h:
        real = h.bridge.run

        def off_by_one(until_ns, stop=()):
            r = real(until_ns, stop)
            if h.agent.step_count >= 2:
                for ev in r.events:
                    if ev["type"] == "led" and ev["level"]:
                        ev["level"] += 1
            return r

        monkeypatch.setattr(h.bridge, "run", off_by_one)
        list(h.steps())
        assert h.divergence is not None and h.divergence.step >= 2 and "LED 0 pin" in h.divergence.line()


@needs_node
@pytest.mark.skipif(not testfw.available(), reason="no arm-none-eabi-g++ (scripts/toolchain)")
def test_the_bare_test_firmware_refuses_a_lighting_robot_in_one_line(tmp_path, capsys):
    assert main(["hil", "--config", "examples/led-robot.toml", "--test-firmware", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "LED led, ADC sensor light" in err and not (tmp_path / "o").exists()
