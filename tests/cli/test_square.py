"""``tinydsm square`` on bodies other than the built-in one: which sequence it executes, and
what it refuses (one line, exit 2, nothing written)."""

from __future__ import annotations

from pathlib import Path

import pytest

from tinydsm.cli import main
from tinydsm.cli.commands.square import RecordingIO
from tinydsm.config.robot import load_robot
from tinydsm.sim.world import World

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _refused(capsys, tmp_path, argv, *words):
    out = tmp_path / "sq"
    assert main(["square", "--minutes", "0.05", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and all(w in err[0] for w in words), err
    assert not out.exists()


def test_a_robot_whose_only_sequence_drives_no_motor_is_refused_naming_the_config(capsys, tmp_path):
    config = str(EXAMPLES / "led-robot.toml")
    _refused(capsys, tmp_path, ["--config", config], f"--config = '{config}'", "no sequence skill that drives a motor")


def test_a_sequence_that_drives_no_motor_is_refused_naming_the_skill(capsys, tmp_path):
    _refused(capsys, tmp_path, ["--config", str(EXAMPLES / "millirobot-led.toml"), "--skill", "SOS"],
             "--skill = 'SOS'", "drives no motor", "choose one of MS")


@pytest.mark.parametrize("skill", ["ML", "XX", ""])  # "" is a name too, not "the default"
def test_a_skill_that_is_no_sequence_is_refused_naming_it(capsys, tmp_path, skill):
    _refused(capsys, tmp_path, ["--skill", skill], f"--skill = '{skill}'", "is not a sequence skill")


def _square_on_the_camera(tmp_path) -> str:
    """The camera-less body (tests/cli/bodies.py) with its square requiring MC, the skill built on
    the camera it lacks: the square can never be discovered."""
    from tests.cli.bodies import camera_less

    path = camera_less(tmp_path)
    text = path.read_text()
    assert 'requires = ["ML", "MA"]' in text
    path.write_text(text.replace('requires = ["ML", "MA"]', 'requires = ["ML", "MA", "MC"]', 1))
    return str(path)


def test_a_square_the_body_can_never_develop_is_refused_up_front(capsys, tmp_path):
    config = _square_on_the_camera(tmp_path)
    _refused(capsys, tmp_path, ["--config", config], f"--config = '{config}'", "can never develop MS")
    _refused(capsys, tmp_path, ["--config", config, "--skill", "MS"], "--skill = 'MS'", "can never develop MS")


def test_recording_io_is_a_whole_world_io_scalar_sensors_included():
    robot = load_robot(EXAMPLES / "millirobot-led.toml")
    plain, recorded = World.for_robot(robot, 1), World.for_robot(robot, 1)
    light = robot.sas_sensors.index("light")
    assert RecordingIO(recorded).read_scalar(light) == plain.read_scalar(light)
