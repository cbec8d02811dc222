"""The light model (tinydsm/sim/light.py) and the world's LED and brightness side (docs/world.md, "Light")."""

from __future__ import annotations

import dataclasses
import math
import statistics
import tomllib
from pathlib import Path

import pytest

from tinydsm.config.robot import parse_robot
from tinydsm.config.world import WorldParams
from tinydsm.model.errors import ConfigError
from tinydsm.model.fixed import Q16_ONE
from tinydsm.sim.light import ADC_MAX, Light, LedUnit, adc_counts, drift_slope_max, led_output
from tinydsm.sim.world import SasLayout, World

ROOT = Path(__file__).resolve().parents[2]
P = WorldParams()
LIT = SasLayout(actuators=("led", "motor", "motor"), sensors=("pose", "brightness"))
LED_ONLY = SasLayout(actuators=("led",), sensors=("brightness",))


@dataclasses.dataclass(frozen=True)
class Cmd:
    """A command as the interface gives it: a value in its field's format and tau_ms."""

    value: int
    tau_ms: int


def q(x: float) -> int:
    return round(x * Q16_ONE)


# --- the LED --------------------------------------------------------------------------------

def test_an_led_is_dark_up_to_its_knee_then_rises_nonlinearly_to_its_gain():
    unit = LedUnit(gain=1.1, knee=0.05)
    assert led_output(0.0, unit, 0.8) == led_output(0.05, unit, 0.8) == 0.0
    assert led_output(0.051, unit, 0.8) > 0.0
    assert led_output(1.0, unit, 0.8) == pytest.approx(1.1)
    ys = [led_output(d / 100, unit, 0.8) for d in range(101)]
    assert all(a <= b for a, b in zip(ys, ys[1:]))
    # gamma < 1: concave past the knee, so the midpoint lies above the chord; gamma > 1 below it
    for gamma, above in ((0.8, True), (2.0, False)):
        mid = led_output(0.525, unit, gamma)
        assert (mid > 0.55) == above, gamma
    assert led_output(0.525, unit, 1.0) == pytest.approx(0.55)  # gamma 1 is linear past the knee


def test_every_unit_differs_within_its_stated_bounds_and_one_seed_builds_the_same_unit():
    units = [Light(P, seed, 2).units for seed in range(200)]
    flat = [u for pair in units for u in pair]
    assert all(1 - P.light_led_gain_spread <= u.gain < 1 + P.light_led_gain_spread for u in flat)
    assert all(P.light_led_knee - P.light_led_knee_spread <= u.knee < P.light_led_knee + P.light_led_knee_spread
               for u in flat)
    assert len({u.gain for u in flat}) == len(flat)  # no two units alike
    assert units[0][0] != units[0][1]  # two LEDs of one robot differ too
    assert Light(P, 7, 2).units == Light(P, 7, 2).units
    # the spread is used: the units reach near both ends of it
    gains = [u.gain for u in flat]
    assert min(gains) < 1 - 0.9 * P.light_led_gain_spread and max(gains) > 1 + 0.9 * P.light_led_gain_spread
    exact = WorldParams(light_led_gain_spread=0.0, light_led_knee_spread=0.0)
    assert Light(exact, 3, 1).units == (LedUnit(1.0, exact.light_led_knee),)


def test_an_led_keeps_its_duty_until_the_next_latch():
    light = Light(P, 1, 1)
    assert light.leds() == 0.0  # dark until commanded
    light.latch(0, 1.0)
    full = light.leds()
    assert full == pytest.approx(P.light_led_counts * light.units[0].gain)
    assert light.leds() == full
    light.latch(0, 0.0)
    assert light.leds() == 0.0
    with pytest.raises(ValueError, match="outside"):
        light.latch(0, 1.5)


# --- the ambient light ----------------------------------------------------------------------

def test_the_ambient_light_drifts_slowly_within_its_bound():
    lo, hi = P.light_ambient_counts - P.light_drift_counts, P.light_ambient_counts + P.light_drift_counts
    slope = drift_slope_max(P)
    for seed in range(5):
        light = Light(P, seed, 0)
        values = [light.ambient(t * 1000.0) for t in range(0, 4 * 3600, 2)]  # 4 h, every 2 s
        assert all(lo <= v <= hi for v in values)
        assert max(values) - min(values) > P.light_drift_counts  # it does move
        assert max(abs(b - a) for a, b in zip(values, values[1:])) <= 2.0 * slope
    # a function of time alone: asking draws nothing and gives the same value again
    light = Light(P, 3, 0)
    state = light._rng.state_words()
    assert light.ambient(12_345) == light.ambient(12_345)
    assert light._rng.state_words() == state
    assert Light(P, 3, 0).ambient(60_000) != Light(P, 4, 0).ambient(60_000)  # seeded phases


def test_no_drift_is_a_constant_room():
    still = WorldParams(light_drift_counts=0.0)
    light = Light(still, 5, 0)
    assert {light.ambient(t * 7_919.0) for t in range(100)} == {still.light_ambient_counts}


# --- shading --------------------------------------------------------------------------------

def test_without_shading_the_heading_changes_nothing():
    light = Light(P, 2, 0)
    assert {light.shading(a / 10) for a in range(-40, 40)} == {1.0}


def test_a_shaded_sensor_keeps_less_of_the_ambient_the_further_it_faces_from_the_source():
    p = WorldParams(light_shade=0.6, light_source_deg=90.0, light_sensor_deg=-90.0)
    light = Light(p, 2, 0)
    # facing the source: the heading plus the sensor's offset points at 90 deg
    assert light.shading(math.radians(180.0)) == pytest.approx(1.0)
    assert light.shading(math.radians(0.0)) == pytest.approx(1.0 - 0.6)  # facing away
    assert light.shading(math.radians(90.0)) == pytest.approx(1.0 - 0.3)  # side on
    full = Light(dataclasses.replace(p, light_shade=1.0), 2, 0)
    assert full.shading(0.0) == pytest.approx(0.0, abs=1e-12)


# --- the sensor -----------------------------------------------------------------------------

def test_the_adc_rounds_to_a_count_and_clips_to_twelve_bits():
    assert [adc_counts(v) for v in (-50.0, -0.6, -0.4, 0.49, 0.5, 1234.5, 4094.4, 4095.6, 1e9)] == [
        0, 0, 0, 0, 1, 1235, 4094, ADC_MAX, ADC_MAX]
    bright = WorldParams(light_led_counts=10_000.0)
    light = Light(bright, 1, 1)
    light.latch(0, 1.0)
    assert {light.read(0, 0.0) for _ in range(50)} == {ADC_MAX}
    dark = WorldParams(light_ambient_counts=0.0, light_drift_counts=0.0, light_sigma_counts=5.0)
    reads = [Light(dark, s, 0).read(0, 0.0) for s in range(200)]
    assert min(reads) == 0 and max(reads) > 0  # noise below 0 clips to 0


def test_the_readings_scatter_by_the_configured_noise_around_the_expected_light():
    p = WorldParams(light_drift_counts=0.0, light_sigma_counts=8.0)
    light = Light(p, 9, 1)
    light.latch(0, 0.5)
    want = light.expected(0, 0.0)
    reads = [light.read(0, 0.0) for _ in range(4000)]
    assert all(isinstance(r, int) for r in reads)
    assert statistics.fmean(reads) == pytest.approx(want, abs=0.5)
    assert statistics.pstdev(reads) == pytest.approx(8.0, rel=0.05)
    quiet = Light(dataclasses.replace(p, light_sigma_counts=0.0), 9, 1)
    quiet.latch(0, 0.5)
    assert {quiet.read(0, 0.0) for _ in range(10)} == {adc_counts(quiet.expected(0, 0.0))}


# --- the world ------------------------------------------------------------------------------

def motor_script(world: World, lit: bool) -> list:
    """Poses, packets and times of a few moves; ``lit``: the same moves with an LED and readings."""
    out = []
    for k, (f1, f2, tau) in enumerate(((0.6, 0.6, 400), (0.7, -0.7, 300), (0.0, 0.0, 0), (-0.5, -0.55, 650))):
        motors = [Cmd(q(f1), tau), Cmd(q(f2), tau)]
        world.execute(([Cmd(q(0.25 * k), min(tau, 200 * k))] if lit else []) + motors)
        if lit:
            world.read_scalar(1)
        out.append((world.true_pose(), world.read_pose(), world.time_ms))
    return out


def test_a_robot_without_light_builds_no_light_model():
    assert World(P, 1).light is None
    assert World(P, 1, layout=SasLayout(("motor", "motor"), ("pose",))).light is None


def test_the_light_never_moves_the_body_or_its_camera():
    """Its draws are its own stream's: the same seed's motion, packets and times are the
    millirobot's, LED commands and brightness readings added (the LED's taus kept shorter)."""
    assert motor_script(World(P, 4), lit=False) == motor_script(World(P, 4, layout=LIT), lit=True)


def test_the_world_latches_led_commands_and_reads_the_brightness_sensor_as_q16_counts():
    w = World(dataclasses.replace(P, light_sigma_counts=0.0, light_drift_counts=0.0), 5, layout=LED_ONLY)
    dark = w.read_scalar(0)
    assert dark.value == round(P.light_ambient_counts) << 16 and dark.seq == 0
    w.execute([Cmd(Q16_ONE, 500)])
    lit = w.read_scalar(0)
    assert lit.value == adc_counts(P.light_ambient_counts + P.light_led_counts * w.light.units[0].gain) << 16
    assert lit.seq == 1 and lit.value & 0xFFFF == 0
    assert w.read_scalar(0).value == lit.value  # still lit: the duty holds after tau
    w.execute([Cmd(0, 0)])  # a skill that does not command the LED sends (0, 0): dark
    assert w.read_scalar(0).value == dark.value


def test_an_action_lasts_its_longest_tau_led_included_plus_the_overhead():
    w = World(P, 6, layout=LED_ONLY)
    w.execute([Cmd(q(0.5), 700)])
    assert w.time_ms == 700 + P.overhead_ms
    w = World(P, 6, layout=LIT)
    w.execute([Cmd(q(0.5), 3000), Cmd(0, 0), Cmd(0, 0)])
    assert w.time_ms == 3000 + P.overhead_ms


def test_the_brightness_follows_the_ambient_drift_and_the_heading_under_shading():
    p = WorldParams(light_sigma_counts=0.0, light_shade=1.0)
    w = World(p, 8, layout=SasLayout(("motor", "motor"), ("brightness",)))
    b0 = w.read_scalar(0).value >> 16
    assert b0 == adc_counts(w.light.ambient(0) * w.light.shading(0.0))
    for _ in range(3):
        w.execute([Cmd(q(0.8), 500), Cmd(q(-0.8), 500)])  # turning in place
    b1 = w.read_scalar(0).value >> 16
    _, _, psi = w.true_pose()
    assert abs(psi) > 30
    assert b1 == adc_counts(w.light.ambient(w.time_ms) * w.light.shading(math.radians(psi)))
    assert b1 < b0


def test_bad_actions_and_layouts_are_refused():
    w = World(P, 1, layout=LIT)
    with pytest.raises(ValueError, match="3 actuators"):
        w.execute([Cmd(0, 0), Cmd(0, 0)])
    with pytest.raises(ValueError, match="LED duty"):
        w.execute([Cmd(-1, 0), Cmd(0, 0), Cmd(0, 0)])
    with pytest.raises(ValueError, match="not a brightness sensor"):
        w.read_scalar(0)
    with pytest.raises(ConfigError, match=r"sas.actuators\[1\]: .*'servo'"):
        SasLayout(("motor", "servo"), ())
    with pytest.raises(ConfigError, match="at most 2 motors"):
        SasLayout(("motor", "led", "motor", "motor"), ())


def test_the_layout_of_a_robot_config_follows_its_sas_order():
    robot = parse_robot(tomllib.loads((ROOT / "examples" / "led-and-motors.toml").read_text()))
    assert SasLayout.of(robot) == SasLayout(("led", "motor", "motor"), ("pose",))
    assert World.for_robot(robot, 3).light is not None


# --- the config -----------------------------------------------------------------------------

@pytest.mark.parametrize("kw, key", [
    (dict(light_led_knee_spread=0.1), "light_led_knee_spread"), (dict(light_led_knee=0.01), "light_led_knee"),
    (dict(light_drift_counts=500.0), "light_drift_counts"), (dict(light_ambient_counts=100.0), "light_ambient_counts"),
    (dict(light_led_gamma=0.1), "light_led_gamma"), (dict(light_shade=1.5), "light_shade"),
])
def test_a_light_field_out_of_its_bound_is_refused_naming_it(kw, key):
    with pytest.raises(ValueError, match=rf"^world\.{key} must be"):
        WorldParams(**kw)


def test_a_motor_force_beyond_full_scale_is_refused():
    with pytest.raises(ValueError, match="motor forces"):
        World(P, 1, layout=LIT).execute([Cmd(0, 0), Cmd(Q16_ONE + 1, 100), Cmd(0, 100)])


def test_one_motor_drives_the_left_wheel_and_the_right_one_rests():
    one = World(P, 2, layout=SasLayout(("led", "motor"), ("brightness",)))
    two = World(P, 2)
    one.execute([Cmd(q(0.3), 100), Cmd(q(0.7), 500)])
    two.execute([Cmd(q(0.7), 500), Cmd(0, 0)])
    assert one.true_pose() == two.true_pose() and one.time_ms == two.time_ms
    assert one.true_pose()[2] < 0  # the left wheel alone turns it clockwise
