"""The paper's numbers as the docs quote them are the package's one transcription of them
(tinydsm/data/paper_figures.toml, `tinydsm.experiments.paper.figures`; its equality with the
shared transcription is tests/experiments/test_paper_figures.py's)."""

from __future__ import annotations

from pathlib import Path

import pytest

from tinydsm.experiments.paper import figures

ROOT = Path(__file__).resolve().parents[1]
PAPER = figures()


def _text(doc: str) -> str:
    return " ".join((ROOT / doc).read_text().split())


def test_the_readme_s_robot_and_board_are_the_paper_s():
    robot, target = PAPER["robot"], PAPER["target"]
    assert target["processor"] == "ARM Cortex-M0+" and target["fpu"] is False
    assert (f"a {robot['volume_cm3']} cm³ millirobot on a Raspberry Pi Pico (RP2040, Cortex-M0+, no FPU, "
            f"{target['sram_bytes'] // 1024} KB SRAM)") in _text("README.md")


@pytest.mark.parametrize("doc", ["docs/hil.md", "docs/target.md", "docs/verify.md"])
def test_the_paper_s_step_time_is_the_paper_s(doc):
    low, high = PAPER["results"]["step_time_ms"]
    assert f"the paper's {low} to {high} ms a learning step" in _text(doc)


def test_the_rated_clock_is_the_paper_s():
    assert (f"a Cortex-M0+ (ARMv6-M) rated for up to {PAPER['target']['frequency_hz'] // 1_000_000} MHz"
            in _text("docs/target.md"))


def test_the_calibration_targets_are_the_paper_s():
    r, robot = PAPER["results"], PAPER["robot"]
    text = _text("docs/paper-notes.md")
    assert (f"**AMA after about {r['atomic_angular_learned_min']:g} min and about {r['atomic_angular_interactions']} "
            "interactions**") in text
    assert f"**The basic movements after about {r['basic_movements_learned_min']:g} min**" in text
    assert f"**All patterns within {r['all_patterns_within_min']} min**" in text
    assert (f"**Relearning after +{robot['added_load_g']} g over about {r['adaptation_relearn_min']} min**"
            in text and f'"(W), which lasts for ~{r["adaptation_relearn_min"]} min"' in text)
    assert (f"**The square's {r['square_cumulative_error_mm']:g} mm** (Sec. V-C): the mean endpoint error of "
            f"{r['square_runs']} squares") in text


def test_the_results_quote_the_paper_s_timeline_and_square():
    r = PAPER["results"]
    text = _text("docs/results.md")
    assert (f"The paper: AMA after about {r['atomic_angular_learned_min']:g} min, the basic movements after about "
            f"{r['basic_movements_learned_min']:g} min, and everything within {r['all_patterns_within_min']} min") in text
    assert f"(the paper: about {r['square_cumulative_error_mm']:g} mm)" in text
    assert f"relearned well within the paper's ~{r['adaptation_relearn_min']} minutes" in text
