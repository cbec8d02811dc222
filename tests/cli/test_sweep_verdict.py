"""The sweep summary's one-sentence verdict: is its ranking resolved, or within noise?"""

from __future__ import annotations

import csv
import json
import re

import pytest

from tinydsm.cli import main
from tinydsm.cli.commands.sweep import _verdict


def _d(mean, se, resolved):
    return {"mean": mean, "se": se, "resolved": resolved, "identical": False}


NAMES = ["baseline", "high_explore", "lower_fthr"]
ODDS = {"baseline": {"first": 0.45, "last": 0.0}, "high_explore": {"first": 0.0, "last": 0.8},
        "lower_fthr": {"first": 0.55, "last": 0.2}}


def test_every_difference_beyond_two_standard_errors_is_resolved():
    paired = {"high_explore": _d(-0.03, 0.009, True), "lower_fthr": _d(0.02, 0.005, True)}
    v = _verdict(paired, ODDS, "lower_fthr", NAMES)
    assert v.startswith("Ranking resolved") and "0.55" in v and "lower_fthr" in v


def test_a_difference_within_two_standard_errors_leaves_the_ranking_within_noise():
    paired = {"high_explore": _d(-0.03, 0.009, True), "lower_fthr": _d(0.002, 0.02, False)}
    v = _verdict(paired, ODDS, "lower_fthr", NAMES)
    assert v.startswith("Ranking within noise") and "1 of 2" in v


def test_without_the_reference_or_the_odds_the_sentence_says_what_it_lacks():
    v = _verdict({}, ODDS, "lower_fthr", ["high_explore", "lower_fthr"])
    assert v.startswith("Ranking not tested: baseline was not run")
    assert "P(first)" not in _verdict({"lower_fthr": _d(0.002, 0.01, False)}, None, "baseline", NAMES)


def test_the_reference_alone_is_not_said_to_be_missing():
    v = _verdict({}, {"baseline": {"first": 1.0, "last": 1.0}}, "baseline", ["baseline"])
    assert v.startswith("Ranking not tested: baseline alone was run") and "not run" not in v


def test_one_seed_is_not_said_to_lie_within_two_standard_errors():
    paired = {"high_explore": _d(-0.03, None, False), "lower_fthr": _d(0.02, None, False)}
    v = _verdict(paired, None, "lower_fthr", NAMES)
    assert v.startswith("Ranking not tested: one seed") and "2 SE" not in v


def test_a_configuration_named_twice_is_refused(tmp_path, capsys):
    out = tmp_path / "s"
    assert main(["sweep", "--seeds", "2", "--minutes", "0.05", "--configs", "baseline,high_explore,baseline",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["tinydsm sweep: error: --configs = 'baseline,high_explore,baseline': names baseline twice"]
    assert not out.exists()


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


def test_the_summary_names_the_papers_tables_by_number_not_by_latex_label(tmp_path, capsys):
    out = tmp_path / "s"
    assert main(["sweep", "--seeds", "1", "--minutes", "0.05", "--configs", "baseline", "--out", str(out)]) == 0
    text = (out / "summary.md").read_text()
    assert "Table V)" in text and "Table III" in text
    assert not re.search(r"Table [a-z]+_[a-z_]+", text), text


def test_one_seed_gives_no_spread_and_says_so(tmp_path, capsys):
    """A sample sd needs two runs: with one, the table says "(one seed)" and the JSON has no
    sd, rather than a spread of 0.000 that no run measured."""
    out = tmp_path / "s"
    assert main(["sweep", "--seeds", "1", "--minutes", "0.05", "--configs", "baseline", "--out", str(out)]) == 0
    row = next(line for line in (out / "summary.md").read_text().splitlines() if line.startswith("| baseline"))
    assert row.split("|")[5].strip().endswith("(one seed)") and "± 0.000" not in row
    data = json.loads((out / "results.json").read_text())
    assert data["configs"]["baseline"]["score"]["sd"] is None
