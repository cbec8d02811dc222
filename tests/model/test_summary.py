"""The run summary's text: numbers as a reader expects them."""

from __future__ import annotations

import pytest

from tinydsm.summary import fixed


@pytest.mark.parametrize("value, digits, text", [(-0.0, 3, "0.000"), (-0.0004, 3, "0.000"), (-0.0005, 3, "-0.001"),
                                                 (0.25, 2, "0.25"), (-1.5, 1, "-1.5"), (-0.004, 2, "0.00")])
def test_fixed_never_prints_negative_zero(value, digits, text):
    assert fixed(value, digits) == text


def test_summary_of_a_one_selection_run_prints_h_as_zero(tmp_path, capsys):
    from tinydsm.cli import main

    assert main(["run", "--minutes", "0.001", "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "-0.000" not in out and "H 0.000" in out and "IM Score 0.000" in out
