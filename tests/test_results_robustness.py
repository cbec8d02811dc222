"""Every row docs/results.md quotes from bench/bench_robustness.py is the row of the JSON that
run wrote (docs/results/robustness/), cell for cell: the figures are measured, not typed."""

from __future__ import annotations

import json
import re
from pathlib import Path

from tests.bench_module import load_bench

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results.md"
RUNS = ROOT / "docs" / "results" / "robustness"


def _bench():
    return load_bench("bench_robustness")


def _section() -> str:
    text = RESULTS.read_text()
    start = text.index("## The envelope with the assessment options")
    end = text.find("\n## ", start + 1)
    return text[start:end if end >= 0 else None]


def test_every_quoted_row_is_a_measured_cell_and_each_run_is_quoted():
    """A long row is one cell (bench.table_row); a row of the table of every option is one
    option set's cells over the four bodies, from the runs of the same seed count (bench.pivot_rows);
    a row of the grid's table is one body's cells under a run's option sets (bench.grid_rows)."""
    bench = _bench()
    section = _section()
    quoted = {line for line in section.splitlines() if line.startswith("| ") and "|---" not in line
              and not line.startswith(("| body ", "| option "))}
    measured: set[str] = set()
    by_seeds: dict[int, list[dict]] = {}
    for path in sorted(RUNS.glob("*.json")):
        run = json.loads(path.read_text())
        assert f"docs/results/robustness/{path.name}" in section or path.name in section, f"{path.name} is not cited"
        measured |= {bench.table_row(c) for c in run["cells"]} | set(bench.grid_rows(run["cells"]))
        by_seeds.setdefault(run["seeds"], []).extend(run["cells"])
    for cells in by_seeds.values():
        measured |= set(bench.pivot_rows(cells))
    assert quoted, "no table in the section"
    assert quoted <= measured, sorted(quoted - measured)[:3]


def test_the_recommended_set_is_the_example_configs():
    from tinydsm.config.robot import load_robot

    bench = _bench()
    samples, rule, gain = bench.parse_option(bench.RECOMMENDED)
    robot = load_robot(ROOT / "examples" / "noisy-body.toml")
    assert (robot.pose_samples, robot.assessment) == (samples, rule)
    assert (robot.learner.sa.step_gain, robot.learner.q.step_gain) == (gain, gain)
    assert re.search(re.escape(bench.RECOMMENDED), _section())
