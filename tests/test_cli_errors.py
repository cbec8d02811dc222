"""User errors at the command line: exit 2, one line on stderr naming key and value,
no traceback, and nothing written."""

from __future__ import annotations

import copy
import json
import os
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any, Callable

import pytest

from tinydsm.cli import main

BUILTIN_TEXT = resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text()
BUILTIN = tomllib.loads(BUILTIN_TEXT)
SKILL = {s["name"]: i for i, s in enumerate(BUILTIN["skills"])}


def to_toml(d: dict) -> str:
    """A small TOML writer for the robot document's shape (tables, arrays of tables, scalars)."""

    def scalar(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):  # JSON's escapes are TOML basic-string escapes (control characters too)
            return json.dumps(v, ensure_ascii=False)
        if isinstance(v, list):
            return "[" + ", ".join(scalar(x) for x in v) + "]"
        return repr(v)

    lines: list[str] = []

    def table(t: dict, path: str) -> None:
        for k, v in t.items():
            if not isinstance(v, dict) and not (isinstance(v, list) and v and isinstance(v[0], dict)):
                lines.append(f"{k} = {scalar(v)}")
        for k, v in t.items():
            sub = f"{path}.{k}" if path else k
            if isinstance(v, dict):
                lines.append(f"\n[{sub}]")
                table(v, sub)
            elif isinstance(v, list) and v and isinstance(v[0], dict):
                for item in v:
                    lines.append(f"\n[[{sub}]]")
                    table(item, sub)

    table(d, "")
    return "\n".join(lines) + "\n"


def test_toml_writer_round_trips_the_builtin_config():
    assert tomllib.loads(to_toml(BUILTIN)) == BUILTIN


def write_config(tmp_path: Path, mutate: Callable[[dict], Any]) -> Path:
    d = copy.deepcopy(BUILTIN)
    mutate(d)
    path = tmp_path / "robot.toml"
    path.write_text(to_toml(d))
    return path


def skill(d: dict, name: str) -> dict:
    return d["skills"][SKILL[name]]


def run_cli(tmp_path: Path, config: Path, *extra: str) -> int:
    return main(["run", "--config", str(config), "--out", str(tmp_path / "o"), *extra])


def assert_one_line_error(capsys, tmp_path: Path, rc: int, *must_name: str) -> str:
    out, err = capsys.readouterr()
    assert rc == 2
    assert "Traceback" not in err
    assert err.endswith("\n") and len(err.splitlines()) == 1, err
    for s in must_name:
        assert s in err, (s, err)
    assert out == ""
    assert not (tmp_path / "o").exists()
    return err


BAD_CONFIGS = {
    "kg cycle": (lambda d: skill(d, "AML").update(requires=["MS"]), ("skills[2].requires", "'AML'", "cycle")),
    "edge to unknown skill": (lambda d: skill(d, "ML").update(requires=["FLY"]), ("skills[2].requires", "'FLY'")),
    "edge to unknown sensor": (lambda d: skill(d, "MA")["sensors"].append("lidar"),
                               ("skills[3].sensors", "'lidar'")),
    "missing sensor": (lambda d: skill(d, "AML").update(sensors=[]), ("skills[0].sensors", "[]")),
    "zero psi range": (lambda d: skill(d, "AML").update(psi_range_deg=0), ("skills[0].psi_range_deg", "0")),
    "negative distance": (lambda d: skill(d, "ML").update(distance_mm=-5), ("skills[2].distance_mm", "-5")),
    "f_threshold 0": (lambda d: d["im"].update(f_threshold=0), ("im.f_threshold", "0")),
    "f_threshold 1.5": (lambda d: d["im"].update(f_threshold=1.5), ("im.f_threshold", "1.5")),
    "skill f_threshold 1.5": (lambda d: skill(d, "MS").update(f_threshold=1.5), ("skills[4].f_threshold", "1.5")),
    "unknown skill learner": (lambda d: skill(d, "ML").update(learner="dqn"), ("skills[2].learner", "'dqn'")),
    "unknown learner kind": (lambda d: d["learner"].update(kind="dqn"), ("learner.kind", "'dqn'")),
    "unknown top key": (lambda d: d.update(colour="red"), ("colour", "'red'")),
    "unknown im key": (lambda d: d["im"].update(N_max=3.0), ("im.N_max", "3.0")),
    "unknown skill key": (lambda d: skill(d, "MA").update(speed=2), ("skills[3].speed", "2")),
    "wrong type": (lambda d: d["im"].update(beta="high"), ("im.beta", "'high'")),
    "bad world value": (lambda d: d.setdefault("world", {}).update(mass_g=-5.0), ("world.mass_g", "-5.0")),
    "bad memory policy": (lambda d: d["memory"].update(policy="heap"), ("memory.policy", "'heap'")),
}


@pytest.mark.parametrize("case", BAD_CONFIGS)
def test_bad_config_is_one_line_exit_2_and_writes_nothing(case, tmp_path, capsys):
    mutate, names = BAD_CONFIGS[case]
    rc = run_cli(tmp_path, write_config(tmp_path, mutate))
    assert_one_line_error(capsys, tmp_path, rc, *names)


def test_malformed_toml_is_one_line_exit_2(tmp_path, capsys):
    path = tmp_path / "robot.toml"
    path.write_text(BUILTIN_TEXT.replace("[sas]", "[sas", 1))
    rc = run_cli(tmp_path, path)
    err = assert_one_line_error(capsys, tmp_path, rc, "--config", str(path))
    assert "malformed TOML" in err


def test_missing_config_file_is_one_line_exit_2(tmp_path, capsys):
    path = tmp_path / "nope.toml"
    rc = run_cli(tmp_path, path)
    assert_one_line_error(capsys, tmp_path, rc, "--config", str(path))


def test_bad_experiment_file_is_one_line_exit_2(tmp_path, capsys):
    exp = tmp_path / "exp.toml"
    exp.write_text('minutes = 5\n[[events]]\nkind = "wind"\nat_min = 1\n')
    rc = main(["run", "--experiment", str(exp), "--out", str(tmp_path / "o")])
    assert_one_line_error(capsys, tmp_path, rc, "events[0].kind", "'wind'")


@pytest.mark.parametrize("args, names", [
    (["--minutes", "0"], ("--minutes", "0")),
    (["--minutes", "-2"], ("--minutes", "-2")),
    (["--learner", "dqn"], ("--learner", "'dqn'")),
])
def test_bad_argument_value_is_one_line_exit_2(args, names, tmp_path, capsys):
    rc = main(["run", *args, "--out", str(tmp_path / "o")])
    assert_one_line_error(capsys, tmp_path, rc, *names)


def test_huge_number_in_config_never_escapes_as_a_traceback(tmp_path, capsys):
    # energy_scale only has a lower bound; 1e305 * 2^16 overflows a double. Saturating
    # (q16_from_float's contract) or refusing are both fine; an OverflowError is not.
    config = write_config(tmp_path, lambda d: d["learner"].update(sa={"energy_scale": 1e305}))
    rc = run_cli(tmp_path, config, "--minutes", "0.02")
    _, err = capsys.readouterr()
    assert rc in (0, 2) and "Traceback" not in err


def test_robot_without_motors_has_no_masterable_skills_and_exits_0(tmp_path, capsys):
    rc = run_cli(tmp_path, write_config(tmp_path, lambda d: d["sas"].update(actuators=[])))
    out, err = capsys.readouterr()
    assert rc == 0
    assert "no masterable skills" in out
    assert "Traceback" not in err


# --- regression tests: each case that once crashed, hung or was wrongly accepted ----------------


def one_line(capsys, rc: int, *must_name: str, status: int = 2) -> str:
    """``rc`` is ``status`` and stderr is one line naming every ``must_name``, with no traceback."""
    out, err = capsys.readouterr()
    assert rc == status, (rc, err)
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    for s in must_name:
        assert s in err, (s, err)
    return err


EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.parametrize("command", ["learners", "sweep", "adapt", "square"])
def test_robot_without_motors_is_refused_up_front_by_the_experiment_commands(command, tmp_path, capsys):
    rc = main([command, "--config", str(EXAMPLES / "no-motors.toml"), "--out", str(tmp_path / "o")])
    one_line(capsys, rc, "--config", "no_motors has no masterable skills")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("data", [b'name = "x\xff"\n', 'name = "x"\n'.encode("utf-16"), bytes(range(256)) * 4],
                         ids=["invalid byte", "utf-16", "binary junk"])
def test_config_that_is_not_utf8_is_one_line_exit_2(data, tmp_path, capsys):
    path = tmp_path / "robot.toml"
    path.write_bytes(data)
    rc = run_cli(tmp_path, path)
    one_line(capsys, rc, "--config", "is not UTF-8")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("table, key", [("memory", "alignment"), ("memory", "sram_bytes"),
                                        ("memory", "buddy_min_block"), ("world", "mass_g"),
                                        ("im", "N_init"), ("learner", "sa")])
def test_integer_too_big_for_the_machine_is_refused_naming_the_key(table, key, tmp_path, capsys):
    def mutate(d):
        if key == "sa":
            d["learner"]["sa"] = {"energy_scale": 2**70}
        else:
            d.setdefault(table, {})[key] = 2**70
    rc = run_cli(tmp_path, write_config(tmp_path, mutate))
    want = "learner.sa.energy_scale" if key == "sa" else f"{table}.{key}"
    assert_one_line_error(capsys, tmp_path, rc, want, str(2**70))


def test_sram_bytes_beyond_uint32_is_refused_by_budget_before_any_capacity_count(tmp_path, capsys):
    config = write_config(tmp_path, lambda d: d["memory"].update(sram_bytes=2**70))
    rc = main(["budget", "--config", str(config)])
    one_line(capsys, rc, "memory.sram_bytes", "at most 4294967295")


@pytest.mark.parametrize("key, value", [("arena_width_mm", 70000), ("camera_sigma_mm", 50000),
                                        ("physics_step_ms", 1e-9), ("overhead_ms", 0)])
def test_world_value_that_overflowed_the_pose_packet_or_hung_is_refused(key, value, tmp_path, capsys):
    rc = run_cli(tmp_path, write_config(tmp_path, lambda d: d.setdefault("world", {}).update({key: value})))
    assert_one_line_error(capsys, tmp_path, rc, f"world.{key}", "must be in")


@pytest.mark.parametrize("out", ["", "/proc/tinydsm-out", "file/below", "file"])
def test_out_that_cannot_be_a_folder_is_refused_and_nothing_is_written(out, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "file").write_text("x")
    rc = main(["run", "--minutes", "0.05", "--out", out])
    one_line(capsys, rc, "--out")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder")
def test_out_in_a_read_only_folder_is_refused(tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir(mode=0o555)
    rc = main(["run", "--minutes", "0.05", "--out", str(ro / "o")])
    one_line(capsys, rc, "--out", "cannot write")


@pytest.mark.parametrize("argv, names", [
    (["square", "--seed", "-1"], ("--seed = -1", "2**64")),
    (["adapt", "--grams", "inf"], ("--grams = inf", "must be finite")),
    (["adapt", "--grams", "1e30"], ("--grams = 1e+30", "must be in (0, 10000]")),
    (["run", "--minutes", "1e30"], ("--minutes = 1e+30", "1440")),
    (["run", "--minutes", "inf"], ("--minutes = inf", "must be finite")),
    (["run", "--minutes", "nan"], ("--minutes = nan", "must be finite")),
    (["sweep", "--seeds", "1000000"], ("--seeds = 1000000", "at most")),
])
def test_argument_out_of_its_documented_range_is_one_line(argv, names, tmp_path, capsys):
    rc = main([*argv, "--out", str(tmp_path / "o")])
    one_line(capsys, rc, *names)
    assert not (tmp_path / "o").exists()


def test_experiment_of_a_billion_minutes_is_refused(tmp_path, capsys):
    exp = tmp_path / "exp.toml"
    exp.write_text("minutes = 1e30\n")
    rc = main(["run", "--experiment", str(exp), "--out", str(tmp_path / "o")])
    assert_one_line_error(capsys, tmp_path, rc, "minutes = 1e+30", "1440")


@pytest.mark.parametrize("text", ["", "# only a comment\n\n# and another\n",
                                  BUILTIN_TEXT[:BUILTIN_TEXT.index("\n[[skills]]")]],
                         ids=["empty", "comments only", "truncated before its skills"])
def test_config_without_a_robot_is_refused(text, tmp_path, capsys):
    path = tmp_path / "robot.toml"
    path.write_text(text)
    rc = run_cli(tmp_path, path)
    err = assert_one_line_error(capsys, tmp_path, rc)
    assert ("--config" in err and "holds no robot" in err) or "skills: is required" in err, err


@pytest.mark.parametrize("key", ["name", "sas", "kg", "skills"])
def test_each_required_top_level_key_is_named_when_missing(key, tmp_path, capsys):
    rc = run_cli(tmp_path, write_config(tmp_path, lambda d: d.pop(key)))
    err = assert_one_line_error(capsys, tmp_path, rc, f"error: {key}: is required")
    assert "None" not in err


@pytest.mark.parametrize("where, name", [
    ("sas.sensors", "po\u202ese"), ("sas.actuators", "m\x001"), ("sas.sensors", "x" * 10_000),
    ("skills[2].requires", "A\u200bML"), ("skills[4].steps", "ML\n"),
])
def test_name_that_is_no_c_identifier_never_reaches_the_generator(where, name, tmp_path, capsys):
    def mutate(d):
        table, _, key = where.rpartition(".")
        target = skill(d, ["AML", "AMA", "ML", "MA", "MS"][int(table[7])]) if table.startswith("skills") else d[table]
        target[key] = [name] + list(target[key])[1:]
    rc = run_cli(tmp_path, write_config(tmp_path, mutate))
    err = assert_one_line_error(capsys, tmp_path, rc, where)
    assert len(err) < 300  # a 10,000-character name is cut


@pytest.mark.parametrize("mutate, names, absent", [
    (lambda d: d["learner"].update(sa={"T_end": 5.0}), ("learner.sa.T_end = 5.0", "at most T_start"), "T_start ="),
    (lambda d: d["learner"].update(q={"eps_end": 0.5, "eps_start": 0.1}), ("learner.q.eps_start",), "None"),
    (lambda d: d.setdefault("world", {}).update(mass_g=5.0), ("world.mass_g = 5.0", "physics step"),
     "physics_step_ms ="),
    (lambda d: skill(d, "AML").pop("kind"), ("skills[0].kind: is required",), "None"),
    (lambda d: d.update(name="x" * 500), ("name = 'xxxxxxxx",), "x" * 100),
    (lambda d: skill(d, "MS").update(range_mm=[1.5] * 200), ("skills[4].range_mm = [1.5, 1.5",), "1.5, " * 30),
])
def test_message_blames_the_key_the_user_set_and_stays_short(mutate, names, absent, tmp_path, capsys):
    rc = run_cli(tmp_path, write_config(tmp_path, mutate))
    err = assert_one_line_error(capsys, tmp_path, rc, *names)
    assert absent not in err, err


def test_empty_experiment_path_is_refused_not_ignored(tmp_path, capsys):
    rc = main(["run", "--experiment", "", "--out", str(tmp_path / "o")])
    assert_one_line_error(capsys, tmp_path, rc, "--experiment = ''")


@pytest.mark.parametrize("mutate, key", [
    (lambda d: d["kg"]["sensors"].update(pose="po se"), "kg.sensors.pose"),  # a type reaches the generator too
    (lambda d: d["sas"].update(sensors=["pose", "lidar"]), "sas.sensors"),  # an unknown reference
    (lambda d: skill(d, "MS").update(steps=["ML", "FLY"]), "skills[4].steps"),
])
def test_every_name_that_reaches_the_generator_is_checked(mutate, key, tmp_path, capsys):
    rc = run_cli(tmp_path, write_config(tmp_path, mutate))
    assert_one_line_error(capsys, tmp_path, rc, key)


def test_sequence_that_could_carry_the_robot_beyond_the_pose_packet_is_refused(tmp_path, capsys):
    def mutate(d):
        skill(d, "MS").update(repeat=64)
        skill(d, "ML").update(distance_mm=1000.0)
    rc = run_cli(tmp_path, write_config(tmp_path, mutate))
    assert_one_line_error(capsys, tmp_path, rc, "skills[4].repeat = 64", "pose packet")
