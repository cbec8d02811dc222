"""The experiment commands: their outputs, determinism across worker counts, and bad arguments."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from tinydsm.cli import main

pytestmark = pytest.mark.slow


def _run(args, capsys):
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def test_learners_writes_its_table_plot_and_data(tmp_path, capsys):
    code, out, _ = _run(["learners", "--seeds", "1", "--minutes", "2", "--out", str(tmp_path)], capsys)
    assert code == 0
    for f in ("summary.md", "results.json", "runs.csv", "learners.png"):
        assert (tmp_path / f).stat().st_size > 0
    data = json.loads((tmp_path / "results.json").read_text())
    assert set(data["learners"]) == {"sa", "q", "random"}
    assert "final mean f" in out


def test_sweep_results_do_not_depend_on_the_number_of_workers(tmp_path, capsys):
    args = ["sweep", "--seeds", "2", "--minutes", "2", "--configs", "baseline,high_explore"]
    assert _run(args + ["--workers", "1", "--out", str(tmp_path / "w1")], capsys)[0] == 0
    assert _run(args + ["--workers", "2", "--out", str(tmp_path / "w2")], capsys)[0] == 0
    for f in ("results.json", "runs.csv"):
        assert (tmp_path / "w1" / f).read_text() == (tmp_path / "w2" / f).read_text()
    for f in ("summary.md", "im_health.png", "pareto.png"):
        assert (tmp_path / "w1" / f).exists()
    summary = (tmp_path / "w1" / "summary.md").read_text()
    assert "paper IM Score" in summary and "Paper's ranking" in summary
    # the command that made it: two of the six configurations, not the whole sweep
    assert "`tinydsm sweep --seeds 2 --minutes 2 --configs baseline,high_explore`" in summary


def test_seed_0_which_run_takes_is_a_first_seed_too(tmp_path, capsys):
    assert _run(["learners", "--seeds", "2", "--minutes", "0.3", "--first-seed", "0", "--workers", "1",
                 "--out", str(tmp_path / "l")], capsys)[0] == 0
    with (tmp_path / "l" / "runs.csv").open() as fh:
        assert sorted({int(line.split(",")[1]) for line in list(fh)[1:]}) == [0, 1]
    assert "--seeds 2 --first-seed 0" in (tmp_path / "l" / "summary.md").read_text()


def test_first_seed_runs_the_later_seeds_and_the_summary_says_so(tmp_path, capsys):
    args = ["sweep", "--seeds", "2", "--minutes", "2", "--configs", "baseline,high_explore"]
    assert _run(args + ["--first-seed", "2", "--out", str(tmp_path / "a")], capsys)[0] == 0
    assert _run(args + ["--seeds", "3", "--out", str(tmp_path / "b")], capsys)[0] == 0
    later = (tmp_path / "a" / "runs.csv").read_text().splitlines()
    seeds_1_to_3 = (tmp_path / "b" / "runs.csv").read_text().splitlines()
    # each run depends on its seed alone: seeds 2-3 of one sweep are seeds 2-3 of the other
    assert later[1:] == [r for r in seeds_1_to_3[1:] if r.split(",")[1] in ("2", "3")]
    assert "--seeds 2 --first-seed 2" in (tmp_path / "a" / "summary.md").read_text()
    data = json.loads((tmp_path / "a" / "results.json").read_text())
    assert data["first_seed"] == 2 and set(data["paired_vs_baseline"]) == {"high_explore"}
    assert sum(o["first"] for o in data["rank_odds"].values()) == pytest.approx(1.0)
    assert "P(first) · P(last)" in (tmp_path / "a" / "summary.md").read_text()


def test_sweep_over_the_pool_says_so_and_counts_less_neglect(tmp_path, capsys):
    args = ["sweep", "--seeds", "1", "--minutes", "3", "--configs", "baseline"]
    assert _run(args + ["--out", str(tmp_path / "kg")], capsys)[0] == 0
    assert _run(args + ["--health", "pool", "--out", str(tmp_path / "pool")], capsys)[0] == 0
    pool, kg = (json.loads((tmp_path / d / "results.json").read_text()) for d in ("pool", "kg"))
    assert (pool["health"], kg["health"]) == ("pool", "kg")
    # the same run: the fitness is the same, but undiscovered skills now count as neglected
    assert kg["configs"]["baseline"]["f"] == pool["configs"]["baseline"]["f"]
    assert kg["configs"]["baseline"]["Nmax"]["mean"] > pool["configs"]["baseline"]["Nmax"]["mean"]
    assert "--health pool" in (tmp_path / "pool" / "summary.md").read_text()
    assert "range over every skill of the KG" in (tmp_path / "kg" / "summary.md").read_text()


def _no_constant(name: str):
    raise ValueError(f"{name} is not JSON")


def test_adapt_reports_the_drop_and_the_relearning(tmp_path, capsys):
    code, out, _ = _run(["adapt", "--seeds", "1", "--minutes", "5", "--at", "3", "--out", str(tmp_path)], capsys)
    assert code == 0
    data = json.loads((tmp_path / "results.json").read_text(), parse_constant=_no_constant)  # strict JSON
    assert data["grams"] == 380.0 and set(data["runs"][0]["skills"]) == {"AML", "AMA", "ML", "MA", "MS"}
    # what was run, as the other experiments' JSON says it: how many seeds from which, how long
    assert (data["seeds"], data["first_seed"], data["minutes"], data["at_min"]) == (1, 1, 5.0, 3.0)
    # a skill not yet discovered before the load has no fitness there: null, not NaN
    assert any(s["f_before"] is None for r in data["runs"] for s in r["skills"].values())
    assert {"w_min", "w_experience_min"} <= set(data["runs"][0])
    assert (tmp_path / "adapt.png").exists()
    summary = (tmp_path / "summary.md").read_text()
    assert "`tinydsm adapt --seeds 1 --minutes 5 --at 3 --grams 380`" in summary  # the command that made it
    assert "Segment W (Sec. V-B)" in summary and "within the 2 minutes after it" in summary


def test_a_summary_names_the_config_and_learner_it_was_measured_with(tmp_path, capsys):
    from tinydsm.cli.commands.common import body_flags

    config = tmp_path / "robot.toml"
    config.write_text((Path(__file__).resolve().parents[2] / "tinydsm" / "configs" / "millirobot.toml").read_text())
    code, _, _ = _run(["square", "--runs", "1", "--minutes", "8", "--config", str(config), "--learner", "q",
                       "--out", str(tmp_path / "sq")], capsys)
    assert code == 0
    assert f"`tinydsm square --seed 1 --minutes 8 --runs 1 --config {config} --learner q`" in (
        tmp_path / "sq" / "summary.md").read_text()
    assert body_flags(argparse.Namespace(config=None, learner=None)) == ""
    code, _, _ = _run(["square", "--runs", "1", "--minutes", "8", "--skill", "MS", "--out", str(tmp_path / "ms")],
                      capsys)
    assert code == 0 and "`tinydsm square --seed 1 --minutes 8 --runs 1 --skill MS`" in (
        tmp_path / "ms" / "summary.md").read_text()


def test_square_measures_the_endpoint_error_of_each_run(tmp_path, capsys):
    code, out, _ = _run(["square", "--runs", "3", "--minutes", "8", "--out", str(tmp_path)], capsys)
    assert code == 0
    data = json.loads((tmp_path / "results.json").read_text())
    assert len(data["runs"]) == 3 and all(len(r["path"]) == 9 for r in data["runs"])
    assert data["mean_error_mm"] == pytest.approx(sum(r["error_mm"] for r in data["runs"]) / 3)


@pytest.mark.parametrize("args, key", [
    (["learners", "--seeds", "0"], "--seeds"),
    (["sweep", "--seeds", "-3"], "--seeds"),
    (["learners", "--minutes", "0"], "--minutes"),
    (["sweep", "--minutes", "-1"], "--minutes"),
    (["sweep", "--first-seed", "-1"], "--first-seed"),
    (["learners", "--first-seed", str(2**64 - 5)], "--first-seed"),
    (["square", "--runs", "0"], "--runs"),
    (["sweep", "--configs", "baseline,warp_speed"], "--configs"),
    (["adapt", "--at", "20", "--minutes", "18"], "--at"),
    (["adapt", "--grams", "-5"], "--grams"),
    (["run", "--minutes", "0"], "--minutes"),
    (["run", "--learner", "genetic"], "--learner"),
    (["run", "--health", "everything"], "--health"),
    (["sweep", "--health", "KG"], "--health"),
    (["sweep", "--p-post", "both"], "--p-post"),
    (["sweep", "--configs", ","], "--configs"),
])
def test_bad_arguments_name_the_argument_exit_2_and_write_nothing(tmp_path, capsys, args, key):
    out_dir = tmp_path / "out"
    code, _, err = _run(args + ["--out", str(out_dir)], capsys)
    assert code == 2
    assert key in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not out_dir.exists()


def test_an_event_after_the_end_of_the_run_is_refused(tmp_path, capsys):
    exp = tmp_path / "exp.toml"
    exp.write_text('minutes = 5\n[[events]]\nkind = "payload"\nat_min = 7.5\ngrams = 380\n')
    code, _, err = _run(["run", "--experiment", str(exp), "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and "events[0].at_min" in err and "7.5" in err
    assert not (tmp_path / "o").exists()


def test_every_committed_json_result_is_strict_json():
    """No NaN or Infinity token (Python's json writes them, a strict parser refuses them)."""
    results = Path(__file__).resolve().parents[2] / "docs" / "results"
    for path in results.rglob("*.json"):
        json.loads(path.read_text(), parse_constant=_no_constant)
