"""``tinydsm run``: the trace, the plot and the summary of one development run."""

from __future__ import annotations

import json

import pytest

from tinydsm.cli import main

pytestmark = pytest.mark.slow


def test_run_writes_a_trace_row_per_interaction_a_plot_and_a_summary(tmp_path, capsys):
    assert main(["run", "--minutes", "3", "--seed", "5", "--learner", "q", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    rows = [json.loads(line) for line in (tmp_path / "trace.jsonl").read_text().splitlines()]
    assert rows and [r["step"] for r in rows] == list(range(len(rows)))
    first = rows[0]
    for key in ("t_ms", "selected", "skills", "E", "command", "pose_start", "pose_end", "true_pose",
                "events", "mem_in_use", "N_max", "H", "f_mean"):
        assert key in first
    assert set(first["skills"]["AML"]) == {"n", "p", "d", "m", "f"}
    assert any("discovered:AML" in e for e in first["events"])
    assert all(a["t_ms"] < b["t_ms"] for a, b in zip(rows, rows[1:]))
    assert (tmp_path / "development.png").stat().st_size > 10_000
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["learner"] == "q" and summary["steps"] == len(rows)
    assert "discovered" in out and "reached f_thr" in out


def test_run_of_a_robot_without_motors_has_no_masterable_skills(tmp_path, capsys):
    cfg = tmp_path / "still.toml"
    text = (__import__("importlib.resources", fromlist=["files"]).files("tinydsm")
            .joinpath("configs/millirobot.toml").read_text())
    cfg.write_text(text.replace('actuators = ["m1", "m2"]\n\n# The generic', 'actuators = []\n\n# The generic', 1))
    assert main(["run", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 0
    assert "no masterable skills" in capsys.readouterr().out
    assert not (tmp_path / "o").exists()


def test_run_over_the_pool_says_so_and_records_the_scope(tmp_path, capsys):
    assert main(["run", "--minutes", "2", "--health", "pool", "--out", str(tmp_path / "pool")]) == 0
    assert "(Nmax over the pool, H over the skills discovered so far)" in capsys.readouterr().out
    assert main(["run", "--minutes", "2", "--out", str(tmp_path / "kg")]) == 0
    assert "over the pool" not in capsys.readouterr().out
    pool, kg = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("pool", "kg"))
    assert (pool["health"], kg["health"]) == ("pool", "kg")
    # the same decisions: only the health metrics differ
    trace = {d: [json.loads(x) for x in (tmp_path / d / "trace.jsonl").read_text().splitlines()]
             for d in ("pool", "kg")}
    assert [r["selected"] for r in trace["pool"]] == [r["selected"] for r in trace["kg"]]
    assert all(k["N_max"] >= p["N_max"] for p, k in zip(trace["pool"], trace["kg"]))
    assert any(k["N_max"] > p["N_max"] for p, k in zip(trace["pool"], trace["kg"]))


def test_an_experiment_file_sets_the_health_scope(tmp_path, capsys):
    exp = tmp_path / "exp.toml"
    exp.write_text('minutes = 1\nhealth = "pool"\n')
    assert main(["run", "--experiment", str(exp), "--out", str(tmp_path / "o")]) == 0
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["health"] == "pool"
    exp.write_text('minutes = 1\nhealth = "everything"\n')
    assert main(["run", "--experiment", str(exp), "--out", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err
    assert "health" in err and "everything" in err and "Traceback" not in err
    assert not (tmp_path / "bad").exists()
