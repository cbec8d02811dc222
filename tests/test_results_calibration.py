"""docs/results.md, "The fit" and "The timeline on seeds the fit never saw": the refits' stages,
the payload_resistance line, the load's joint grid and the figures the text quotes, as the
calibration's JSON holds them (docs/results/calibration: fit.json, the load refit, the preset;
fit-20.json, the 20-seed refit, and fit-10.json, the 10-seed one, with their worlds' timelines in
fit-20/ and fit-10/; fit-first.json; timeline-*.json, the preset's)."""

from __future__ import annotations

import json
import math
import sys

from tests.results_doc import percent as pct, section_text, tables
from tests.test_results_paper_robot import DOC, RESULTS, ROOT

CALIBRATION = RESULTS / "calibration"


def _bench():
    sys.path.insert(0, str(ROOT / "bench"))
    import calibrate_world

    return calibrate_world


def _json(name: str) -> dict:
    return json.loads((CALIBRATION / name).read_text())


def test_the_stage_table_is_the_fits_cost():
    rows = tables("### The fit")[0]
    assert len(rows) == 3
    for row, name, seeds, command in ((rows[0], "fit-10.json", "1–10", "--seeds 10 --passes 5 --start-fit "
                                       "docs/results/calibration/fit-first.json"),
                                      (rows[1], "fit-20.json", "1–20", "--seeds 20 --passes 5 --start paper-robot"),
                                      (rows[2], "fit.json", "1–20", "--seeds 20 --passes 5 --start paper-robot")):
        fit = _json(name)
        (stage,) = fit["stages"]
        assert stage["best"] == fit["world_fields"] and stage["cost"] == fit["cost"], name
        c = fit["cost"]
        assert fit["seeds"] == list(range(1, int(seeds.split("–")[1]) + 1)) and fit["passes"] == 5, name
        assert row[1:] == [seeds, str(c["points"]), f"{c['cpu_s']:.0f} CPU-s", f"{c['wall_s'] / 60:.1f} min",
                           f"{fit['loss']:.3f}"], name
        assert command in row[0], name
        assert f"{c['cpu_s'] / c['runs']:.2f} CPU-s" in section_text("### The fit")
        assert f"({c['cpu_s']:.0f} CPU-s over {c['runs']:,} runs)" in section_text("### The fit")


def test_the_text_quotes_the_first_fit_and_where_each_refit_started():
    text = section_text("### The fit")
    first = _json("fit-first.json")
    costs = [s["cost"] for s in first["stages"]]
    assert (f"({sum(c['points'] for c in costs)} points, {sum(c['cpu_s'] for c in costs):.0f} CPU-s, "
            f"{sum(c['wall_s'] for c in costs) / 60:.1f} minutes") in text
    assert first["world_fields"]["payload_resistance"] == 2.5 and first["figures"]["relearn_min"] == 11.5
    ten, twenty, load = _json("fit-10.json"), _json("fit-20.json"), _json("fit.json")
    for fit, started in ((ten, first), (twenty, ten), (load, twenty)):  # each refit starts at the one before
        start = fit["points"][0]
        assert {k: v for k, v in start["point"].items() if k != "camera_sigma"} == {
            k: v for k, v in started["world_fields"].items() if not k.startswith("camera")} | (
            {"payload_cornering": 0.0} if fit is load else {})
    start = ten["points"][0]
    assert f"the first fit's preset scores {start['loss']:.2f} on seeds 1–10" in text
    assert start["residuals"]["relearn_min"] == _bench().NEVER_RELEARNED_RESIDUAL
    assert start["figures"]["load_stops"] == 1.0  # "the load stops the robot in every seed"
    res = twenty["points"][0]["residuals"]
    assert (f"the 10-seed refit's preset {twenty['points'][0]['loss']:.2f} on seeds 1–20 (AMA {pct(res['ama_min'])}, "
            f"its interactions {pct(res['ama_interactions'])}, the relearning {pct(res['relearn_min'])})") in text
    assert f"misses the band on the very seeds it was fitted on ({pct(twenty['residuals']['relearn_min'])})" in text
    assert round(twenty["loss"] / ten["loss"]) == 6  # "six times the 10-seed one's"


def test_the_payload_resistance_line_is_the_fits_points():
    fit = _json("fit-20.json")
    seen = {tuple(sorted(p["point"].items())): p for p in fit["points"]}
    loss, w, stops = tables("### The fit")[1]
    grid = fit["search"]["payload_resistance"]
    assert "| payload_resistance | " + " | ".join(f"{v:g}" for v in grid) + " |" in DOC.read_text()
    for k, v in enumerate(grid):
        p = seen[tuple(sorted({**fit["best"], "payload_resistance": v}.items()))]
        assert loss[k + 1] == f"{p['loss']:.3f}", v
        relearn = p["figures"]["relearn_min"]
        assert w[k + 1] == ("never" if relearn is None else f"{relearn:.2f}"), v
        assert stops[k + 1] == f"{p['figures']['load_stops']:.1f}", v


SETS = ("timeline-paper-robot.json", "seeds-11-20/timeline-paper-robot.json",
        "seeds-21-30/timeline-paper-robot.json", "seeds-31-40/timeline-paper-robot.json")


def test_the_seed_tables_are_the_timelines_json():
    """Each fit's world on four sets of ten seeds, and the kind world on the new ones, as `seeds` prints them."""
    from tinydsm.config.world import PRESETS, WorldParams

    cal, doc = _bench(), DOC.read_text()
    for label, folder, fit in (("10-seed fit", CALIBRATION / "fit-10", "fit-10.json"),
                               ("20-seed fit", CALIBRATION / "fit-20", "fit-20.json"),
                               ("load refit", CALIBRATION, "fit.json")):
        world = WorldParams(**_json(fit)["world_fields"])
        datas = [json.loads((folder / name).read_text()) for name in SETS]
        for first, d in zip((1, 11, 21, 31), datas):
            assert d["seeds"] == list(range(first, first + 10)) and not d["assessment"], (label, first)
            assert WorldParams(**d["world_fields"]) == world, (label, first)
        assert cal.seeds_table([(label, d) for d in datas]) in doc, label
    assert WorldParams(**_json("fit.json")["world_fields"]) == WorldParams(**PRESETS["paper-robot"])
    kind = [_json(f"seeds-{a}-{a + 9}/timeline-kind.json") for a in (21, 31)]
    assert all(d["world_fields"] == {} for d in kind)
    assert cal.seeds_table([("kind", d) for d in kind]) in doc


def test_each_20_seed_fit_is_the_median_of_its_twenty_seeds():
    """A fit's figures are those of seeds 1-10 and 11-20 measured again under its world, together."""
    cal = _bench()
    for fit, folder in (("fit.json", CALIBRATION), ("fit-20.json", CALIBRATION / "fit-20")):
        runs = [r for name in SETS[:2] for r in json.loads((folder / name).read_text())["runs"]]
        assert cal.aggregate(runs) == _json(fit)["figures"], fit


def _sets(folder=CALIBRATION) -> list[dict]:
    return [json.loads((folder / name).read_text()) for name in SETS]


def test_the_timeline_text_quotes_the_seeds_as_measured():
    text = section_text("### The timeline on seeds the fit never saw")
    cal = _bench()
    new, old = _sets(), _sets(CALIBRATION / "fit-20")
    outside = [cal.within_band(d["residuals"]) for d in new]
    assert outside[0] == [] and all("relearn_min" in o and "square_mm" in o for o in outside[1:])
    assert outside[3] == ["ama_interactions", "relearn_min", "square_mm"]
    res = [d["residuals"] for d in new]
    assert f"at the band's edge there ({new[0]['figures']['relearn_min']:.2f} minutes, {pct(res[0]['relearn_min'])})" in text
    assert (f"(11–20 {pct(res[1]['relearn_min'])}, 21–30 {pct(res[2]['relearn_min'])}, "
            f"31–40 {pct(res[3]['relearn_min'])})") in text
    sq = sorted(r["square_mm"] for r in res[1:])
    assert f"as does the square ({pct(sq[-1])[:-2]} to {pct(sq[0])})" in text
    assert f"AMA's interactions on seeds 31–40 ({pct(res[3]['ama_interactions'])})" in text
    # "without a load nothing changed": every figure but the load's is the 20-seed fit's
    load_keys = {"relearn_min", "relearn_min_mean", "relearn_min_range", "relearn_min_reached", "never_relearned",
                 "load_stops"}
    for a, b in zip(new, old):
        assert {k: v for k, v in a["figures"].items() if k not in load_keys} == {
            k: v for k, v in b["figures"].items() if k not in load_keys}
    runs, old_runs = [r for d in new for r in d["runs"]], [r for d in old for r in d["runs"]]
    ws = [r["relearn_min"] for r in runs]
    ended = sorted(w for w in ws if w)
    assert (ws.count(0.0), ws.count(None), len(ended)) == (7, 7, 26)  # "0 in seven, never ends in seven, ... 26"
    assert f"after {ended[0]:.2f} to {ended[-1]:.2f} minutes" in text
    band = [r["seed"] for r in runs if r["relearn_min"] and abs(r["relearn_min"] / 9 - 1) <= cal.BAND]
    assert band == [7, 10, 20, 29] and "four seeds (7, 10, 20 and 29) lie within ±30 % of 9 minutes" in text
    old_ws = [r["relearn_min"] for r in old_runs]
    old_band = [w for w in old_ws if w and abs(w / 9 - 1) <= cal.BAND]
    assert old_ws.count(None) == 13 and len(old_band) == 2
    assert f"the longest that did took {max(w for w in old_ws if w):.2f} minutes" in text
    never = [r["seed"] for r in runs if r["relearn_min"] is None]
    assert all(r["load_stops"] for r in runs if r["relearn_min"] is None)
    assert "(seeds " + ", ".join(map(str, never[:-1])) + f" and {never[-1]})" in text
    came_back = [(r["seed"], n["relearn_min"]) for r, n in zip(old_runs, runs)
                 if r["relearn_min"] is None and not r["load_stops"]]
    assert [s for s, _ in came_back] == [3, 7, 10, 11, 12, 17] and all(w for _, w in came_back)
    assert (f"after {min(w for _, w in came_back):.2f} to {max(w for _, w in came_back):.2f} minutes") in text
    stops = [r["seed"] for r in runs if r["load_stops"]]
    assert stops == [r["seed"] for r in old_runs if r["load_stops"]] and len(stops) == 9  # "the same nine seeds"
    shares = [d["figures"]["load_stops"] for d in new]
    ten = [d["figures"]["load_stops"] for d in _sets(CALIBRATION / "fit-10")]
    assert f"({min(shares):.1f}–{max(shares):.1f} of each set), where the 10-seed fit's world stopped it in " \
           f"{min(ten):.1f}–{max(ten):.1f}" in text
    meds = [d["figures"]["relearn_min"] for d in new]
    assert f"lies between {min(meds):.1f} and {max(meds):.1f} minutes, against 9" in text


def test_the_load_stop_seeds_the_text_names():
    text = " ".join(DOC.read_text().split("#### Why relearning after the load is a step\n", 1)[1]
                    .split("\n#### ", 1)[0].split())
    stops = lambda folder, names: [r["seed"] for n in names  # noqa: E731
                                   for r in json.loads((folder / n).read_text())["runs"] if r["load_stops"]]
    assert stops(CALIBRATION, SETS[:2]) == stops(CALIBRATION / "fit-20", SETS[:2]) == [2, 5, 18]
    assert "in 6 of the 20 held-out seeds 21–40" in text and len(stops(CALIBRATION, SETS[2:])) == 6
    moving = {fit: 20 - len(stops(CALIBRATION / fit, SETS[:2])) for fit in ("fit-20", "fit-10")}
    assert f"(the 20-seed refit's, 1.35 without a cornering load, in {moving['fit-20']} too; the 10-seed refit's, " \
           f"1.3, in {moving['fit-10']})" in text
    assert f"0.25) in {20 - len(stops(CALIBRATION, SETS[:2]))} of them" in text
    assert _json("fit-20.json")["world_fields"]["payload_resistance"] == 1.35
    never = [r["seed"] for n in SETS for r in _json(n)["runs"] if r["relearn_min"] is None]
    every = stops(CALIBRATION, SETS)
    assert set(never) <= set(every) and f"({len(never)} of the {len(every)})" in text


def test_the_sweep_text_quotes_the_sweeps_as_measured():
    import csv
    import statistics

    text = section_text("### The IM sweep under the calibrated world")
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
    kind = json.loads((RESULTS / "sweep" / "results.json").read_text())
    means = {c: v["score"]["mean"] for c, v in paper["configs"].items()}
    spread = max(means.values()) - min(means.values())
    kind_spread = max(v["score"]["mean"] for v in kind["configs"].values()) - min(
        v["score"]["mean"] for v in kind["configs"].values())
    assert 2 * kind_spread < spread < 3 * kind_spread and spread < 0.270 / 4
    assert f"**The spread is {spread:.3f}**, under three times the kind world's {kind_spread:.3f}" in text
    # the order against the paper's: where the paper's first, second and last come
    place = ["first", "second", "third", "fourth", "fifth", "last"]
    rank = paper["ranking"]
    assert (f"the baseline, the paper's first, comes {place[rank.index('baseline')]} ({means['baseline']:.3f}); "
            f"high_exploit, the paper's second, comes {place[rank.index('high_exploit')]} "
            f"({means['high_exploit']:.3f}), and high_explore, the paper's last, "
            f"{place[rank.index('high_explore')]} ({means['high_explore']:.3f})") in text
    # the lowest configuration alone makes the spread, and its development does not fail
    low = rank[-1]
    conf = paper["configs"][low]
    assert min(paper["configs"], key=lambda c: paper["configs"][c]["f"]["mean"]) == low
    rest = [m for c, m in means.items() if c != low]
    assert (f"The lowest mean, {low}'s {conf['score']['mean']:.3f} (sd {conf['score']['sd']:.3f}), comes with "
            f"the lowest mean fitness (f̄ {conf['f']['mean']:.3f}) and alone makes the spread: the other five lie "
            f"within {max(rest) - min(rest):.3f} of each other") in text
    with open(RESULTS / "sweep_paper_robot" / "runs.csv") as f:
        runs = sorted((r for r in csv.DictReader(f) if r["config"] == low), key=lambda r: float(r["im_score"]))
    final = [float(r["final_mean_fitness"]) for r in runs]
    worst = runs[:3]
    assert (f"its final mean fitness is {min(final):.2f}–{max(final):.2f} in every seed, but in its three lowest "
            f"seeds ({', '.join(sorted((r['seed'] for r in worst), key=int)[:2])} and "
            f"{sorted((r['seed'] for r in worst), key=int)[2]}, IM Score {float(worst[0]['im_score']):.2f}–"
            f"{float(worst[2]['im_score']):.2f}) the fitness averaged over the run is "
            f"{min(float(r['f_bar']) for r in worst):.2f}–{max(float(r['f_bar']) for r in worst):.2f}") in text


def test_the_learners_text_names_the_run_sa_did_not_complete():
    import csv

    with open(RESULTS / "learners_paper_robot" / "runs.csv") as f:
        sa = [r for r in csv.DictReader(f) if r["learner"] == "sa"]
    short = [r for r in sa if not r["learned_min_MS"]]
    assert [r["seed"] for r in short] == ["5"]
    assert [k[len("learned_min_"):] for k, v in short[0].items() if k.startswith("learned_min_") and not v] == ["MS"]
    text = " ".join(DOC.read_text().split("#### Learners under both worlds\n", 1)[1].split("\n####", 1)[0].split())
    assert f"in seed 5 MS is not at f_thr by 15 minutes (AML came at {float(short[0]['learned_min_AML']):.1f} " \
           f"minutes; its final mean fitness {float(short[0]['final_mean_fitness']):.3f})" in text


def test_the_squares_trace_is_the_bench_measured_again():
    """docs/results.md, "Why the square stays down after the load": bench/ms_after_load.py's rows,
    recomputed (ten 30-minute runs), and the figures its text quotes."""
    import statistics

    sys.path.insert(0, str(ROOT / "bench"))
    import ms_after_load as m
    from tinydsm.config.world import PRESETS, WorldParams

    heading = "#### Why the square stays down after the load"
    body = DOC.read_text().split(heading + "\n", 1)[1].split("\n#### ", 1)[0]
    rows = [[c.strip() for c in ln.strip().strip("|").split("|")] for ln in body.splitlines() if ln.startswith("|")]
    assert rows[0] == m.TABLE_HEAD
    fit20 = WorldParams(**_json("fit-20.json")["world_fields"])
    assert fit20.payload_resistance == 1.35 and fit20.payload_cornering == 0  # the 20-seed fit: no cornering load
    old = [m.trace(fit20, s) for s in (3, 7, 10)]
    old += [m.trace(WorldParams(**_json("fit-10.json")["world_fields"]), s) for s in (1, 7, 9)]
    preset = WorldParams(**PRESETS["paper-robot"])
    new = [m.trace(preset, s) for s in (3, 7, 10)]
    labels = ["20-seed fit"] * 3 + ["10-seed fit"] * 3 + ["load refit (preset)"] * 3
    assert rows[2:] == [m.table_rows(label, f) for label, f in zip(labels, old + new)]
    # the earlier fits' seeds are those whose W never ends because MS stays down
    assert all("MS" in f["fell"] and "MS" not in f["back"] and {"ML", "MA"} <= set(f["back"]) for f in old)
    # under the preset none of seeds 1-20 is: those that never end are where MA never comes back
    never = [r["seed"] for name in SETS[:2] for r in _json(name)["runs"] if r["relearn_min"] is None]
    stops = [r["seed"] for name in SETS[:2] for r in _json(name)["runs"] if r["load_stops"]]
    assert never == stops == [2, 5, 18]
    adapt_runs = json.loads((RESULTS / "adapt_paper_robot_30min" / "results.json").read_text())["runs"]
    adapt = {r["seed"]: r for r in adapt_runs}
    assert all([n for n, a in adapt[s]["skills"].items() if a["fell_below_threshold"] and a["relearn_min"] is None]
               == ["MA"] for s in (2, 5))
    s18 = m.trace(preset, 18)
    assert "MA" in s18["fell"] and "MA" not in s18["back"]
    text = " ".join(body.split())
    assert "its seeds that never end, 2, 5 and 18, are those where the load stops the robot" in text
    runs = [r for f in old for r in f["back_runs"]]
    assert all(f["ranks"] and set(f["ranks"]) == {1} and len(f["back_runs"]) == f["in_pool_steps_back"] for f in old)
    lo = min(min(r[3], r[4]) for r in runs)
    hi = max(max(r[3], r[4]) for r in runs)
    assert f"fitness at those executions is {lo:.3f}–{hi:.3f}" in text
    assert f"It scores {min(r[1] for r in runs):.3f}–{max(r[1] for r in runs):.3f} each time" in text
    assert f"at {min(f['before'] for f in old):.3f}–{max(f['before'] for f in old):.3f} when the" in text
    share = [f["in_pool_steps_back"] / f["steps"] for f in old]
    assert f"on {min(share) * 100:.0f}–{max(share) * 100:.0f} % of" in text
    med = [statistics.median(a for a, _ in f["ms_m"]) for f in old]
    assert f"(median {min(med):.0f}–{max(med):,.0f})" in text
    reg = [f["regressed"] for f in old]
    assert f"ML regressed {min(r['ML'] for r in reg)}–{max(r['ML'] for r in reg)} times and MA " \
           f"{min(r['MA'] for r in reg)}–{max(r['MA'] for r in reg)} times" in text
    # the preset's rows: the square comes back, W its return after the load
    assert all({"ML", "MA", "MS"} <= set(f["back"]) for f in new)
    ma = [f["back"]["MA"] for f in new]
    ma_old = [f["back"]["MA"] for f in old[:3]]
    assert f"({min(ma):.2f}–{max(ma):.2f} minutes of the run, against {min(ma_old):.2f}–{max(ma_old):.2f})" in text
    assert f"at {new[0]['back']['MS']:.2f}, {new[1]['back']['MS']:.2f} and {new[2]['back']['MS']:.2f} minutes" in text
    w = [f["back"]["MS"] - m.LOAD_MIN for f in new]
    timeline = {r["seed"]: r["relearn_min"] for r in _json(SETS[0])["runs"]}
    assert all(math.isclose(x, timeline[s], abs_tol=1e-3) for x, s in zip(w, (3, 7, 10)))
    assert f"W is {w[0]:.2f}, {w[1]:.2f} and {w[2]:.2f} minutes" in text
    assert sorted(x for x in timeline.values() if x is not None)[-3:] == sorted(timeline[s] for s in (3, 7, 10))
    after = [f["back"]["MS"] - f["back"]["MA"] for f in new]
    assert f"MS is back {after[1]:.2f} and {after[2]:.2f} minutes after MA, after {len(new[1]['back_runs'])} and " \
           f"{len(new[2]['back_runs'])} executions" in text
    assert f"executed {len(new[0]['back_runs'])} times at {m.span(new[0]['back_runs'], 1)}" in text
    assert f"({m.span(old[0]['back_runs'], 1)}), and is back {after[0]:.2f} minutes after MA" in text


def test_the_sections_summary_is_the_seed_tables():
    cal = _bench()
    doc = " ".join(DOC.read_text().split("In short, as measured below:", 1)[1].split("### The fit", 1)[0].split())
    datas = _sets()
    outside = [cal.within_band(d["residuals"]) for d in datas]
    assert outside[0] == [] and all(o and "relearn_min" in o for o in outside[1:])
    ws = [d["figures"]["relearn_min"] for d in datas]
    assert f"the relearning at the band's edge ({ws[0]:.2f} minutes, {pct(datas[0]['residuals']['relearn_min'])})" in doc
    assert f"the relearning misses on each ({min(ws[1:]):.1f}–{max(ws[1:]):.1f} minutes against the paper's 9)" in doc
    sq = [d["figures"]["square_mm"] for d in datas[1:]]
    assert f"the square's error too ({min(sq):.1f}–{max(sq):.1f} mm against 7.5)" in doc
    assert f"but AMA's interactions on seeds 31–40, {pct(datas[3]['residuals']['ama_interactions'])}" in doc
    ended = [r["relearn_min"] for d in datas for r in d["runs"] if r["relearn_min"]]
    assert round(max(ended)) == 18 and min(ended) < 1  # "from under a minute to 18 minutes"
    ten = _sets(CALIBRATION / "fit-10")
    assert [bool(cal.within_band(d["residuals"])) for d in ten] == [False, True, True, True]


def test_the_joint_grid_is_the_fits_points():
    """The load refit's grid of payload_resistance x payload_cornering, and what the text reads off it."""
    cal, fit = _bench(), _json("fit.json")
    assert fit["joint"] == [["payload_resistance", "payload_cornering"]]
    assert cal.joint_table(fit) in DOC.read_text()
    text = section_text("### The fit")
    seen = {(p["point"]["payload_resistance"], p["point"]["payload_cornering"]): p for p in fit["points"]
            if all(p["point"][k] == v for k, v in fit["best"].items() if k not in fit["joint"][0])}
    assert len(seen) == 60
    fig = lambda p: p["figures"]  # noqa: E731
    intact = [fig(p)["relearn_min"] for p in seen.values() if fig(p)["load_stops"] <= 0.15]
    assert f"the median W is {min(intact):.2f}–{max(intact):.2f} minutes" in text
    assert max(intact) == fit["figures"]["relearn_min"]  # "the refit's point has the longest"
    longer = [p for p in seen.values() if (fig(p)["relearn_min"] or 0) > max(intact)]
    assert min(fig(p)["load_stops"] for p in longer) == 0.7  # "load_stops of 0.70 or more"
    alone = [seen[(1.35, k)]["loss"] for k in fit["search"]["payload_cornering"]]
    assert alone[0] == min(alone) == _json("fit-20.json")["loss"]  # "every value above 0 raises the loss"
    assert fit["points"][0]["loss"] == _json("fit-20.json")["loss"]
    assert f"(loss {_json('fit-20.json')['loss']:.3f} → {fit['loss']:.3f})" in text


def test_the_trace_of_a_cornering_load_that_stops_ama():
    """The Fit's example: seed 4 with payload_resistance 1.3 and payload_cornering 1, measured again."""
    from tinydsm.config.experiment import Event, ExperimentConfig
    from tinydsm.experiments.development import Development
    from tinydsm.model.fixed import q16_to_float

    cal, text = _bench(), section_text("### The fit")
    world = {**_json("fit.json")["world_fields"], "payload_resistance": 1.3, "payload_cornering": 1.0}
    robot = cal.robot_with(world)
    adapt = cal._adaptation(robot, 4)
    assert adapt["load_stops"] and f"turn the loaded robot {adapt['load_reach']['deg']:.1f}° in 8,000 ms" in text
    assert f"W ends after {adapt['relearn_min']:.2f} minutes" in text
    load_ms = round(cal.LOAD_AT_MIN * 60_000)
    event = Event(at_ms=load_ms, kind="payload", grams=cal.LOAD_G)
    dev = Development(robot, ExperimentConfig(minutes=cal.ADAPT_MINUTES, seed=4, events=(event,)))
    thr = q16_to_float(next(s for s in robot.skills if s.name == "AMA").f_threshold)
    fell = next(r["t_ms"] for r in dev.rows() if r["t_ms"] > load_ms and r["skills"]["AMA"]["f"] < thr)
    assert f"AMA falls below f_thr {(fell - load_ms) / 60_000:.2f} minutes after the load" in text
