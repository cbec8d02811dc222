"""The camera's noise floor as docs/results.md's table and the prose of docs/world.md and
docs/results.md quote it: `bench/noise_floor.py`'s shares of perfect executions at f >= f_thr,
measured again with the bench's own seeds (one per case and camera of its default grid)."""

from __future__ import annotations

import functools
import re
from pathlib import Path

import pytest

from tests.bench_module import load_bench
from tinydsm.config.robot import load_robot

ROOT = Path(__file__).resolve().parents[2]
BENCH = load_bench("noise_floor")
SIGMAS = (0.0, 0.1, 0.3, 0.5, 0.7, 1.0)  #: the bench's default --sigmas, whose index seeds a cell
SKILLS = {s.name: s for s in load_robot().skills}


@functools.cache  # the prose's one-packet shares are cells of the table: measured once a process
def cell(label: str, sigma: float, k: int = 1, samples: int = 4000) -> tuple[float, float]:
    """The bench's cell: (share at f_thr, mean f) of the perfect execution ``label`` at ``sigma``."""
    i, (_, name, forward, turn) = next((i, c) for i, c in enumerate(BENCH.CASES) if c[0] == label)
    return BENCH.pass_share(SKILLS[name], forward, turn, sigma, samples, seed=1000 * i + SIGMAS.index(sigma), k=k)


def text(doc: str) -> str:
    return " ".join((ROOT / "docs" / doc).read_text().split())


@pytest.mark.slow
def test_the_results_table_is_the_bench_s():
    """Every cell of docs/results.md's noise-floor table (36 cells of 4,000 readings, some 10 s)."""
    section = (ROOT / "docs" / "results.md").read_text().split("Noise floor of a perfect execution", 1)[1]
    rows = [ln for ln in section.split("\n\n", 2)[1].splitlines() if ln.startswith("| ") and "perfect" not in ln]
    assert [r.split("|")[1].strip() for r in rows] == [c[0] for c in BENCH.CASES]
    for r in rows:
        label, *cells = [c.strip() for c in r.strip("|").split("|")]
        for sigma, quoted in zip(SIGMAS, cells):
            share, mean_f = cell(label, sigma)
            assert quoted == f"{share:.2f} (f̄ {mean_f:.3f})", (label, sigma)


@pytest.mark.slow
def test_the_prose_quotes_the_bench_s_shares_with_one_packet_and_with_five():
    one = {label: round(100 * cell(label, 1.0)[0]) for label in ("AML 20 mm", "AMA 90°", "ML 50 mm")}
    five = {label: round(100 * cell(label, 1.0, k=5)[0]) for label in one}
    aml_half = cell("AML 20 mm", 0.5)[0]
    results, world = text("results.md"), text("world.md")
    assert (f"reaches f_thr only in {one['AML 20 mm']} % of the readings for a 20 mm AML move, "
            f"{one['AMA 90°']} % for an AMA turn and {one['ML 50 mm']} % for a 50 mm ML move") in results
    assert (f"passes f_thr in {five['AML 20 mm']} % of the readings ({one['AML 20 mm']} % with one packet; "
            f"{round(100 * aml_half)} % for one packet at 0.5 mm), AMA in {five['AMA 90°']} % ({one['AMA 90°']} %), "
            f"ML in {five['ML 50 mm']} % ({one['ML 50 mm']} %)") in results
    assert (f"passes f_thr in {five['AML 20 mm']} % of the readings against {one['AML 20 mm']} % "
            f"({aml_half:.2f} at 0.5 mm with one packet), an AMA turn in {five['AMA 90°']} % against "
            f"{one['AMA 90°']} %, an ML move in {five['ML 50 mm']} % against {one['ML 50 mm']} %") in world
    assert re.search(rf"perfect AMA turn at 1 mm with five packets \({five['AMA 90°']} %\)", results)
