"""User errors at the command line: exit 2, one line on stderr naming key and value,
no traceback, and nothing written."""

from __future__ import annotations

import copy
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
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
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
