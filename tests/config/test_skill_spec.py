"""Skills written in the skill language (tinydsm/config/skill_spec.py): the written millirobot
is the built-in one, step for step; every bad spec is one line naming the skill and the field,
exit 2, with nothing written."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path
from typing import Any, Callable

import pytest

from tinydsm.config.experiment import load_experiment
from tinydsm.config.robot import load_robot, parse_robot
from tinydsm.experiments.development import Development
from tinydsm.model.agent import plan_hash, plan_allocations

from tests.test_cli_errors import assert_one_line_error, run_cli, to_toml

WRITTEN_PATH = Path(__file__).resolve().parents[2] / "examples" / "millirobot-written.toml"
WRITTEN = tomllib.loads(WRITTEN_PATH.read_text())
SKILL = {s["name"]: i for i, s in enumerate(WRITTEN["skills"])}  # AML 0, AMA 1, ML 2, MA 3, MS 4


def test_the_written_skills_are_the_kinds_templates():
    written, builtin = load_robot(WRITTEN_PATH), load_robot()
    for w, b in zip(written.skills, builtin.skills, strict=True):
        assert (w.name, w.program, w.learner, w.f_threshold, w.steps, w.repeat, w.base) == \
               (b.name, b.program, b.learner, b.f_threshold, b.steps, b.repeat, b.base)
    # a written skill's program is part of what an image is resumed under
    assert plan_hash(written, plan_allocations(written)) != plan_hash(builtin, plan_allocations(builtin))


def test_the_written_millirobot_develops_step_for_step_as_the_builtin_one():
    exp = load_experiment(minutes=3.0, seed=3)
    runs = [Development(r, exp).rows() for r in (load_robot(WRITTEN_PATH), load_robot())]
    drop = ("image", "digest")
    n = 0
    for a, b in zip(*runs, strict=True):
        assert {k: v for k, v in a.items() if not any(d in k for d in drop)} == \
               {k: v for k, v in b.items() if not any(d in k for d in drop)}
        n += 1
    assert n > 50


def skill(d: dict, name: str) -> dict:
    return d["skills"][SKILL[name]]


def _led(d: dict) -> None:
    d["kg"]["actuators"]["lamp"] = "led"
    d["sas"]["actuators"].append("lamp")
    skill(d, "AML")["actuators"].append("lamp")
    skill(d, "AML")["command"]["lamp"] = {"duty": 0.5, "tau_ms": 500}


def _laser(d: dict) -> None:
    d["kg"]["actuators"]["beam"] = "laser"
    skill(d, "AML")["actuators"].append("beam")
    skill(d, "AML")["command"]["beam"] = {"power": 1.0}


def _brightness(d: dict) -> None:
    d["kg"]["sensors"]["eye"] = "brightness"
    skill(d, "AML")["sensors"] = ["eye"]


def _wide_servo(d: dict) -> None:
    """A servo of the user's type with a field 40,000 degrees wide, learned over all of it."""
    d["types"] = {"actuators": {"servo": {"hold": "latch", "command": {
        "angle": {"format": "q16", "range": [-20000.0, 20000.0]}, "tau_ms": {"format": "int", "range": [0, 2000]}}}}}
    d["kg"]["actuators"]["joint"] = "servo"
    skill(d, "AML")["actuators"].append("joint")
    skill(d, "AML")["command"]["joint"] = {"angle": "a", "tau_ms": 300}
    skill(d, "AML")["learn"]["a"] = [-20000.0, 20000.0]


def _no_source(d: dict) -> None:
    d["types"] = {"sensors": {"thermo": {"reasoner": "scalar", "packet": {"c": {"format": "q16",
                                                                              "range": [-40.0, 125.0]}}}}}


BAD_SPECS: dict[str, tuple[Callable[[dict], Any], tuple[str, ...]]] = {
    "unknown observation field": (lambda d: skill(d, "AML")["fitness"]["o"].__setitem__(0, "dz"),
                                  ("skills[0].fitness.o[0]", "skill AML", "unknown name 'dz'")),
    "unknown command field": (lambda d: skill(d, "AML")["command"]["m1"].update(speed=1.0),
                              ("skills[0].command.m1.speed", "skill AML", "not a command field")),
    "missing command field": (lambda d: skill(d, "AML")["command"]["m1"].pop("tau_ms"),
                              ("skills[0].command.m1.tau_ms", "skill AML", "is required")),
    "learned parameter without a range": (lambda d: skill(d, "AML")["learn"].pop("f2"),
                                          ("skills[0].command.m2.force = 'f2'", "skill AML", "no range")),
    # the learners' step width takes hi - lo as an int32: wider, the C++ runtime's (saturated) and
    # the model's (exact) widths differ
    "a learned range wider than an int32": (_wide_servo, ("skills[0].learn.a = [-20000.0, 20000.0]", "skill AML",
                                                          "span at most 32768")),
    "range outside the field's": (lambda d: skill(d, "AML")["learn"].update(f1=[-2.0, 1.0]),
                                  ("skills[0].learn.f1", "skill AML", "force range")),
    "overflow-capable expression": (lambda d: skill(d, "AML")["fitness"]["r"].__setitem__(1, "t0 << 4"),
                                    ("skills[0].fitness.r[1]", "skill AML", "(t0 << 4)", "outside int32")),
    "a term nested deeper than Python recurses": (
        lambda d: skill(d, "AML")["fitness"]["o"].__setitem__(0, "(" * 3000 + "dx" + ")" * 3000),
        ("skills[0].fitness.o[0]", "skill AML", "nested more than 32 levels deep")),
    "a boolean as a fitness term": (lambda d: skill(d, "ML")["fitness"]["r"].__setitem__(0, True),
                                    ("skills[2].fitness.r[0] = true", "skill ML", "a string or a finite number")),
    "overflow in a sum": (lambda d: skill(d, "MS")["fitness"]["o"].__setitem__(0, "abs(dx) + abs(dy)"),
                          ("skills[4].fitness.o[0]", "skill MS", "outside int32")),
    "a range that can be negative": (lambda d: skill(d, "ML")["fitness"]["r"].__setitem__(0, "dx"),
                                     ("skills[2].fitness.r[0]", "skill ML", "negative")),
    "vectors of two lengths": (lambda d: skill(d, "ML")["fitness"]["o"].append("dy"),
                               ("skills[2].fitness", "one length")),
    "a sequence containing itself": (lambda d: skill(d, "MS")["steps"].append("MS"),
                                     ("skills[4].steps", "'MS'", "skill MS", "cannot contain itself")),
    "an actuator not among the skill's": (lambda d: skill(d, "AML")["command"].update(m3={"force": 0, "tau_ms": 0}),
                                          ("skills[0].command.m3", "skill AML", "not one of its actuators")),
    "an actuator of an undeclared type": (_laser, ("skills[0].command.beam", "skill AML", "'laser'",
                                                   "not declared")),
    "a motion field on a scalar sensor": (_brightness, ("skills[0].fitness.t[0]", "skill AML", "unknown name 'dx'")),
    "a sequence step observing another sensor": (
        lambda d: (_brightness(d), skill(d, "AML")["fitness"].update(t=["b"], r=[1.0], o=["b"]),
                   skill(d, "MS")["steps"].append("AML")),
        ("skills[4].steps", "skill MS", "observe its sensor")),
    "a sequence step written after it observing another sensor": (
        lambda d: (_brightness(d), d["kg"]["actuators"].update(lamp="led"), d["skills"].append(
            {"name": "GLOW", "sensors": ["eye"], "actuators": ["lamp"], "learn": {"duty": [0.0, 1.0]},
             "constants": {"r": 1000.0}, "command": {"lamp": {"duty": "duty", "tau_ms": 200}},
             "fitness": {"t": ["2000"], "r": ["r"], "o": ["b"]}}),
                   skill(d, "AML").update(sensors=["pose"]), skill(d, "MS")["requires"].append("GLOW"),
                   skill(d, "MS")["steps"].append("GLOW")),
        ("skills[4].steps", "'GLOW'", "skill MS", "step GLOW observes eye, the sequence pose", "observe its sensor")),
    # a scalar's field and its change are names of the fitness language
    "a scalar field named as a target": (
        lambda d: d.update(types={"sensors": {"thermo": {"source": "adc", "reasoner": "scalar", "packet": {
            "t1": {"format": "q16", "range": [-40.0, 125.0]}}}}}),
        ("types.sensors.thermo.packet = 't1'", "the observation 't1'")),
    "a scalar field whose change is named as a function": (
        lambda d: d.update(types={"sensors": {"thermo": {"source": "adc", "reasoner": "scalar", "packet": {
            "max": {"format": "q16", "range": [-40.0, 125.0]}}}}}),
        ("types.sensors.thermo.packet = 'max'", "the observation 'max'")),
    "a sensor type with no source": (_no_source, ("types.sensors.thermo.source", "is required")),
    "a misspelt [types] group": (lambda d: d.update(types={"sensorz": {}}),
                                 ("types.sensorz", "is not a known key", "(did you mean 'sensors'?)")),
    "a misspelt sensor type key": (
        lambda d: (_no_source(d), d["types"]["sensors"]["thermo"].update(sorce="adc")),
        ("types.sensors.thermo.sorce = 'adc'", "is not a known key (did you mean 'source'?)")),
    "a misspelt packet field key": (
        lambda d: d.update(types={"sensors": {"thermo": {"source": "adc", "reasoner": "scalar", "packet": {
            "c": {"format": "q16", "rnge": [-40.0, 125.0]}}}}}),
        ("types.sensors.thermo.packet.c.rnge", "is not a known key (did you mean 'range'?)")),
    "a misspelt actuator type key": (
        lambda d: d.update(types={"actuators": {"beam": {"comand": {}}}}),
        ("types.actuators.beam.comand", "is not a known key (did you mean 'command'?)")),
    "a reused parameter of a skill not required": (
        lambda d: skill(d, "ML").update(requires=["AMA"]), ("skills[2].command.m1.force", "skill ML", "requires")),
    "a reused parameter the skill does not learn": (
        lambda d: skill(d, "ML")["command"]["m1"].update(force="AML.g"), ("skills[2].command.m1.force", "'AML.g'")),
    **{f"a reused parameter written {v!r}": (
        lambda d, v=v: skill(d, "ML")["command"]["m1"].update(force=v),
        (f"skills[2].command.m1.force = {v!r}", "skill ML: SKILL.param names both a skill written before this one "
                                                "and a parameter it learns")) for v in (".", "AML.", ".f1")},
    # ML's tau is a whole number of ms: as a Q16.16 force, 500 ms would be 0.0076 (its range,
    # [0, 8000] raw, lies inside the force's [-65536, 65536], so only the format tells them apart)
    "a reused parameter of another format": (
        lambda d: d["skills"].append({
            "name": "CREEP", "requires": ["ML"], "sensors": ["pose"], "actuators": ["m1", "m2"],
            "constants": {"d": 10.0},
            "command": {"m1": {"force": "ML.tau", "tau_ms": 300}, "m2": {"force": "ML.tau", "tau_ms": 300}},
            "fitness": {"t": ["d"], "r": ["d"], "o": ["dx"]}}),
        ("skills[5].command.m1.force = 'ML.tau'", "skill CREEP", "learned in format int",
         "the force field's format is q16")),
    "a kind's key on a written skill": (lambda d: skill(d, "ML").update(distance_mm=50.0),
                                        ("skills[2].distance_mm", "skill ML")),
}


def test_a_field_name_cannot_write_a_line_of_its_own_into_the_generated_cpp(tmp_path, capsys):
    """A newline in a command field's name ended the generated comment it is written into
    (``// lamp du`` and then ``#error`` as a line of dsm_skills.cpp)."""
    from tinydsm.cli import main

    path = tmp_path / "robot.toml"
    path.write_text(WRITTEN_PATH.read_text().replace("[sas]", '''[types.actuators.lamp]
hold = "latch"
command = { "du\\n#error" = { format = "q16", range = [0.0, 1.0] }, tau_ms = { format = "int", range = [0, 100] } }

[sas]''', 1))
    rc = main(["generate", "--config", str(path), "-o", str(tmp_path / "o")])
    err = assert_one_line_error(capsys, tmp_path, rc, "types.actuators.lamp.command = 'du\\n#error'")
    assert "ASCII letters, digits and _" in err


@pytest.mark.parametrize("case", BAD_SPECS)
def test_a_bad_spec_is_one_line_naming_the_skill_and_the_field(case, tmp_path, capsys):
    mutate, names = BAD_SPECS[case]
    d = copy.deepcopy(WRITTEN)
    mutate(d)
    path = tmp_path / "robot.toml"
    path.write_text(to_toml(d))
    assert_one_line_error(capsys, tmp_path, run_cli(tmp_path, path), *names)


def test_a_user_sensor_type_is_read_in_the_form_the_builtins_use():
    d = copy.deepcopy(WRITTEN)
    d["types"] = {"sensors": {"tracker": {"source": "uart", "reasoner": "motion", "packet": {
        k: {"format": "q16", "range": r} for k, r in (("x", [-100.0, 100.0]), ("y", [-100.0, 100.0]),
                                                      ("psi", [-180.0, 180.0]))}}}}
    d["kg"]["sensors"] = {"pose": "tracker"}
    assert parse_robot(d).skills[0].program.sensor == "tracker"


def test_generate_refuses_a_written_skill_beyond_the_runtimes_buffers_with_one_line(tmp_path, capsys):
    from tinydsm.cli import main

    d = copy.deepcopy(WRITTEN)
    aml = skill(d, "AML")
    aml["learn"]["tau"] = [0, 8000]
    aml["command"] = {"m1": {"force": "f1", "tau_ms": "tau"}, "m2": {"force": "f2", "tau_ms": "tau"}}
    path = tmp_path / "robot.toml"
    path.write_text(to_toml(d))
    assert parse_robot(d).skills[0].program.params[2].name == "tau"  # the model runs it
    rc = main(["generate", "--config", str(path), "-o", str(tmp_path / "o")])
    assert_one_line_error(capsys, tmp_path, rc, "skills[0].learn = ['f1', 'f2', 'tau']", "skill AML",
                          "at most 2 learned parameters")
    d = copy.deepcopy(WRITTEN)
    skill(d, "ML")["fitness"] = {"t": ["d", "0", "0", "0"], "r": ["d >> 1", "1", "1", "1"], "o": ["dx", "0", "0", "0"]}
    path.write_text(to_toml(d))
    assert len(parse_robot(d).skills[2].program.o) == 4  # the model runs it
    rc = main(["generate", "--config", str(path), "-o", str(tmp_path / "o")])
    assert_one_line_error(capsys, tmp_path, rc, "skills[2].fitness = '4 terms'", "skill ML",
                          "at most 3 observations o (and as many t and r)")


def test_a_skill_commanding_an_led_loads_and_its_action_commands_every_actuator():
    d = copy.deepcopy(WRITTEN)
    _led(d)
    robot = parse_robot(d)
    aml = robot.skill("AML")
    assert robot.command_targets(aml) == (0, 1, 2) and robot.sas_actuators[2] == "lamp"
    (a,) = aml.program.actions([100, -200], [], robot.command_targets(aml), 3)
    assert [(c.value, c.tau_ms) for c in a] == [(100, 500), (-200, 500), (1 << 15, 500)]
    ml = robot.skill("ML")  # ML does not drive the lamp: it rests (a latched LED goes dark)
    (b,) = ml.program.actions([300], [100, -200], robot.command_targets(ml), 3)
    assert [(c.value, c.tau_ms) for c in b] == [(100, 300), (-200, 300), (0, 0)]
