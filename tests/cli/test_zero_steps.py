"""A run with no step measures nothing: every command that runs one refuses it, one line, exit 2.

A run lasts ExperimentConfig.duration_ms = round(minutes * 60,000) ms; under half a
millisecond that is 0 and the loop never steps.
"""

from __future__ import annotations

import json

import pytest

from tinydsm.cli import main

COMMANDS = [["run"], ["learners", "--seeds", "1"], ["sweep", "--seeds", "1"], ["adapt", "--seeds", "1", "--at", "0"],
            ["square"], ["envelope", "--seeds", "1"], ["verify"]]


@pytest.mark.parametrize("argv", COMMANDS, ids=[c[0] for c in COMMANDS])
@pytest.mark.parametrize("minutes", ["1e-9", "8e-6"])  # 8e-6 min = 0.48 ms, rounds to 0
def test_a_run_with_no_step_is_refused_by_every_command(argv, minutes, tmp_path, capsys):
    out = tmp_path / "out"
    assert main([*argv, "--minutes", minutes, "--out", str(out)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1, captured
    assert f"tinydsm {argv[0]}: error: --minutes = " in captured.err and "no step" in captured.err
    assert list(tmp_path.iterdir()) == []


def test_an_experiment_file_of_no_step_is_refused_naming_its_key(tmp_path, capsys):
    exp = tmp_path / "exp.toml"
    exp.write_text("minutes = 1e-9\n")
    assert main(["run", "--experiment", str(exp), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tinydsm run: error: minutes = 1e-09: ") and "no step" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["exp.toml"]


def test_the_shortest_run_accepted_has_one_step(tmp_path, capsys):
    assert main(["run", "--minutes", "1e-5", "--out", str(tmp_path / "o")]) == 0  # 0.6 ms: 1 ms
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["steps"] == 1


def test_square_that_does_not_reach_its_skill_says_so_on_stderr(tmp_path, capsys):
    assert main(["square", "--minutes", "0.05", "--out", str(tmp_path / "s")]) == 1
    captured = capsys.readouterr()
    assert captured.out == "" and "MS was not discovered within 0.05 simulated minutes" in captured.err
    assert list(tmp_path.iterdir()) == []
