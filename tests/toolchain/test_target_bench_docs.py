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


def _rows(bench, target, sdk_target) -> dict[str, list[str]]:
    """The bench's figures of each function docs/target.md's table names, as its cells."""
    from tinydsm.config import rp2040
    from tinydsm.toolchain.stack_bound import stack_graph

    probes, _ = bench.probes_for(target)
    graph = stack_graph(target.elf)
    rows = {}
    for line in DOC.read_text().split("| function | min | median | max | sdk÷ |", 1)[1].splitlines()[2:]:
        if not line.startswith("|"):
            break
        name = line.strip("|").split("|")[0].split()[0]
        m = bench.measure(target, name, probes[name], 200, 1)
        sdk = bench.measure(sdk_target, name, probes[name], 200, 1)["median"]
        rows[name] = [f"{m['min']:,}", f"{m['median']:,g}", f"{m['max']:,}", f"{sdk:,g}", f"{m['instructions']:,g}",
                      str(m["stack"]), str(graph.bound(name)), f"{sdk / rp2040.SDK_CLOCK_HZ * 1e6:.2f}"]
    return rows


def test_the_bench_s_table_is_what_it_measures_now(target_build, target):
    """docs/target.md's table of bench_target.py (200 calls, seed 1), cell for cell."""
    from tinydsm.toolchain.target import Target

    bench = load_bench("bench_target")
    rows = _rows(bench, target, Target(target_build.elf, divider="sdk"))
    quoted = {}
    for line in DOC.read_text().split("| function | min | median | max | sdk÷ |", 1)[1].splitlines()[2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip("|").split("|")]
        quoted[cells[0].split()[0]] = cells[1:]
    assert len(quoted) == 7 and quoted == rows
    # "the mark reaches the bound on the PRNG and arena calls, and comes within 8 B of it on the buddy heap's"
    assert all(rows[n][5] == rows[n][6] for n in rows if not n.startswith("dsm_buddy"))
    (gap,) = {int(rows[n][6]) - int(rows[n][5]) for n in rows if n.startswith("dsm_buddy")}
    text = " ".join(DOC.read_text().split())
    assert (f"the mark reaches the bound on the PRNG and arena calls, and comes within {gap} B of it on the buddy "
            "heap's") in text


def test_the_cross_check_s_figures_are_what_it_measures_now(target_build, monkeypatch):
    """docs/target.md's "Cross-check against rp2040js": bench/crosscheck_rp2040js.py's calls
    replayed in rp2040js, their totals, the steps' deviation, the largest one, and none with
    PUSH's LR cycle counted as rp2040js counts it."""
    import pytest

    from tinydsm.hil import bridge
    from tinydsm.toolchain import cycles

    if not bridge.available():
        pytest.skip(bridge.why_unavailable())
    bench = load_bench("crosscheck_rp2040js")
    rows = bench.compare(target_build, str(bridge.rp2040js_path()))
    text = " ".join(DOC.read_text().split())
    total, js = sum(r["cycles"] for r in rows), sum(r["js"] for r in rows)
    steps = [bench.deviation(r) for r in rows if r["name"] == "dsm_target_replay_step"]
    worst = max(rows, key=lambda r: abs(bench.deviation(r)))
    assert f"It records {len(rows)} C API calls" in text and len(steps) == 12
    assert (f"**Cycles:** {total:,} against rp2040js's {js:,} in all, or {100 * (total - js) / js:+.2f} %. A whole "
            f"DSM step deviates by {min(steps):.2f} % to {max(steps):.2f} %. The largest deviation on one call is "
            f"{bench.deviation(worst):+.2f} %, on `{worst['name']}`: {worst['cycles']} against {worst['js']} "
            "cycles.") in text
    assert f"agrees with unicorn's to within {max(steps):.2f} % on the DSM step (the cross-check above)" in text
    monkeypatch.setattr(cycles, "PUSH_LR_CYCLES", 0)
    assert all(r["cycles"] == r["js"] for r in bench.compare(target_build, str(bridge.rp2040js_path())))
