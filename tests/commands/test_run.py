"""``tinydsm run``: the trace, the plot and the summary of one development run."""

from __future__ import annotations

import json
from importlib import resources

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


def test_the_native_agent_writes_the_same_trace_and_image(tmp_path):
    for agent in ("python", "native"):
        assert main(["run", "--minutes", "2", "--agent", agent, "--out", str(tmp_path / agent)]) == 0
    for name in ("trace.jsonl", "image.bin"):
        assert (tmp_path / "python" / name).read_bytes() == (tmp_path / "native" / name).read_bytes()


def test_a_run_resumed_from_its_image_continues_from_its_step(tmp_path):
    assert main(["run", "--minutes", "2", "--out", str(tmp_path / "a")]) == 0
    steps = len((tmp_path / "a" / "trace.jsonl").read_text().splitlines())
    image = tmp_path / "a" / "image.bin"
    for agent in ("python", "native"):
        assert main(["run", "--minutes", "1", "--resume", str(image), "--agent", agent,
                     "--out", str(tmp_path / f"b-{agent}")]) == 0
    rows = [json.loads(line) for line in (tmp_path / "b-python" / "trace.jsonl").read_text().splitlines()]
    assert rows[0]["step"] == steps  # the image's step counter goes on
    assert (tmp_path / "b-python" / "trace.jsonl").read_bytes() == (tmp_path / "b-native" / "trace.jsonl").read_bytes()


@pytest.mark.parametrize("corrupt, key", [
    (lambda b: b[:-8], "image"),  # another size
    (lambda b: b[:4] + bytes([b[4] ^ 1]) + b[5:], "image.version"),
    (lambda b: bytes(len(b)), "image.magic"),
])
def test_an_image_of_another_size_or_version_is_refused_with_one_line(tmp_path, capsys, corrupt, key):
    assert main(["run", "--minutes", "0.2", "--out", str(tmp_path / "a")]) == 0
    bad = tmp_path / "bad.bin"
    bad.write_bytes(corrupt((tmp_path / "a" / "image.bin").read_bytes()))
    capsys.readouterr()
    assert main(["run", "--resume", str(bad), "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{key} = " in err[0]
    assert not (tmp_path / "b").exists()


def test_an_image_of_another_config_is_refused(tmp_path, capsys):
    assert main(["run", "--minutes", "0.2", "--out", str(tmp_path / "a")]) == 0
    other = tmp_path / "other.toml"  # the same layout, another threshold: only the plan hash differs
    other.write_text(resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text()
                     .replace("f_threshold = 0.95", "f_threshold = 0.9"))
    capsys.readouterr()
    assert main(["run", "--config", str(other), "--resume", str(tmp_path / "a" / "image.bin"),
                 "--out", str(tmp_path / "b")]) == 2
    assert "image.plan_hash" in capsys.readouterr().err
