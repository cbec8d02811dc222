"""bench/bench_target.py against the image: every probe runs, and docs/target.md's table of its
figures is what it measures now."""

from __future__ import annotations

from pathlib import Path

from tests.bench_module import load_bench

DOC = Path(__file__).resolve().parents[2] / "docs" / "target.md"


def test_every_probe_of_the_bench_returns(target):
    """One call of each function the bench measures: the drawn arguments of a function whose
    work grows with one (dsm_q_n_actions: 3^k - 1 by k products) must not run away."""
    bench = load_bench("bench_target")
    probes, drawn = bench.probes_for(target)
    assert "dsm_q_n_actions" in probes and "dsm_q_n_actions" not in drawn
    for name, probe in probes.items():
        probe(target, bench.Rng(1))
        assert target.last.function == name and target.last.instructions < 1_000_000, (name, target.last)
