"""User errors at the command line: exit 2, one line on stderr naming key and value,
no traceback, and nothing written."""

from __future__ import annotations

import copy
import dataclasses
import json
import os
import tomllib
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Callable

import pytest

from tinydsm.cli import main
from tinydsm.cli.commands.stops import Terminated
from tinydsm.config.tables import toml_value

BUILTIN_TEXT = resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text()
BUILTIN = tomllib.loads(BUILTIN_TEXT)
SKILL = {s["name"]: i for i, s in enumerate(BUILTIN["skills"])}


def to_toml(d: dict) -> str:
    """A small TOML writer for the robot document's shape (tables, arrays of tables, and the
    values tinydsm's own writer writes inline)."""
    lines: list[str] = []

    def table(t: dict, path: str) -> None:
        for k, v in t.items():
            if not isinstance(v, dict) and not (isinstance(v, list) and v and isinstance(v[0], dict)):
                lines.append(f"{k} = {toml_value(v)}")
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


@pytest.mark.parametrize("command", ["learners", "sweep", "adapt", "square", "envelope"])
def test_robot_without_motors_is_refused_up_front_by_the_experiment_commands(command, tmp_path, capsys):
    rc = main([command, "--config", str(EXAMPLES / "no-motors.toml"), "--out", str(tmp_path / "o")])
    one_line(capsys, rc, "--config", "no_motors has no masterable skills")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("command, why", [("adapt", "a payload changes nothing it does"),
                                          ("envelope", "the envelope's settings (the motors, the camera")])
def test_commands_of_the_motion_world_refuse_a_robot_it_cannot_touch(command, why, tmp_path, capsys):
    """The LED robot develops only lighting skills: a payload, or the envelope's motor, camera,
    mass and push settings, change nothing it does; what adapt would report as the load's effect
    is the light's noise, and every envelope row would be the same."""
    rc = main([command, "--config", str(EXAMPLES / "led-robot.toml"), "--out", str(tmp_path / "o")])
    one_line(capsys, rc, "--config", f"led_robot develops no skill that drives a motor: {why}")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("data", [b'name = "x\xff"\n', 'name = "x"\n'.encode("utf-16"), bytes(range(256)) * 4],
                         ids=["invalid byte", "utf-16", "binary junk"])
def test_config_that_is_not_utf8_is_one_line_exit_2(data, tmp_path, capsys):
    path = tmp_path / "robot.toml"
    path.write_bytes(data)
    rc = run_cli(tmp_path, path)
    one_line(capsys, rc, "--config", "is not UTF-8")
    assert not (tmp_path / "o").exists()


def test_config_saved_with_a_byte_order_mark_is_told_so_in_one_line(tmp_path, capsys):
    path = tmp_path / "robot.toml"
    path.write_bytes(b"\xef\xbb\xbf" + resources.files("tinydsm").joinpath("configs/millirobot.toml").read_bytes())
    rc = run_cli(tmp_path, path)
    one_line(capsys, rc, "--config", "starts with a byte-order mark (U+FEFF)", "UTF-8 without one")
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


def test_out_in_a_read_only_folder_is_refused():
    """As the unprivileged user (tests/cli/unprivileged.py): root writes into any folder."""
    from tests.cli.unprivileged import Nobody

    nobody = Nobody.find()
    if isinstance(nobody, str):
        pytest.skip(nobody)
    try:
        ro = nobody.folder("ro", 0o555)
        done = nobody.tinydsm("run", "--minutes", "0.05", "--out", str(ro / "o"))
        assert done.returncode == 2 and done.stdout == "" and "Traceback" not in done.stderr, done.stderr
        assert len(done.stderr.splitlines()) == 1 and "--out" in done.stderr and "cannot write" in done.stderr
        assert list(ro.iterdir()) == []
    finally:
        nobody.clean()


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


def test_a_payload_the_motors_cannot_move_is_refused(tmp_path, capsys):
    exp = tmp_path / "exp.toml"
    exp.write_text('minutes = 1.0\n[[events]]\nkind = "payload"\nat_min = 0.5\ngrams = 4000\n')
    rc = main(["run", "--experiment", str(exp), "--out", str(tmp_path / "o")])
    assert_one_line_error(capsys, tmp_path, rc, "events[0].grams = 4000.0", "no command could move the robot")
    rc = main(["adapt", "--grams", "4000", "--seeds", "1", "--minutes", "1", "--at", "0.5", "--out", str(tmp_path / "o")])
    assert_one_line_error(capsys, tmp_path, rc, "--grams = 4000.0", "no command could move the robot")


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


# --- names a person chooses ------------------------------------------------------------------


def hyphenated(d: dict) -> None:
    """The built-in robot named my-robot, its atomic linear skill atomic-only (references too)."""
    d["name"] = "my-robot"
    for s in d["skills"]:
        for key in ("requires", "steps"):
            if key in s:
                s[key] = ["atomic-only" if n == "AML" else n for n in s[key]]
    skill(d, "AML")["name"] = "atomic-only"


@pytest.mark.parametrize("argv", [
    ["run", "--minutes", "0.05", "--out", "{o}"],
    ["budget"],
    ["learners", "--seeds", "1", "--minutes", "0.05", "--workers", "1", "--out", "{o}"],
    ["sweep", "--seeds", "1", "--minutes", "0.05", "--workers", "1", "--configs", "baseline", "--out", "{o}"],
    ["adapt", "--seeds", "1", "--minutes", "0.1", "--at", "0.05", "--workers", "1", "--out", "{o}"],
    ["square", "--runs", "1", "--minutes", "0.05", "--out", "{o}"],
    ["envelope", "--seeds", "1", "--minutes", "0.05", "--workers", "1", "--params", "dead_zone",
     "--out", "{o}"],
    ["scale", "--skills", "2", "--template", "atomic-only", "-o", "{o}.toml"],
    ["verify", "--minutes", "0.05"],
    ["generate", "-o", "{o}"],
], ids=lambda argv: argv[0])
def test_every_command_takes_a_hyphenated_robot_and_skill_name(argv, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("tinydsm.cli.commands.run.plot_development", lambda rows, names, path, *a, **k: path.touch())
    config = write_config(tmp_path, hyphenated)
    rc = main([a.replace("{o}", str(tmp_path / "o")) for a in argv] + ["--config", str(config)])
    out, err = capsys.readouterr()
    assert "Traceback" not in err and "error" not in err, err
    assert rc in (0, 1), (rc, err)  # square exits 1 when the square is not learned in 0.05 min


def test_generate_uses_the_c_identifier_of_a_hyphenated_name(tmp_path, capsys):
    assert main(["generate", "--config", str(write_config(tmp_path, hyphenated)), "-o", str(tmp_path / "p")]) == 0
    cmake = (tmp_path / "p" / "CMakeLists.txt").read_text()
    assert "project(my_robot_firmware C CXX ASM)" in cmake and "my-robot_firmware" not in cmake


def test_two_skills_whose_c_identifiers_are_equal_run_but_are_not_generated(tmp_path, capsys):
    def twins(d):
        d["skills"].append(dict(copy.deepcopy(skill(d, "ML")), name="ML-1"))
        d["skills"].append(dict(copy.deepcopy(skill(d, "ML")), name="ML_1"))
    config = write_config(tmp_path, twins)
    assert main(["budget", "--config", str(config)]) == 0  # distinct names to the model
    capsys.readouterr()
    rc = main(["generate", "--config", str(config), "-o", str(tmp_path / "o")])
    one_line(capsys, rc, "skills[6].name = 'ML_1'", "gives the C identifier ML_1", "skills[5].name = 'ML-1'")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("name, why", [("1robot", "not starting with a digit"), ("int", "reserved word"),
                                       ("a--b", "reserved to"), ("dsm-x", "prefixes"), ("my robot", "ASCII")])
def test_a_name_no_c_identifier_can_come_from_is_refused_by_every_command(name, why, tmp_path, capsys):
    config = write_config(tmp_path, lambda d: d.update(name=name))
    for argv in (["budget"], ["run", "--out", str(tmp_path / "o")]):
        rc = main([*argv, "--config", str(config)])
        one_line(capsys, rc, f"name = {name!r}", why)
    assert not (tmp_path / "o").exists()


# --- the files a command reads: regular, bounded, parsed without a traceback -------------------

#: Every file option of every command: (argv with {f} for the file, the option named).
FILE_OPTIONS = {
    "run --config": (["run", "--config", "{f}", "--out", "{o}"], "--config"),
    "run --experiment": (["run", "--experiment", "{f}", "--out", "{o}"], "--experiment"),
    "run --resume": (["run", "--minutes", "0.05", "--resume", "{f}", "--out", "{o}"], "--resume"),
    "budget --config": (["budget", "--config", "{f}"], "--config"),
    "budget --trace": (["budget", "--trace", "{f}"], "--trace"),
    "budget --diff A": (["budget", "--diff", "{f}", "{report}"], "--diff"),
    "budget --diff B": (["budget", "--diff", "{report}", "{f}"], "--diff"),
    "verify --experiment": (["verify", "--minutes", "0.05", "--experiment", "{f}", "--out", "{o}"],
                            "--experiment"),
    "learners --config": (["learners", "--seeds", "1", "--minutes", "0.05", "--config", "{f}",
                           "--out", "{o}"], "--config"),
    "scale --config": (["scale", "--skills", "2", "--config", "{f}", "-o", "{o}.toml"], "--config"),
    "generate --config": (["generate", "--config", "{f}", "-o", "{o}"], "--config"),
    "link --calibration": (["link", "--source", "aruco", "--port", "x", "--log-port", "y", "--calibration", "{f}",
                            "--out", "{o}"], "--calibration"),
    "link --file": (["link", "--source", "replay", "--port", "x", "--log-port", "y", "--file", "{f}", "--out", "{o}"],
                    "--file"),
    "hil --bootrom": (["hil", "--bootrom", "{f}", "--out", "{o}"], "--bootrom"),
}


def _missing(case: str) -> str | None:
    """Why FILE_OPTIONS[case] cannot run here (its command refuses first, for want of OpenCV or node), or None."""
    if case == "link --calibration":
        from tinydsm.link.aruco import require_cv2
        from tinydsm.model.errors import TinyDsmError

        try:
            require_cv2()
        except TinyDsmError as exc:
            return str(exc)
    if case.startswith("hil"):
        from tinydsm.hil.bridge import why_unavailable

        return why_unavailable()
    return None
SECONDS = 30  #: a FIFO that blocks fails the case under this alarm, not the suite


@lru_cache(maxsize=1)
def builtin_report() -> str:
    """``tinydsm budget --json`` of the built-in robot, as saved (its capacity search takes seconds)."""
    from tinydsm.cli.commands.budget import budget_report, never_developable, to_json
    from tinydsm.config.robot import load_robot

    robot = load_robot()
    report = dataclasses.replace(budget_report(robot, robot.memory), robot=robot.name,
                                 never_developable=never_developable(robot))
    return json.dumps(dict(to_json(report), target=None), indent=2) + "\n"


def refused_in_time(capsys, tmp_path: Path, case: str, path: str, *words: str) -> str:
    """Run FILE_OPTIONS[case] on ``path``: exit 2, one line naming the option and path, nothing written."""
    import signal

    argv, key = FILE_OPTIONS[case]
    if _missing(case):
        pytest.skip(_missing(case))
    report = tmp_path / "report.json"
    if "{report}" in argv:
        report.write_text(builtin_report())
    args = [a.replace("{f}", path).replace("{o}", str(tmp_path / "o")).replace("{report}", str(report))
            for a in argv]

    def hang(*_: Any) -> None:
        raise TimeoutError(f"{case} {path} still runs after {SECONDS} s")

    old = signal.signal(signal.SIGALRM, hang)
    signal.alarm(SECONDS)
    try:
        rc = main(args)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    err = one_line(capsys, rc, key, *words)
    assert not (tmp_path / "o").exists() and not (tmp_path / "o.toml").exists()
    return err


@pytest.fixture
def fifo(tmp_path):
    path = tmp_path / "fifo"
    os.mkfifo(path)
    return path


@pytest.mark.parametrize("case", FILE_OPTIONS)
def test_a_fifo_given_to_any_file_option_is_refused_without_blocking(case, fifo, tmp_path, capsys):
    refused_in_time(capsys, tmp_path, case, str(fifo), str(fifo), "is a FIFO, not a regular file")


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/null", "/dev/urandom"])
@pytest.mark.parametrize("case", FILE_OPTIONS)
def test_a_device_given_to_any_file_option_is_refused_unread(case, device, tmp_path, capsys):
    refused_in_time(capsys, tmp_path, case, device, device, "is a character device, not a regular file")


@pytest.mark.parametrize("case", FILE_OPTIONS)
def test_a_folder_given_to_any_file_option_is_refused(case, tmp_path, capsys):
    (tmp_path / "dir").mkdir()
    refused_in_time(capsys, tmp_path, case, str(tmp_path / "dir"), "is a folder")


@pytest.mark.parametrize("case", FILE_OPTIONS)
def test_a_symlink_to_dev_zero_is_refused_as_the_device(case, tmp_path, capsys):
    (tmp_path / "zero").symlink_to("/dev/zero")
    refused_in_time(capsys, tmp_path, case, str(tmp_path / "zero"), "is a character device")


@pytest.mark.parametrize("case", FILE_OPTIONS)
def test_a_path_component_over_255_bytes_is_refused_naming_its_length(case, tmp_path, capsys):
    path = str(tmp_path / ("x" * 300) / "f")
    refused_in_time(capsys, tmp_path, case, path, "cannot be read (a path component is 300 bytes; at most 255)")


@pytest.mark.parametrize("case", FILE_OPTIONS)
def test_a_missing_or_empty_path_is_refused(case, tmp_path, capsys):
    refused_in_time(capsys, tmp_path, case, str(tmp_path / "nope"), "cannot be read (No such file or directory)")


@pytest.mark.parametrize("case, limit, words", [
    ("run --config", 1 << 20, "is larger than 1 MiB"),
    ("run --experiment", 1 << 20, "is larger than 1 MiB"),
    ("run --resume", 840, "is larger than this config's 840-byte image"),
    ("budget --trace", 256 << 20, "is larger than 256 MiB"),
    ("budget --diff B", 64 << 20, "is larger than 64 MiB"),
    ("link --calibration", 1 << 20, "is larger than 1 MiB"),
    ("link --file", 256 << 20, "is larger than 256 MiB"),
    ("hil --bootrom", 1 << 20, "is larger than 1 MiB"),
])
def test_a_file_larger_than_it_can_mean_is_refused_unread(case, limit, words, tmp_path, capsys):
    big = tmp_path / "big"
    with big.open("wb") as fh:  # sparse: no disk and no time, as the size alone refuses it
        fh.truncate(limit + 1)
    refused_in_time(capsys, tmp_path, case, str(big), words)


def test_the_bounds_are_the_ones_the_code_uses():
    from tinydsm.cli.commands.budget import MAX_TRACE_BYTES
    from tinydsm.config.tables import MAX_CONFIG_BYTES
    from tinydsm.experiments.development import MAX_TRACE_BYTES as read_back
    from tinydsm.hil.bridge import MAX_BOOTROM_FILE_BYTES
    from tinydsm.link.calibration import MAX_CALIBRATION_BYTES
    from tinydsm.plan.diff import MAX_REPORT_BYTES

    assert (MAX_CONFIG_BYTES, MAX_REPORT_BYTES, MAX_TRACE_BYTES) == (1 << 20, 64 << 20, 256 << 20)
    assert MAX_TRACE_BYTES is read_back  # budget --trace's and link --file's: one definition
    assert MAX_CALIBRATION_BYTES == MAX_BOOTROM_FILE_BYTES == 1 << 20


def test_a_days_trace_and_a_detailed_report_fit_their_bounds_as_the_docs_say(tmp_path, capsys, monkeypatch):
    """docs/memory.md: a day's trace of the built-in robot is some 50 MB, a --detail report
    about 1.2 KiB per skill; both well inside MAX_TRACE_BYTES and MAX_REPORT_BYTES."""
    from tinydsm.cli.commands.budget import MAX_TRACE_BYTES, budget_report, to_json
    from tinydsm.config.experiment import MAX_MINUTES
    from tinydsm.config.robot import load_robot
    from tinydsm.plan.diff import MAX_REPORT_BYTES
    from tinydsm.plan.scale import with_copies

    monkeypatch.setattr("tinydsm.cli.commands.run.plot_development", lambda rows, names, path, *a, **k: path.touch())
    assert main(["run", "--minutes", "1", "--out", str(tmp_path / "r")]) == 0
    trace = (tmp_path / "r" / "trace.jsonl").read_text().splitlines()
    day = len(trace) * MAX_MINUTES * (sum(map(len, trace[-10:])) / 10 + 1)  # the late rows: a full pool
    assert 40e6 < day < 65e6 and day < MAX_TRACE_BYTES / 4, day
    memory_md = " ".join((Path(__file__).resolve().parent.parent / "docs" / "memory.md").read_text().split())
    assert f"a day's run of the built-in robot is some {round(day, -7) / 1e6:.0f} MB" in memory_md, day

    def detailed(robot):
        return len(json.dumps(to_json(budget_report(robot, robot.memory, capacity_skill="ML"), detail=True),
                              indent=2))

    robot = load_robot()
    per_skill = (detailed(with_copies(robot, "ML", 100)) - detailed(robot)) / 100
    assert 1.0 * 1024 < per_skill < 1.4 * 1024, per_skill
    assert 25_000 * per_skill < MAX_REPORT_BYTES / 2  # the skills a config of MAX_CONFIG_BYTES can hold
    assert f"a `--detail` report is about {per_skill / 1024:.1f} KiB per skill" in memory_md, per_skill


def _nested(depth: int, kind: str) -> str:
    return {"toml array": "x = " + "[" * depth + "]" * depth,
            "toml inline table": "x = " + "{a = " * depth + "1" + "}" * depth,
            "toml dotted key": ".".join(["a"] * depth) + " = 1",
            "toml table header": "[" + ".".join(["a"] * depth) + "]",
            "json": "[" * depth + "]" * depth,
            "json object": '{"a": ' * depth + "1" + "}" * depth}[kind] + "\n"


@pytest.mark.parametrize("depth", [33, 500, 50_000])
@pytest.mark.parametrize("case, kind", [
    ("run --config", "toml array"), ("budget --config", "toml inline table"),
    ("budget --config", "toml dotted key"), ("budget --config", "toml table header"),
    ("run --experiment", "toml array"), ("budget --diff B", "json"), ("budget --diff A", "json object"),
    ("budget --trace", "json"), ("budget --trace", "json object"),
    ("link --calibration", "json"), ("link --calibration", "json object"),
])
def test_a_document_nested_deeply_is_one_line(case, kind, depth, tmp_path, capsys):
    path = tmp_path / "deep"
    path.write_text(_nested(depth, kind))
    refused_in_time(capsys, tmp_path, case, str(path), "nests")


@pytest.mark.parametrize("case, text", [
    ("run --config", BUILTIN_TEXT.replace("[im]", "[im]\nN_init = " + "9" * 5000, 1)),
    ("run --experiment", "minutes = " + "9" * 5000 + "\n"),
    ("budget --trace", '{"step": ' + "9" * 5000 + "}\n"),
    ("budget --diff A", '{"kind": "tinydsm.budget", "total_bytes": ' + "9" * 5000 + "}"),
    ("link --calibration", '{"format": "tinydsm-camera-calibration", "views": ' + "9" * 5000 + "}"),
])
def test_a_number_too_long_to_parse_is_one_line(case, text, tmp_path, capsys):
    path = tmp_path / "long"
    path.write_text(text)
    refused_in_time(capsys, tmp_path, case, str(path), "holds a number of more than 4,300 digits")


def test_a_nesting_within_the_bound_still_names_the_key(tmp_path, capsys):
    config = write_config(tmp_path, lambda d: d["im"].update(beta=[[[[1.0]]]]))
    rc = run_cli(tmp_path, config)
    assert_one_line_error(capsys, tmp_path, rc, "im.beta = [[[[1.0]]]]")


# --- the folders a command writes: a name too long is one line ---------------------------------


@pytest.mark.parametrize("argv", [
    ["run", "--minutes", "0.05"],
    ["learners", "--seeds", "1", "--minutes", "0.05"],
    ["verify", "--minutes", "0.05"],
    ["sweep", "--seeds", "1", "--minutes", "0.05", "--configs", "baseline"],
    ["square", "--runs", "1", "--minutes", "0.05"],
], ids=lambda argv: argv[0])
@pytest.mark.parametrize("where", ["last", "missing parent", "middle"])
def test_an_out_with_a_component_over_255_bytes_is_refused_before_any_work(argv, where, tmp_path, capsys):
    long = "x" * 256
    out = {"last": tmp_path / long, "missing parent": tmp_path / "new" / long / "o",
           "middle": tmp_path / long / "o"}[where]
    rc = main([*argv, "--out", str(out)])
    one_line(capsys, rc, "--out", "a path component is 256 bytes; at most 255")
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_scale_to_a_name_over_255_bytes_is_refused(tmp_path, capsys):
    rc = main(["scale", "--skills", "2", "-o", str(tmp_path / ("x" * 256))])
    one_line(capsys, rc, "-o", "a path component is 256 bytes; at most 255")
    assert list(tmp_path.iterdir()) == []


# --- scale writes what the loader reads, with the user's umask ---------------------------------


def test_scale_refuses_a_config_the_loader_would_refuse_and_the_largest_it_writes_loads(tmp_path, capsys):
    import re

    from tinydsm.config.tables import MAX_CONFIG_BYTES
    from tinydsm.config.robot import load_robot

    out = tmp_path / "big.toml"
    rc = main(["scale", "--skills", "65531", "-o", str(out)])
    err = one_line(capsys, rc, "--skills = 65531", f"larger than {MAX_CONFIG_BYTES >> 20} MiB")
    most = int(re.search(r"at most ([\d,]+) instances", err).group(1).replace(",", ""))
    assert not out.exists()
    rc = main(["scale", "--skills", str(most + 1), "-o", str(out)])
    one_line(capsys, rc, f"--skills = {most + 1}", f"at most {most:,} instances")
    assert main(["scale", "--skills", str(most), "-o", str(out)]) == 0
    capsys.readouterr()
    assert MAX_CONFIG_BYTES - 300 < out.stat().st_size <= MAX_CONFIG_BYTES  # a copy is ~210 bytes
    assert sum(s.name.startswith("ML") for s in load_robot(out).skills) == most
    # the docs' claim: some 4,900 instances, nearly twice what the built-in robot's budget holds
    holds = json.loads(builtin_report())["capacity"]["count"] + 1  # the template and the copies that fit
    assert 4_850 <= most and most >= 1.9 * holds
    memory_md = " ".join((Path(__file__).resolve().parent.parent / "docs" / "memory.md").read_text().split())
    assert (f"what the config loader reads ({MAX_CONFIG_BYTES >> 20} MiB, some {round(most, -2):,} ML skills, "
            "nearly twice that capacity)") in memory_md, most


@pytest.mark.parametrize("umask", [0o022, 0o077, 0o002])
def test_scale_writes_with_the_users_umask(umask, tmp_path, capsys):
    old = os.umask(umask)
    try:
        assert main(["scale", "--skills", "2", "-o", str(tmp_path / "s.toml")]) == 0
    finally:
        os.umask(old)
    assert (tmp_path / "s.toml").stat().st_mode & 0o777 == 0o666 & ~umask
    assert [p.name for p in tmp_path.iterdir()] == ["s.toml"]  # no temporary file left


@pytest.mark.parametrize("stop, code", [(KeyboardInterrupt, 130), (Terminated, 143)], ids=["Ctrl-C", "SIGTERM"])
def test_scale_stopped_before_its_rename_leaves_the_old_file_and_no_temporary_one(stop, code, tmp_path, capsys,
                                                                                  monkeypatch):
    out = tmp_path / "s.toml"
    out.write_text("mine\n")

    def replace(src, dst):
        raise stop()

    monkeypatch.setattr("tinydsm.cli.commands.scale.os.replace", replace)
    assert main(["scale", "--skills", "2", "-o", str(out)]) == code
    assert capsys.readouterr().err.endswith("; nothing written\n")
    assert [p.name for p in tmp_path.iterdir()] == ["s.toml"] and out.read_text() == "mine\n"


# --- --diff: a report that contradicts itself -------------------------------------------------


@pytest.mark.parametrize("change, names", [
    (lambda d: d["modules"].append(dict(d["modules"][0])), ("'modules[6].name' = 'Agent'", "listed twice")),
    (lambda d: d["modules"][1].update(used_bytes=-5), ("'modules[1].used_bytes' = -5", "[0, 4294967295]")),
    (lambda d: d.update(total_bytes=10**400), ("'total_bytes' = 1000000", "[0, 4294967295]")),
    (lambda d: d.update(total_bytes=d["total_bytes"] + 1), ("'total_bytes' = 841", "plus unallocated_bytes")),
    (lambda d: d.update(headroom_bytes=-1), ("'headroom_bytes' = -1", "budget_bytes - total_bytes")),
    (lambda d: d.update(persistent_bytes=0), ("'persistent_bytes' = 0", "releasable_bytes")),
    (lambda d: d.update(budget_bytes=0), ("'budget_bytes' = 0", "[1, 4294967295]")),
    (lambda d: d.update(fits=False), ("'fits' = false", "contradicts")),
    (lambda d: d.update(policy="heap"), ("'policy' = 'heap'", "paper, compact")),
    (lambda d: d["modules"][0].update(requested_bytes=10**6), ("modules[0].requested_bytes", "exceeds used_bytes")),
    (lambda d: d["capacity"].update(count=-3), ("'capacity.count' = -3", "[0, 65535]")),
    (lambda d: d["modules"][0].update(name=""), ("'modules[0].name' = ''", "must not be empty")),
], ids=["duplicate module", "negative bytes", "10^400", "total", "headroom", "persistent", "budget",
        "fits", "policy", "requested", "capacity", "empty name"])
def test_diff_refuses_a_report_that_contradicts_itself_naming_field_and_value(change, names, tmp_path, capsys):
    report = json.loads(builtin_report())
    (tmp_path / "a.json").write_text(json.dumps(report))
    change(report)
    (tmp_path / "b.json").write_text(json.dumps(report))
    rc = main(["budget", "--diff", str(tmp_path / "a.json"), str(tmp_path / "b.json")])
    err = one_line(capsys, rc, "--diff", "b.json", *names)
    assert len(err) < 400


# --- permissions, as a user who is not root ---------------------------------------------------


def as_nobody(argv: list[str], home: Path) -> "subprocess.CompletedProcess[str]":
    """``python -m tinydsm argv`` from this checkout, as uid/gid 65534 when run as root
    (root reads any file: its permission errors never show)."""
    import subprocess
    import sys

    prefix = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"] if os.geteuid() == 0 else []
    env = dict(os.environ, HOME=str(home), MPLCONFIGDIR=str(home))
    return subprocess.run([*prefix, sys.executable, "-m", "tinydsm", *argv], capture_output=True, text=True,
                          cwd=Path(__file__).resolve().parents[1], env=env, timeout=120)


@pytest.fixture
def shared_tmp():
    """A folder the unprivileged user may write in (pytest's tmp_path is root's alone)."""
    import shutil
    import tempfile

    if os.geteuid() == 0 and shutil.which("setpriv") is None:
        pytest.skip("setpriv is not installed: cannot drop root to see a permission error")
    path = Path(tempfile.mkdtemp(prefix="tinydsm-perm-"))
    path.chmod(0o777)
    yield path
    shutil.rmtree(path, ignore_errors=True)


@pytest.mark.parametrize("option", ["--config", "--experiment", "--resume"])
def test_a_file_the_user_cannot_read_is_one_line(option, shared_tmp):
    secret = shared_tmp / "secret"
    secret.write_text("x")
    secret.chmod(0o000)
    done = as_nobody(["run", "--minutes", "0.05", option, str(secret), "--out", str(shared_tmp / "o")], shared_tmp)
    assert done.returncode == 2, done.stderr
    assert done.stderr.splitlines() == [f"tinydsm run: error: {option} = '{secret}': cannot be read "
                                        "(Permission denied)"]
    assert not (shared_tmp / "o").exists()


def test_a_trace_and_report_the_user_cannot_read_are_one_line(shared_tmp):
    secret = shared_tmp / "secret.json"
    secret.write_text("{}")
    secret.chmod(0o000)
    for argv, key in ((["--trace", str(secret)], "--trace"), (["--diff", str(secret), str(secret)], "--diff")):
        done = as_nobody(["budget", *argv], shared_tmp)
        assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
        assert done.stderr.splitlines() == [f"tinydsm budget: error: {key} = '{secret}': cannot be read "
                                            "(Permission denied)"]


def test_an_out_below_a_folder_the_user_cannot_search_is_one_line(shared_tmp):
    closed = shared_tmp / "closed"
    closed.mkdir(mode=0o700)  # root's: the unprivileged user cannot look inside
    done = as_nobody(["run", "--minutes", "0.05", "--out", str(closed / "o")], shared_tmp)
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    assert len(done.stderr.splitlines()) == 1 and "--out" in done.stderr and "Permission denied" in done.stderr
    assert list(closed.iterdir()) == []


@pytest.mark.parametrize("argv, says", [
    (["--experiment", "tinydsm/configs/millirobot.toml"], "belongs to a robot config, not an experiment: give this file as --config"),
    (["--config", "examples/payload-experiment.toml"], "this file holds an experiment's keys (events, minutes): give it as --experiment")])
def test_a_robot_config_and_an_experiment_given_the_other_way_round_are_told_so(argv, says, tmp_path, capsys, monkeypatch):
    from tinydsm.cli import main

    monkeypatch.chdir(Path(__file__).resolve().parents[1])
    assert main(["run", *argv, "--minutes", "1", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0]
    assert not (tmp_path / "out").exists()


# --- a standard stream the caller closed -------------------------------------------------------


def _with_closed(fd: int, *argv: str) -> "subprocess.CompletedProcess[str]":
    """``python -m tinydsm ARGV`` started with descriptor ``fd`` closed (a shell's ``>&-``); the other two piped."""
    import subprocess
    import sys

    pipe = {f: subprocess.PIPE for f in (1, 2) if f != fd}
    return subprocess.run([sys.executable, "-m", "tinydsm", *argv], cwd=Path(__file__).resolve().parents[1],
                          stdout=pipe.get(1), stderr=pipe.get(2), text=True, timeout=300,
                          preexec_fn=lambda: os.close(fd))


def test_a_closed_stdout_is_refused_up_front_in_one_line(tmp_path):
    """`tinydsm run >&-`: what it prints has nowhere to go; refused before any work, not a traceback after it."""
    r = _with_closed(1, "run", "--minutes", "0.05", "--out", str(tmp_path / "o"))
    assert r.returncode == 2
    assert r.stderr == "tinydsm run: error: cannot write its output (standard output is closed)\n"
    assert not (tmp_path / "o").exists()


def test_a_closed_stderr_swallows_the_messages_and_the_command_still_completes(tmp_path):
    """`tinydsm run 2>&-`: the progress bar and any message go nowhere; the run and its files are whole."""
    r = _with_closed(2, "run", "--minutes", "0.05", "--out", str(tmp_path / "o"))
    assert r.returncode == 0, r.stdout
    assert "wrote" in r.stdout
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == [".tinydsm-results", "development.png", "image.bin",
                                                                  "summary.json", "trace.jsonl"]
    assert _with_closed(2, "run", "--minutes", "0", "--out", str(tmp_path / "p")).returncode == 2
