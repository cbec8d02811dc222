"""Robot and experiment configs: TOML to frozen dataclasses; every bad input is a ConfigError
that names the key and the offending value."""

from __future__ import annotations

import copy
import dataclasses
import math
import tomllib
from importlib import resources
from typing import Any, Callable

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tinydsm.model.params import LEARNER_KINDS, RobotConfig
from tinydsm.config.experiment import load_experiment, parse_experiment
from tinydsm.config.robot import load_robot, parse_robot
from tinydsm.model.errors import ConfigError, shown
from tinydsm.model.fixed import Q16_ONE, q16_from_float

BUILTIN = tomllib.loads(resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text())
SKILL = {s["name"]: i for i, s in enumerate(BUILTIN["skills"])}  # AML 0, AMA 1, ML 2, MA 3, MS 4


def doc(mutate: Callable[[dict], Any]) -> dict:
    d = copy.deepcopy(BUILTIN)
    mutate(d)
    return d


def skill(d: dict, name: str) -> dict:
    return d["skills"][SKILL[name]]


def refused(mutate: Callable[[dict], Any]) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        parse_robot(doc(mutate))
    return info.value


def assert_names(err: ConfigError, key: str, value: Any) -> None:
    assert (err.key, err.value) == (key, value)
    assert key in str(err) and shown(value) in str(err)  # the one line the CLI prints


# --- the built-in millirobot ------------------------------------------------------------------


def test_builtin_config_is_the_papers_millirobot():
    robot = load_robot()
    assert robot.name == "millirobot"
    assert robot.sas_sensors == ("pose",) and robot.sas_actuators == ("m1", "m2")
    assert [s.name for s in robot.skills] == ["AML", "AMA", "ML", "MA", "MS"]
    assert all(s.f_threshold == q16_from_float(0.95) for s in robot.skills)
    ms = robot.skill("MS")
    assert (ms.steps, ms.repeat, ms.range_mm, ms.learner) == (("ML", "MA"), 4, 150 * Q16_ONE, "none")
    assert robot.skill("ML").distance == 50 * Q16_ONE and robot.skill("MA").angle == 90 * Q16_ONE
    assert robot.skill("AML").psi_range == 10 * Q16_ONE and robot.skill("AMA").xy_range == 10 * Q16_ONE
    assert robot.skill("ML").base == "AML" and robot.skill("MA").base == "AMA"
    assert {s.learner for s in robot.skills if s.kind != "sequence"} == {"sa"}


def test_configs_are_frozen():
    robot = load_robot()
    with pytest.raises(dataclasses.FrozenInstanceError):
        robot.name = "other"  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        robot.im.beta = 0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        robot.skills[0].tau_ms = 1  # type: ignore[misc]


def test_robot_without_motors_is_a_valid_config():
    robot = parse_robot(doc(lambda d: d["sas"].update(actuators=[])))
    assert isinstance(robot, RobotConfig) and robot.sas_actuators == ()


@pytest.mark.parametrize("kind", LEARNER_KINDS)
def test_with_learner_changes_every_learnable_skill(kind):
    robot = load_robot().with_learner(kind)
    assert robot.learner.kind == kind
    assert {s.learner for s in robot.skills} == {kind, "none"}


def test_with_unknown_learner_is_refused():
    with pytest.raises(ConfigError) as info:
        load_robot().with_learner("dqn")
    assert_names(info.value, "learner", "dqn")


# --- the knowledge graph ----------------------------------------------------------------------


def test_kg_cycle_is_refused():
    err = refused(lambda d: skill(d, "AML").update(requires=["MS"]))  # AML -> MS -> ML -> AML
    assert_names(err, "skills[2].requires", "AML")
    assert "cycle" in err.problem


def test_skill_requiring_itself_is_refused():
    assert_names(refused(lambda d: skill(d, "AMA").update(requires=["AMA"])), "skills[1].requires", "AMA")


@pytest.mark.parametrize("field, value", [("requires", "FLY"), ("sensors", "lidar"), ("actuators", "m9")])
def test_edge_to_an_unknown_entity_is_refused(field, value):
    err = refused(lambda d: skill(d, "ML")[field].append(value))
    assert_names(err, f"skills[2].{field}", value)


def test_body_part_that_is_not_a_kg_entity_is_refused():
    assert_names(refused(lambda d: d["sas"]["actuators"].append("m3")), "sas.actuators", "m3")


def test_skill_without_the_pose_sensor_its_kind_reads_is_refused():
    assert_names(refused(lambda d: skill(d, "AML").update(sensors=[])), "skills[0].sensors", [])


def test_skill_listing_only_a_sensor_of_the_wrong_type_is_refused():
    def imu_only(d: dict) -> None:
        d["kg"]["sensors"]["imu"] = "imu"
        skill(d, "MA")["sensors"] = ["imu"]

    assert_names(refused(imu_only), "skills[3].sensors", ["imu"])


def _light(d: dict) -> None:
    d["kg"]["sensors"]["light"] = "brightness"
    d["kg"]["actuators"]["lamp"] = "led"
    d["sas"]["sensors"].append("light")
    d["sas"]["actuators"].append("lamp")


def test_a_kind_whose_first_sensor_is_not_the_pose_it_observes_is_refused():
    # the skill observes its first sensor: a motion fitness over a brightness reading crashed the run
    def light_first(d: dict) -> None:
        _light(d)
        skill(d, "AML")["sensors"] = ["light", "pose"]

    assert_names(refused(light_first), "skills[0].sensors", ["light", "pose"])
    assert "observes its first sensor" in str(refused(light_first))
    parse_robot(doc(lambda d: (_light(d), skill(d, "AML").update(sensors=["pose", "light"]))))


def test_a_kind_whose_first_two_actuators_are_not_its_motors_is_refused():
    # the template commands its first two actuators: f1 went to the LED as a duty, m2 rested
    def lamp_first(d: dict) -> None:
        _light(d)
        skill(d, "AML")["actuators"] = ["lamp", "m1", "m2"]

    assert_names(refused(lamp_first), "skills[0].actuators", ["lamp", "m1", "m2"])
    parse_robot(doc(lambda d: (_light(d), skill(d, "AML").update(actuators=["m1", "m2", "lamp"]))))


def test_move_skill_on_the_wrong_atomic_base_is_refused():
    assert_names(refused(lambda d: skill(d, "ML").update(requires=["AMA"])), "skills[2].requires", "AMA")


def test_sequence_step_that_is_not_a_prerequisite_is_refused():
    err = refused(lambda d: skill(d, "MS").update(requires=["ML"]))  # MA is a step but no longer required
    assert_names(err, "skills[4].steps", "MA")


def test_duplicate_entity_names_are_refused():
    err = refused(lambda d: d["kg"]["sensors"].update(AML="pose"))
    assert (err.key, err.value) == ("kg.sensors", "AML")


# --- ranges and thresholds --------------------------------------------------------------------


@pytest.mark.parametrize("name, key, value", [
    ("AML", "psi_range_deg", 0), ("AML", "psi_range_deg", -1.5), ("AML", "min_distance_mm", 0.0),
    ("AMA", "xy_range_mm", -10), ("AMA", "min_angle_deg", 0), ("ML", "distance_mm", -5),
    ("MA", "angle_deg", 0), ("MS", "range_mm", 0.0), ("AML", "tau_ms", 0), ("MS", "repeat", 0),
])
def test_non_positive_range_is_refused(name, key, value):
    err = refused(lambda d: skill(d, name).update({key: value}))
    assert_names(err, f"skills[{SKILL[name]}].{key}", value)


@pytest.mark.parametrize("value", [0, 0.0, 1.5, -0.2, 2])
def test_f_threshold_outside_0_1_is_refused(value):
    assert_names(refused(lambda d: d["im"].update(f_threshold=value)), "im.f_threshold", value)
    assert_names(refused(lambda d: skill(d, "MA").update(f_threshold=value)), "skills[3].f_threshold", value)


def test_f_threshold_of_one_is_allowed():
    robot = parse_robot(doc(lambda d: skill(d, "MA").update(f_threshold=1)))
    assert robot.skill("MA").f_threshold == Q16_ONE


def test_f_threshold_that_rounds_to_zero_is_refused_at_its_own_key():
    # 1e-6 is in (0, 1] but is 0 in Q16.16: the error must name im.f_threshold = 1e-06, the user's
    # key and value, not a skill's inherited threshold the user never wrote.
    with pytest.raises(ConfigError) as info:
        parse_robot(doc(lambda d: d["im"].update(f_threshold=1e-6)))
    assert_names(info.value, "im.f_threshold", 1e-6)


def test_skill_f_threshold_is_never_zero_after_conversion():
    # A threshold of 0 in Q16.16 would make every fitness "learned": refuse it, or keep it positive.
    try:
        robot = parse_robot(doc(lambda d: skill(d, "MA").update(f_threshold=1e-6)))
    except ConfigError as err:
        assert_names(err, "skills[3].f_threshold", 1e-6)
    else:
        assert 0 < robot.skill("MA").f_threshold <= Q16_ONE


def test_non_finite_number_is_refused():
    assert_names(refused(lambda d: d["im"].update(beta=math.inf)), "im.beta", math.inf)


@pytest.mark.parametrize("key, value", [("beta", 1.5), ("gamma", -0.1), ("N_limit", 0), ("N_init", 20000)])
def test_im_parameter_out_of_range_is_refused(key, value):
    assert_names(refused(lambda d: d["im"].update({key: value})), f"im.{key}", value)


def test_tau_range_must_not_be_empty():
    err = refused(lambda d: skill(d, "ML").update(tau_min_ms=800, tau_max_ms=800))
    assert_names(err, "skills[2].tau_max_ms", 800)


# --- learners, kinds, types, unknown keys -----------------------------------------------------


def test_unknown_skill_learner_is_refused():
    assert_names(refused(lambda d: skill(d, "ML").update(learner="dqn")), "skills[2].learner", "dqn")


def test_unknown_default_learner_is_refused():
    assert_names(refused(lambda d: d["learner"].update(kind="dqn")), "learner.kind", "dqn")


def test_learner_on_the_sequence_skill_is_refused():
    assert_names(refused(lambda d: skill(d, "MS").update(learner="sa")), "skills[4].learner", "sa")


def test_unknown_skill_kind_is_refused():
    assert_names(refused(lambda d: skill(d, "AML").update(kind="fly")), "skills[0].kind", "fly")


def test_unknown_progress_post_is_refused():
    assert_names(refused(lambda d: d["im"].update(progress_post="half")), "im.progress_post", "half")


def test_a_progress_floor_beyond_its_range_is_refused():
    assert_names(refused(lambda d: d["im"].update(progress_min=1e6)), "im.progress_min", 1e6)


@pytest.mark.parametrize("where, key", [
    (lambda d: d, "colour"), (lambda d: d["im"], "im.colour"), (lambda d: d["sas"], "sas.colour"),
    (lambda d: d["kg"], "kg.colour"), (lambda d: d["skills"][0], "skills[0].colour"),
    (lambda d: d["learner"], "learner.colour"),
])
def test_unknown_key_is_refused(where, key):
    assert_names(refused(lambda d: where(d).update(colour="red")), key, "red")


def test_key_of_another_skill_kind_is_refused():
    assert_names(refused(lambda d: skill(d, "AML").update(distance_mm=50.0)), "skills[0].distance_mm", 50.0)


@pytest.mark.parametrize("mutate, key, value", [
    (lambda d: d["im"].update(beta="0.1"), "im.beta", "0.1"),
    (lambda d: d["im"].update(beta=True), "im.beta", True),
    (lambda d: d["sas"].update(sensors="pose"), "sas.sensors", "pose"),
    (lambda d: d["skills"].__setitem__(1, 5), "skills[1]", 5),
    (lambda d: d["kg"]["sensors"].update(pose=3), "kg.sensors.pose", 3),
    (lambda d: skill(d, "ML").update(requires=[""]), "skills[2].requires[0]", ""),
    (lambda d: skill(d, "ML").update(name="move linear"), "skills[2].name", "move linear"),
])
def test_value_of_the_wrong_type_is_refused(mutate, key, value):
    assert_names(refused(mutate), key, value)


# --- every numeric key: any float is a config or a ConfigError, never another exception --------

NUMERIC_KEYS = (
    [("im", k) for k in ("N_init", "N_limit", "beta", "gamma", "p_scale", "p_offset", "p_post", "f_threshold")]
    + [("skills", (n, k)) for n, k in (("AML", "tau_ms"), ("AML", "min_distance_mm"), ("AML", "psi_range_deg"),
                                        ("AMA", "min_angle_deg"), ("AMA", "xy_range_mm"), ("ML", "distance_mm"),
                                        ("ML", "tau_min_ms"), ("ML", "tau_max_ms"), ("MA", "angle_deg"),
                                        ("MS", "repeat"), ("MS", "range_mm"), ("MA", "f_threshold"))]
    + [("learner.sa", k) for k in ("T_start", "T_end", "T_step", "energy_scale", "step_gain", "step_min")]
    + [("learner.q", k) for k in ("alpha", "eps_start", "eps_end", "eps_decay", "step_gain", "step_min")]
)


def set_key(d: dict, where: str, key: Any, value: float) -> str:
    """Set one numeric key; returns its table's key path."""
    if where == "skills":
        name, k = key
        skill(d, name)[k] = value
        return f"skills[{SKILL[name]}]"
    table = d
    for part in where.split("."):
        table = table.setdefault(part, {})
    table[key] = value
    return where


@given(st.sampled_from(NUMERIC_KEYS), st.floats(allow_nan=False) | st.sampled_from([1e304, -1e304, 1e-300]))
def test_any_number_gives_a_config_or_a_config_error_in_its_table(where_key, value):
    where, key = where_key
    d = copy.deepcopy(BUILTIN)
    table = set_key(d, where, key, value)
    try:
        parse_robot(d)
    except ConfigError as err:
        assert err.key.startswith(table + "."), (err.key, table)


# --- files ------------------------------------------------------------------------------------


def test_malformed_toml_file_is_refused(tmp_path):
    path = tmp_path / "robot.toml"
    path.write_text('name = "x"\n[sas\nsensors = 1\n')
    with pytest.raises(ConfigError) as info:
        load_robot(path)
    assert (info.value.key, info.value.value) == ("--config", str(path))
    assert "malformed TOML" in info.value.problem


def test_missing_file_is_refused(tmp_path):
    with pytest.raises(ConfigError) as info:
        load_robot(tmp_path / "nope.toml")
    assert (info.value.key, info.value.value) == ("--config", str(tmp_path / "nope.toml"))


def test_builtin_file_round_trips_through_load_robot(tmp_path):
    path = tmp_path / "robot.toml"
    path.write_text(resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text())
    assert load_robot(path) == load_robot()


# --- experiments ------------------------------------------------------------------------------


def test_default_experiment_is_15_minutes():
    e = load_experiment()
    assert (e.minutes, e.duration_ms, e.events) == (15.0, 900_000, ())


def test_the_health_scope_comes_from_the_file_unless_the_command_line_gives_one():
    assert load_experiment().health == "kg"
    assert parse_experiment({"health": "pool"}).health == "pool"
    assert parse_experiment({"health": "pool"}, health="kg").health == "kg"
    with pytest.raises(ConfigError) as info:
        parse_experiment({}, health="everything")
    assert_names(info.value, "health", "everything")


def test_experiment_events_are_sorted_and_converted():
    e = parse_experiment({"minutes": 20, "events": [
        {"kind": "payload", "at_min": 10, "grams": 100},
        {"kind": "payload", "at_min": 6.5, "grams": 380},
    ]})
    assert [(ev.at_ms, ev.grams) for ev in e.events] == [(390_000, 380.0), (600_000, 100.0)]


@pytest.mark.parametrize("events, key, value", [
    ([{"kind": "payload", "at_min": 1, "grams": 3000}], "events[0].grams", 3000.0),
    ([{"kind": "payload", "at_min": 1, "grams": 2000}, {"kind": "payload", "at_min": 2, "grams": 1000}],
     "events[1].grams", 1000.0),  # each one movable, together not
])
def test_a_payload_the_motors_cannot_move_is_refused_for_the_robots_world(events, key, value):
    from tinydsm.config.world import WorldParams

    assert parse_experiment({"events": events}).events  # without a robot: only the 10 kg bound
    with pytest.raises(ConfigError) as info:
        parse_experiment({"events": events}, world=WorldParams())
    assert_names(info.value, key, value)
    assert "no command could move the robot" in str(info.value)
    light = WorldParams(rolling_resistance=0.004)  # a smoother floor carries it
    assert parse_experiment({"events": events}, world=light).events


@pytest.mark.parametrize("data, key, value", [
    ({"minutes": 0}, "minutes", 0),
    ({"minutes": -1.0}, "minutes", -1.0),
    ({"seed": -1}, "seed", -1),
    ({"seed": 1 << 64}, "seed", 1 << 64),
    ({"events": [{"kind": "wind", "at_min": 1}]}, "events[0].kind", "wind"),
    ({"minutes": 5, "events": [{"kind": "payload", "at_min": 5, "grams": 10}]}, "events[0].at_min", 5),
    ({"events": [{"kind": "payload", "at_min": 1, "grams": 0}]}, "events[0].grams", 0),
    ({"events": [{"kind": "payload", "at_min": 1, "grams": 5, "colour": "red"}]}, "events[0].colour", "red"),
    ({"events": [{"kind": "payload", "at_min": 1, "grams": 6000}, {"kind": "payload", "at_min": 2, "grams": 5000}]},
     "events[1].grams", 5000.0),  # each within 10 kg, together over it
    ({"speed": 2}, "speed", 2),
    ({"health": "all"}, "health", "all"),
    ({"health": 1}, "health", 1),
])
def test_bad_experiment_is_refused(data, key, value):
    with pytest.raises(ConfigError) as info:
        parse_experiment(data)
    assert_names(info.value, key, value)


@pytest.mark.parametrize("mutate, key, words", [
    (lambda d: d.update(name=5), "name", "must be a string"),
    (lambda d: d.update(memory=[{"policy": "compact"}]), "memory", "must be a table"),
    (lambda d: skill(d, "ML").update(requires="AML"), "skills[2].requires", "must be an array"),
    (lambda d: skill(d, "MS").update(monitor_steps=1), "skills[4].monitor_steps", "must be true or false"),
    (lambda d: d.setdefault("im", {}).update(beta="x"), "im.beta", "must be a number"),
])
def test_a_value_of_the_wrong_type_is_named_by_its_toml_type(mutate, key, words):
    err = refused(mutate)
    assert err.key == key and str(err).endswith(words), str(err)


@pytest.mark.parametrize("edit, says", [
    # a misspelt required key is named beside the key it stands for
    (lambda d: d["sas"].update(actuator=d["sas"].pop("actuators")),
     "sas.actuators: is required (it may be empty) (is 'actuator' a typo of it?)"),
    (lambda d: d["skills"][0].update(knd=d["skills"][0].pop("kind")), "skills[0].kind: is required: one of atomic_linear, atomic_angular, move_linear, move_angular, sequence, or the "
     "skill written out in the skill language (a fitness table) (is 'knd' a typo of it?)"),
    # an unknown key is told the known one it most likely misspells, in a Table and in a dataclass table
    (lambda d: d["memory"].update(polcy=d["memory"].pop("policy")),
     "memory.polcy = 'compact': is not a known key (did you mean 'policy'?)"),
    (lambda d: d["learner"].update(knd=d["learner"].pop("kind")),
     "learner.knd = 'sa': is not a known key (did you mean 'kind'?)"),
    (lambda d: d["learner"].update(knd="sa"), "learner.knd = 'sa': is not a known key"),  # kind is given: no guess
    # nothing close: no guess
    (lambda d: d["memory"].update(colour="red"), "memory.colour = 'red': is not a known key"),
])
def test_a_misspelt_key_is_named_with_the_key_it_likely_means(edit, says):
    data = copy.deepcopy(BUILTIN)
    edit(data)
    with pytest.raises(ConfigError) as e:
        parse_robot(data)
    assert str(e.value) == says


def test_a_boolean_is_shown_as_the_file_spells_it():
    data = copy.deepcopy(BUILTIN)
    data.setdefault("im", {})["beta"] = True
    with pytest.raises(ConfigError) as e:
        parse_robot(data)
    assert str(e.value) == "im.beta = true: must be a number"
