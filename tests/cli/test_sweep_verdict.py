"""The sweep summary's one-sentence verdict: is its ranking resolved, or within noise?"""

from __future__ import annotations

import csv
import json

import pytest

from tinydsm.cli import main
from tinydsm.cli.commands.sweep import _verdict


def _d(mean, se, resolved):
    return {"mean": mean, "se": se, "resolved": resolved, "identical": False}


ODDS = {"baseline": {"first": 0.45, "last": 0.0}, "high_explore": {"first": 0.0, "last": 0.8},
        "lower_fthr": {"first": 0.55, "last": 0.2}}


def test_every_difference_beyond_two_standard_errors_is_resolved():
    paired = {"high_explore": _d(-0.03, 0.009, True), "lower_fthr": _d(0.02, 0.005, True)}
    v = _verdict(paired, ODDS, "lower_fthr")
    assert v.startswith("Ranking resolved") and "0.55" in v and "lower_fthr" in v


def test_a_difference_within_two_standard_errors_leaves_the_ranking_within_noise():
    paired = {"high_explore": _d(-0.03, 0.009, True), "lower_fthr": _d(0.002, 0.02, False)}
    v = _verdict(paired, ODDS, "lower_fthr")
    assert v.startswith("Ranking within noise") and "1 of 2" in v


def test_without_the_reference_or_the_odds_the_sentence_says_what_it_lacks():
    assert _verdict({}, ODDS, "baseline").startswith("Ranking not tested")
    assert "P(first)" not in _verdict({"lower_fthr": _d(0.002, None, False)}, None, "baseline")


@pytest.mark.slow
def test_the_sweep_summary_states_its_verdict_and_the_runs_count_regressions(tmp_path, capsys):
    out = tmp_path / "s"
    args = ["sweep", "--seeds", "2", "--minutes", "1", "--configs", "baseline,high_explore", "--out", str(out)]
    assert main(args) == 0
    data = json.loads((out / "results.json").read_text())
    assert data["verdict"] in (out / "summary.md").read_text()
    assert data["verdict"].startswith(("Ranking resolved", "Ranking within noise"))
    with (out / "runs.csv").open() as fh:
        assert all(int(r["regressions"]) >= 0 for r in csv.DictReader(fh))
