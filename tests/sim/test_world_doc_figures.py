"""The figures docs/world.md quotes of the robot, the world's stepping and the light's streams,
each read from `WorldParams` and the models' constants (the imperfections' sizes and the time
section: test_world_figures.py; the ranges, the reach and the stable step:
tests/config/test_world_bounds.py; the presets: test_presets.py)."""

from __future__ import annotations

from pathlib import Path

from tinydsm.config.world import WorldParams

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
