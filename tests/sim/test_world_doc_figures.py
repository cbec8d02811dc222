"""The figures docs/world.md quotes of the robot, the `[world]` ranges, the pose packet's reach,
the stable step and the world's stepping, each read from `WorldParams` and `BOUNDS` (the
imperfections' sizes and the time section: test_world_figures.py; the presets: test_presets.py)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tinydsm.config.world import BOUNDS, POSE_LIMIT_MM, WorldParams

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "world.md").read_text()
TEXT = " ".join(DOC.split())
P = WorldParams()


def _section(heading: str) -> str:
    return " ".join(DOC.split(f"\n{heading}\n", 1)[1].split("\n## ", 1)[0].split())


def test_the_robot_is_the_default_world_s():
    assert (f"Body {P.body_length_mm:g} × {P.body_width_mm:g} mm, {P.mass_g:g} g, two driven wheels "
            f"{P.track_width_mm:g} mm apart and two passive wheels, in an {P.arena_width_mm:g} × "
            f"{P.arena_height_mm:g} mm arena") in TEXT


#: The rows that name their fields in words.
WORDS = {"body length, width, track": ("body_length_mm", "body_width_mm", "track_width_mm"),
         "arena width, height": ("arena_width_mm", "arena_height_mm")}
RANGE = re.compile(r"([\[(])(−?[\d,.]+(?:\^\d+)?), (−?[\d,.]+(?:\^\d+)?)([\])])")


def _number(text: str) -> float:
    text = text.replace(",", "").replace("−", "-")
    base, _, power = text.partition("^")
    return float(base) ** (int(power) if power else 1)


def _ranges() -> dict[str, tuple[str, float, float, str]]:
    """field -> (lower bracket, lo, hi, upper bracket) as the table gives it."""
    section = DOC.split("| field | range | why |", 1)[1].split("\n\n", 1)[0]
    out = {}
    for line in section.strip().splitlines()[1:]:
        field, cell = (c.strip() for c in line.strip("|").split(" | ")[:2])
        names = WORDS.get(field) or tuple(re.findall(r"`(\w+)`", field))
        ranges = RANGE.findall(cell)
        if len(ranges) == 1:
            ranges *= len(names)
        assert len(ranges) == len(names), line
        for name, (lo_b, lo, hi, hi_b) in zip(names, ranges):
            out[name] = (lo_b, _number(lo), _number(hi), hi_b)
    return out


def test_the_table_of_ranges_names_every_bounded_field():
    assert set(_ranges()) == set(BOUNDS)


@pytest.mark.parametrize("name", sorted(BOUNDS))
def test_each_range_is_the_bound_the_config_applies(name):
    lo_b, lo, hi, hi_b = _ranges()[name]
    b_lo, b_open, b_hi = BOUNDS[name]
    assert (lo, lo_b == "(", hi) == (b_lo, b_open, b_hi)
    assert hi_b == (")" if name == "dead_zone" else "]")  # the dead zone: below 1, WorldParams' own check
    with pytest.raises(ValueError):
        WorldParams(**{name: b_hi * 1.01 + 1})


def test_the_reach_arithmetic_is_the_bounds():
    from tinydsm.model.sas import TAU_MAX_MS

    arena, gain, speed = BOUNDS["arena_width_mm"][2], BOUNDS["gain_left"][2], BOUNDS["free_speed_mm_s"][2]
    seconds = (TAU_MAX_MS + BOUNDS["push_max_ms"][2] + BOUNDS["max_settle_ms"][2]) / 1000
    reach = arena + gain * speed * seconds
    assert f"Q16.16 mm in an int32 (|x| < {POSE_LIMIT_MM + 1:,} mm)" in TEXT
    assert f"it drives at most {TAU_MAX_MS // 1000:g} s plus the push" in TEXT
    assert (f"is at most {arena:,.0f} + {gain:g} × {speed:g} mm/s × {seconds:g} s = {reach:,.0f} mm "
            "(`tests/config/test_world_bounds.py` checks it)") in TEXT
    assert reach < POSE_LIMIT_MM


def test_the_sequence_reach_and_its_refusal_are_the_loader_s(tmp_path):
    """The default square's reach, and the error of 64 rounds of 1 m moves."""
    from tinydsm.config.robot import load_robot
    from tinydsm.model.errors import ConfigError
    from tinydsm.model.fixed import Q16_ONE

    robot = load_robot()
    ms = next(s for s in robot.skills if s.kind == "sequence")
    step = sum(1.5 * s.distance / Q16_ONE for s in robot.skills if s.name in ms.steps and s.kind == "move_linear")
    reach = max(robot.world.arena_width_mm, robot.world.arena_height_mm) + ms.repeat * step
    assert f"the default square reaches {reach:,.0f} mm" in TEXT
    quoted = re.search(r"\(`(skills\[4\]\.repeat = 64: [^`]*)`\s+for 1 m moves", TEXT).group(1)
    config = (ROOT / "tinydsm" / "configs" / "millirobot.toml").read_text()
    config = config.replace("repeat = 4\n", "repeat = 64\n")
    assert config.count("distance_mm = 50.0\n") == 1  # ML's
    config = config.replace("distance_mm = 50.0\n", "distance_mm = 1000.0\n")
    (tmp_path / "r.toml").write_text(config)
    with pytest.raises(ConfigError) as e:
        load_robot(tmp_path / "r.toml")
    assert str(e.value).startswith(quoted)


def test_the_stable_step_and_a_light_body_s_refusal_are_the_world_s():
    assert f"({P.max_stable_step_ms():.0f} ms for the default robot)" in TEXT
    quoted = re.search(r"\(`(world\.mass_g = 5: [^`]*)`\)", TEXT).group(1)
    with pytest.raises(ValueError) as e:
        WorldParams(mass_g=5.0)
    assert quoted.split(": ", 1)[1] in str(e.value), (quoted, str(e.value))


def test_the_physics_step_and_the_light_stream_are_the_world_s():
    from tinydsm.sim.light import STREAM_LIGHT

    assert f"is stepped at `physics_step_ms` ({P.physics_step_ms:g} ms)" in TEXT
    assert f"its light model from a stream of its own (`Rng(seed, {STREAM_LIGHT})`" in TEXT


def test_the_light_s_streams_and_drift_weights_are_the_models():
    from tinydsm.hil.faults import STREAM_LINK
    from tinydsm.model.rng import STREAM_WORLD
    from tinydsm.sim.light import DRIFT_WEIGHTS, STREAM_LIGHT

    light = _section("## Light: an LED, the room and a brightness sensor")
    assert (f"the light's own stream of the seed (`Rng(seed, {STREAM_LIGHT})`, beside the world's stream "
            f"{STREAM_WORLD} and the link faults' {STREAM_LINK})") in light
    a, b = DRIFT_WEIGHTS
    assert f"`light_ambient_counts + light_drift_counts · ({a:g} sin(2πt/P + a) + {b:g} sin(2πt/(φP) + b))`" in light
    assert f"2π · drift · ({a:g} + {b:g}/φ) / P counts per second" in light
    assert "`Rng(seed, STREAM_WORLD)`" in TEXT
