"""The example configs in examples/ stay valid and do what their comments say."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tinydsm.cli import main
from tinydsm.config.experiment import load_experiment

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_the_payload_experiment_keeps_its_own_seed_unless_the_command_line_overrides_it():
    exp = load_experiment(EXAMPLES / "payload-experiment.toml")
    assert (exp.minutes, exp.seed, exp.events[0].at_ms, exp.events[0].grams) == (18.0, 1, 390_000, 380.0)
    assert load_experiment(EXAMPLES / "payload-experiment.toml", seed=7, minutes=8.0).seed == 7


@pytest.mark.slow
def test_the_payload_experiment_adds_the_load_at_its_time(tmp_path, capsys):
    exp = tmp_path / "exp.toml"
    exp.write_text((EXAMPLES / "payload-experiment.toml").read_text().replace("at_min = 6.5", "at_min = 1.5")
                   .replace("minutes = 18", "minutes = 2"))
    assert main(["run", "--experiment", str(exp), "--out", str(tmp_path / "o")]) == 0
    rows = [json.loads(x) for x in (tmp_path / "o" / "trace.jsonl").read_text().splitlines()]
    loaded = [r for r in rows if "payload:380g" in r["events"]]
    assert len(loaded) == 1 and loaded[0]["t_ms"] >= 90_000 and loaded[0]["payload_g"] == 380.0


def test_the_robot_without_motors_has_no_masterable_skills(tmp_path, capsys):
    assert main(["run", "--config", str(EXAMPLES / "no-motors.toml"), "--out", str(tmp_path / "o")]) == 0
    assert "no masterable skills" in capsys.readouterr().out


def test_the_robot_with_a_led_develops_and_generates_with_the_led_driven(tmp_path, capsys):
    from tinydsm.config.robot import load_robot
    from tinydsm.experiments.development import has_masterable_skills

    assert has_masterable_skills(load_robot(EXAMPLES / "led-and-motors.toml"))
    assert main(["generate", "--config", str(EXAMPLES / "led-and-motors.toml"), "-o", str(tmp_path / "fw")]) == 0
    assert "left out" not in capsys.readouterr().out
    assert "{Driver::LED, 0u},  // led (type led)" in (tmp_path / "fw" / "generated" / "dsm_firmware.hpp").read_text()


@pytest.mark.parametrize("name", ["led-robot", "millirobot-led"])
def test_the_lighting_robots_budget_their_skills_by_their_spec(name, capsys):
    """LB's records hold one learned parameter and one observation; SOS's steps its 18 pulses and gaps."""
    from tinydsm.config.robot import load_robot
    from tinydsm.model.agent import memory_map

    robot = load_robot(EXAMPLES / f"{name}.toml")
    layouts = {r.tag: r.layout.name for r in memory_map(robot).requests}
    assert layouts["skill:LB/state"] == "SkillState1" and layouts["skill:LB/fitness"] == "FitnessVectors1"
    assert layouts["skill:SOS/steps"] == "SequenceSteps18" and "skill:SOS/learner" not in layouts
    assert main(["budget", "--detail", "--config", str(EXAMPLES / f"{name}.toml")]) == 0
    out = capsys.readouterr().out
    assert "skill:SOS/steps" in out and "skill:LB/learner" in out


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_led_robot_develops_its_lighting_in_the_light_world(seed, tmp_path, capsys):
    """tinydsm run develops led-robot in the simulated light (sim/light.py, World.for_robot):
    LB reaches f_thr within the 5 minutes, and SOS, built on its pulses, after it."""
    out = tmp_path / "o"
    assert main(["run", "--config", str(EXAMPLES / "led-robot.toml"), "--minutes", "5", "--seed", str(seed),
                 "--out", str(out)]) == 0
    skills = {s["name"]: s for s in json.loads((out / "summary.json").read_text())["skills"]}
    lb, sos = skills["LB"]["learned_min"], skills["SOS"]["learned_min"]
    assert lb is not None and sos is not None and lb <= sos <= 5.0, (lb, sos)


def test_the_led_and_motors_body_develops_its_two_motion_skills_and_its_led_stays_dark(tmp_path, capsys):
    """examples/led-and-motors.toml's comment: AML and AMA develop, and no skill lights the LED."""
    import json

    assert main(["run", "--config", str(EXAMPLES / "led-and-motors.toml"), "--minutes", "5", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    rows = [json.loads(ln) for ln in (tmp_path / "trace.jsonl").read_text().splitlines()]
    assert sorted(rows[-1]["skills"]) == ["AMA", "AML"]
    assert any(rows[-1]["skills"][s]["f"] >= 0.95 for s in ("AML", "AMA")), summary
    led = [action[0] for r in rows for action in r["motor"]]  # [sas] actuators = led, m1, m2
    assert led and all(cmd == [0, 0] for cmd in led)
