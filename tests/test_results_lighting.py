"""Every row docs/results.md quotes from bench/bench_lighting.py is the row of the JSON that run
wrote (docs/results/lighting/), and the run's figures the prose quotes are its own."""

from __future__ import annotations

import json
from pathlib import Path

from tests.bench_module import load_bench

ROOT = Path(__file__).resolve().parents[1]
RUN = ROOT / "docs" / "results" / "lighting" / "lighting.json"


def _bench():
    return load_bench("bench_lighting")


def _section() -> str:
    text = (ROOT / "docs" / "results.md").read_text()
    start = text.index("## Lighting skills")
    return text[start:text.index("\n## ", start + 1)]


def test_every_quoted_row_is_the_runs_row_and_every_row_is_quoted():
    bench = _bench()
    run = json.loads(RUN.read_text())
    measured = [bench.table_row(r) for r in run["rows"]]
    quoted = [line for line in _section().splitlines()
              if line.startswith("| ") and "|---" not in line and not line.startswith("| robot ")]
    assert quoted == measured


def test_the_prose_figures_are_the_runs():
    rows = {(r["robot"], r["skill"]): r for r in json.loads(RUN.read_text())["rows"]}
    section = _section()
    lb, sos = rows["led-robot", "LB"], rows["led-robot", "SOS"]
    assert f"LB reaches f_thr on {lb['learned']} of {lb['seeds']} seeds within {lb['minutes']:g} simulated minutes" in section
    assert f"(median {lb['median_min']:.2f} min" in section
    assert f"SOS on {sos['learned']} of {sos['seeds']}, each after LB" in section
    assert sos["after_requires"] == sos["learned"]
    assert f"LB median {rows['millirobot-led', 'LB']['median_min']:.2f} min" in section
    assert f"MS median {rows['millirobot-led', 'MS']['median_min']:.2f} min" in section
    short, long_ = rows["led-robot", "SHORT"], rows["led-robot", "LONG"]
    flat = " ".join(section.split())
    assert (f"SHORT is below f_thr on {short['below_at_end']} of {short['seeds']} seeds and LONG on "
            f"{long_['below_at_end']}") in flat


def test_the_led_robot_meets_the_target_in_its_run():
    """Acceptance: LB at f_thr on at least 9 of 10 seeds within 5 simulated minutes."""
    lb = next(r for r in json.loads(RUN.read_text())["rows"] if (r["robot"], r["skill"]) == ("led-robot", "LB"))
    assert lb["minutes"] == 5.0 and lb["seeds"] == 10 and lb["learned"] >= 9
