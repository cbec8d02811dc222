"""docs/results.md, "The fit" and "The timeline on seeds the fit never saw": the refit's stages,
its payload_resistance line and the figures the text quotes, as the calibration's JSON holds them
(docs/results/calibration: fit.json, fit-stage1.json, fit-first.json, timeline-*.json)."""

from __future__ import annotations

import json
import math
import sys

from tests.test_results_paper_robot import DOC, RESULTS, ROOT

CALIBRATION = RESULTS / "calibration"


def _bench():
    sys.path.insert(0, str(ROOT / "bench"))
    import calibrate_world

    return calibrate_world


def _json(name: str) -> dict:
    return json.loads((CALIBRATION / name).read_text())


def _text(heading: str) -> str:
    """A section's text up to the next heading of its level or above, as single spaces."""
    body = DOC.read_text().split(heading + "\n", 1)[1]
    return " ".join(body.split("\n### ", 1)[0].split())


def _tables(heading: str) -> list[list[list[str]]]:
    body = DOC.read_text().split(heading + "\n", 1)[1].split("\n### ", 1)[0]
    out, cur = [], []
    for ln in body.splitlines() + [""]:
        if ln.startswith("|"):
            cur.append([c.strip() for c in ln.strip().strip("|").split("|")])
        elif cur:
            out.append(cur[2:])
            cur = []
    return out


def test_the_stage_table_is_the_fits_cost():
    fit = _json("fit.json")
    (stage,) = fit["stages"]
    assert stage["best"] == fit["world_fields"] and stage["cost"] == fit["cost"]
    (row,) = _tables("### The fit")[0]
    c = fit["cost"]
    assert row[1:] == ["1–10", str(c["points"]), f"{c['cpu_s']:.0f} CPU-s", f"{c['wall_s'] / 60:.1f} min",
                       f"{fit['loss']:.3f}"]
    assert f"--passes {fit['passes']} --start-fit docs/results/calibration/fit-first.json" in row[0]
    assert f"costs {c['cpu_s'] / c['runs']:.2f} CPU-s on average ({c['cpu_s']:.0f} CPU-s over {c['runs']:,} runs)" \
        in _text("### The fit")


def test_the_text_quotes_the_first_fit_and_where_the_refit_started():
    text = _text("### The fit")
    first = _json("fit-first.json")
    costs = [s["cost"] for s in first["stages"]]
    assert (f"({sum(c['points'] for c in costs)} points, {sum(c['cpu_s'] for c in costs):.0f} CPU-s, "
            f"{sum(c['wall_s'] for c in costs) / 60:.1f} minutes") in text
    assert first["world_fields"]["payload_resistance"] == 2.5 and first["figures"]["relearn_min"] == 11.5
    start = _json("fit.json")["points"][0]
    assert {k: v for k, v in start["point"].items() if k != "camera_sigma"} == {
        k: v for k, v in first["world_fields"].items() if not k.startswith("camera")}
    assert f"the first fit's preset scores {start['loss']:.2f}" in text
    assert start["residuals"]["relearn_min"] == _bench().NEVER_RELEARNED_RESIDUAL
    assert start["figures"]["load_stops"] == 1.0  # "the load stops the robot in every seed"


def test_the_payload_resistance_line_is_the_fits_points():
    fit = _json("fit.json")
    seen = {tuple(sorted(p["point"].items())): p for p in fit["points"]}
    loss, w, stops = _tables("### The fit")[1]
    grid = fit["search"]["payload_resistance"]
    assert "| payload_resistance | " + " | ".join(f"{v:g}" for v in grid) + " |" in DOC.read_text()
    for k, v in enumerate(grid):
        p = seen[tuple(sorted({**fit["best"], "payload_resistance": v}.items()))]
        assert loss[k + 1] == f"{p['loss']:.3f}", v
        relearn = p["figures"]["relearn_min"]
        assert w[k + 1] == ("never" if relearn is None else f"{relearn:.2f}"), v
        assert stops[k + 1] == f"{p['figures']['load_stops']:.1f}", v


def _w(run: dict) -> str:
    return "∞" if run["relearn_min"] is None else f"{run['relearn_min']:.2f}"


def test_the_timeline_text_quotes_the_seeds_as_measured():
    text = _text("### The timeline on seeds the fit never saw")
    paper = _json("timeline-paper-robot.json")
    ws = sorted((r["relearn_min"] for r in paper["runs"] if r["relearn_min"] is not None))
    assert "W is 0 (nothing hit), " + ", ".join(f"{w:.2f}" for w in ws[1:-1]) + f" and {ws[-1]:.2f} minutes" in text
    never = [r["seed"] for r in paper["runs"] if r["relearn_min"] is None]
    assert f"four seeds ({', '.join(map(str, never))}) never relearn" in text and len(never) == 4
    hit = sum(r["affected"] for r in paper["runs"])
    assert f"({paper['figures']['never_relearned']} of the {hit} skills hit stay down)" in text
    assert math.isclose(paper["figures"]["relearn_min"], (ws[4] + ws[5]) / 2)  # the 5th and 6th of ten
    assert not any(r["load_stops"] for r in paper["runs"])
    unseen = _json("seeds-11-20/timeline-paper-robot.json")["runs"]
    assert sum(r["affected"] == 0 for r in unseen) == 4 and sum(r["relearn_min"] is None for r in unseen) == 1
    assert [r["seed"] for r in unseen if r["load_stops"]] == [14] and unseen[3]["affected"] == 0
    ama = [r["ama_min"] for r in unseen]
    assert f"between {min(ama):.2f} and {max(ama):.2f} minutes on seeds 11–20" in text
    for name in ("timeline-kind.json", "seeds-11-20/timeline-kind.json"):  # "nor in the kind world"
        assert not any(r["load_stops"] for r in _json(name)["runs"])


def test_the_sweep_text_quotes_the_sweeps_as_measured():
    import csv
    import statistics

    text = _text("### The IM sweep under the calibrated world")
    regress = []
    for folder in ("sweep", "sweep_paper_robot"):
        with open(RESULTS / folder / "runs.csv") as f:
            regress.append(statistics.fmean(float(r["regressions"]) for r in csv.DictReader(f)
                                            if r["config"] == "baseline"))
    assert f"| regressions per 30-minute run (baseline) | {regress[0]:.1f} | {regress[1]:.1f} | — |" in DOC.read_text()
    paper = json.loads((RESULTS / "sweep_paper_robot" / "results.json").read_text())
    base = paper["configs"]["baseline"]
    assert (f"entropy ({base['H']['mean']:.3f}) is below the paper's (0.834), its neglect higher "
            f"({base['Nmax']['mean']:.2f} against 1.38), and its mean fitness lower ({base['f']['mean']:.3f}") in text
    assert f"of ranking first are {paper['rank_odds'][paper['ranking'][0]]['first']:.2f}" in text
    sds = [v["score"]["sd"] for v in paper["configs"].values()]
    assert f"over seeds is {min(sds):.2f}–{max(sds):.2f}" in text


def test_the_learners_text_names_the_run_sa_did_not_complete():
    import csv

    with open(RESULTS / "learners_paper_robot" / "runs.csv") as f:
        sa = [r for r in csv.DictReader(f) if r["learner"] == "sa"]
    short = [r for r in sa if not r["learned_min_MS"]]
    assert [r["seed"] for r in short] == ["4"]
    assert [k[len("learned_min_"):] for k, v in short[0].items() if k.startswith("learned_min_") and not v] == \
        ["AMA", "MA", "MS"]
    text = " ".join(DOC.read_text().split("#### Learners under both worlds\n", 1)[1].split("\n####", 1)[0].split())
    assert f"in seed 4 AMA, MA and MS are not at f_thr by 15 minutes (its final mean fitness " \
           f"{float(short[0]['final_mean_fitness']):.3f})" in text
