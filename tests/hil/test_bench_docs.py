"""Every row docs/hil.md and docs/target.md quote from bench/bench_hil.py is the row of the
JSON that run wrote (docs/results/hil/bench_hil.json), cell for cell: measured, not typed."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
RUNS = ROOT / "docs" / "results" / "hil" / "bench_hil.json"


def _bench():
    spec = importlib.util.spec_from_file_location("bench_hil", ROOT / "bench" / "bench_hil.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _table(doc: str, header: str) -> list[str]:
    lines = (ROOT / "docs" / doc).read_text().splitlines()
    i = next(k for k, line in enumerate(lines) if line.startswith(header))
    rows = []
    for line in lines[i + 2:]:
        if not line.startswith("|"):
            break
        rows.append(line)
    return rows


def test_the_hil_table_is_the_bench_s_runs():
    runs = json.loads(RUNS.read_text())
    assert _table("hil.md", "| run | steps | identical |") == [_bench().run_row(r) for r in runs]
    assert "docs/results/hil/bench_hil.json" in (ROOT / "docs" / "hil.md").read_text()


def test_the_loop_time_table_is_the_bench_s_runs():
    """Its last column, the DSM step alone, is bench_target_step's, not this bench's."""
    runs = json.loads(RUNS.read_text())
    quoted = [row.rsplit(" | ", 1)[0] + " |" for row in _table("target.md", "| learner | skill | steps | awake ms")]
    assert quoted == _bench().loop_rows(runs)
    steps = sum(r["steps"] for r in runs)
    assert f"{steps:,} steps" in (ROOT / "docs" / "target.md").read_text()
    assert f"{steps:,} steps" in (ROOT / "docs" / "hil.md").read_text()
