"""docs/results.md, "The fit", "The timeline on seeds the fit never saw", "How likely ten seeds meet
the band", "The fit's lines on seeds it never saw" and "Two readings of W": the refits' stages, the payload_resistance and push lines, the
joint grids and the figures the text quotes, as the calibration's JSON holds them
(docs/results/calibration: fit.json, the 40-seed fit, the preset, with its timelines on seeds 1-80;
fit-load.json, the load refit, fit-20.json, the 20-seed refit, and fit-10.json, the 10-seed one,
with their worlds' timelines in fit-load/, fit-20/ and fit-10/; fit-first.json; profile/, the 40-seed
fit's lines measured on seeds 41-80)."""

from __future__ import annotations

import json
import math
import sys

import pytest

from tests.results_doc import percent as pct, section, section_text, tables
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
    assert len(rows) == 4
    for row, name, seeds, passes, command in (
            (rows[0], "fit-10.json", "1–10", 5, "--seeds 10 --passes 5 --start-fit docs/results/calibration/fit-first.json"),
            (rows[1], "fit-20.json", "1–20", 5, "--seeds 20 --passes 5 --start paper-robot"),
            (rows[2], "fit-load.json", "1–20", 5, "--seeds 20 --passes 5 --start paper-robot"),
            (rows[3], "fit.json", "1–40", 3, "--seeds 40 --passes 3 --start paper-robot")):
        fit = _json(name)
        (stage,) = fit["stages"]
        assert stage["best"] == fit["world_fields"] and stage["cost"] == fit["cost"], name
        c = fit["cost"]
        assert fit["seeds"] == list(range(1, int(seeds.split("–")[1]) + 1)) and fit["passes"] == passes, name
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
    ten, twenty, load, forty = _json("fit-10.json"), _json("fit-20.json"), _json("fit-load.json"), _json("fit.json")
    for fit, started in ((ten, first), (twenty, ten), (load, twenty), (forty, load)):  # each starts at the one before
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
#: Seeds 41-80, which no fit saw.
LATE = tuple(f"seeds-{a}-{a + 9}/timeline-paper-robot.json" for a in (41, 51, 61, 71))


def test_the_seed_tables_are_the_timelines_json():
    """Each fit's world on sets of ten seeds, and the kind world on the new ones, as `seeds` prints them."""
    from tinydsm.config.world import PRESETS, WorldParams

    cal, doc = _bench(), DOC.read_text()
    for label, folder, fit, names in (("10-seed fit", CALIBRATION / "fit-10", "fit-10.json", SETS),
                                      ("20-seed fit", CALIBRATION / "fit-20", "fit-20.json", SETS),
                                      ("load refit", CALIBRATION / "fit-load", "fit-load.json", SETS),
                                      ("load refit", CALIBRATION / "fit-load", "fit-load.json", LATE),
                                      ("40-seed fit (preset)", CALIBRATION, "fit.json", SETS),
                                      ("40-seed fit (preset)", CALIBRATION, "fit.json", LATE)):
        world = WorldParams(**_json(fit)["world_fields"])
        datas = [json.loads((folder / name).read_text()) for name in names]
        for d, name in zip(datas, names):
            assert d["seeds"] == list(range(d["seeds"][0], d["seeds"][0] + 10)) and not d["assessment"], (label, name)
            assert f"{d['seeds'][0]}-{d['seeds'][-1]}" in name or d["seeds"][0] == 1, (label, name)
            assert WorldParams(**d["world_fields"]) == world, (label, name)
        assert cal.seeds_table([(label, d) for d in datas]) in doc, label
    assert WorldParams(**_json("fit.json")["world_fields"]) == WorldParams(**PRESETS["paper-robot"])
    kind = [_json(f"seeds-{a}-{a + 9}/timeline-kind.json") for a in (21, 31)]
    assert all(d["world_fields"] == {} for d in kind)
    assert cal.seeds_table([("kind", d) for d in kind]) in doc


def test_each_fit_is_the_median_of_its_seeds():
    """A fit's figures are those of its seeds measured again under its world, together: seeds 1-20
    for the 20-seed fit and the load refit, 1-40 for the 40-seed fit."""
    cal = _bench()
    for fit, folder, names in (("fit-20.json", CALIBRATION / "fit-20", SETS[:2]),
                               ("fit-load.json", CALIBRATION / "fit-load", SETS[:2]),
                               ("fit.json", CALIBRATION, SETS)):
        runs = [r for name in names for r in json.loads((folder / name).read_text())["runs"]]
        assert cal.aggregate(runs) == _json(fit)["figures"], fit


def _sets(folder=CALIBRATION, names=SETS) -> list[dict]:
    return [json.loads((folder / name).read_text()) for name in names]


def test_the_timeline_text_quotes_the_seeds_as_measured():
    text = section_text("### The timeline on seeds the fit never saw")
    cal = _bench()
    new = _sets() + _sets(names=LATE)
    outside = [cal.within_band(d["residuals"]) for d in new]
    assert all("relearn_min" in o for o in outside) and outside[4] == ["relearn_min"]
    assert sorted(len(o) for o in outside[:4] + outside[5:]) == [2, 2, 3, 3, 3, 4, 4]  # "two to four"
    res = [d["residuals"]["relearn_min"] for d in new]
    assert f"all eight sets ({pct(max(res))} to {pct(min(res))})" in text
    sq = [(d["seeds"][0], d["residuals"]["square_mm"]) for d in new]
    missed = [r for _, r in sq if abs(r) > cal.BAND]
    assert len(missed) == 5 and f"the square on five of them ({pct(max(missed))} to {pct(min(missed))}" in text
    assert [a for a, r in sq if abs(r) <= cal.BAND] == [31, 41, 61]
    assert sum("ama_min" in o and "ama_interactions" in o for o in outside) == 4
    # pooled, seeds 41-80 against the fitted 1-40
    early = cal.aggregate([r for d in new[:4] for r in d["runs"]])
    late = cal.aggregate([r for d in new[4:] for r in d["runs"]])
    assert all(abs(late[k] / early[k] - 1) <= 0.08 for k in ("ama_min", "ama_interactions", "basics_min", "all_min"))
    assert (f"(the relearning {late['relearn_min']:.2f} against {early['relearn_min']:.2f} minutes, the square "
            f"{late['square_mm']:.1f} against {early['square_mm']:.1f} mm") in text
    runs = [r for d in new for r in d["runs"]]
    stops = [r["seed"] for r in runs if r["load_stops"]]
    assert stops == [6, 56, 71] and "it stops the robot in 3 of the 80 seeds (6, 56 and 71)" in text
    load = [r for d in _sets(CALIBRATION / "fit-load") for r in d["runs"]]
    load_late = _sets(CALIBRATION / "fit-load", LATE)
    assert sum(r["load_stops"] for r in load) == 9
    assert sum(r["load_stops"] for d in load_late for r in d["runs"]) == 19
    shares = [d["figures"]["load_stops"] for d in load_late]
    assert f"({min(shares):.1f}–{max(shares):.1f} of each of those sets)" in text
    ws = [r["relearn_min"] for r in runs]
    ended = sorted(w for w in ws if w)
    assert (ws.count(0.0), ws.count(None), len(ended)) == (14, 4, 62)
    never = [r["seed"] for r in runs if r["relearn_min"] is None]
    assert never == [6, 28, 49, 71] and [s for s in never if s not in stops] == [28, 49]
    assert f"after {ended[0]:.2f} to {ended[-1]:.2f} minutes" in text
    band = [r["seed"] for r in runs if r["relearn_min"] and abs(r["relearn_min"] / 9 - 1) <= cal.BAND]
    assert band == [3, 35, 36, 46] and "Four seeds (3, 35, 36 and 46) lie within ±30 % of 9 minutes" in text
    old = [cal.within_band(d["residuals"]) for d in _sets(CALIBRATION / "fit-load") + load_late]
    assert old[0] == [] and all(old[1:])
    assert f"(the relearning {_sets(CALIBRATION / 'fit-load')[0]['figures']['relearn_min']:.2f} minutes" in text
    ama = [d["residuals"]["ama_min"] for f in ("fit-20", "fit-load") for d in _sets(CALIBRATION / f)]
    assert all(abs(r) <= cal.BAND for r in ama) and f"({pct(min(ama))} to {pct(max(ama))})" in text


def test_the_load_stop_seeds_the_text_names():
    text = " ".join(DOC.read_text().split("#### Why relearning after the load is a step\n", 1)[1]
                    .split("\n#### ", 1)[0].split())
    stops = lambda folder, names: [r["seed"] for n in names  # noqa: E731
                                   for r in json.loads((folder / n).read_text())["runs"] if r["load_stops"]]
    never = lambda folder, names: [r["seed"] for n in names  # noqa: E731
                                   for r in json.loads((folder / n).read_text())["runs"] if r["relearn_min"] is None]
    moving = {fit: 20 - len(stops(CALIBRATION / fit, SETS[:2])) for fit in ("fit-20", "fit-10")}
    assert f"(the 20-seed refit's, 1.35 without a cornering load, in {moving['fit-20']}; the 10-seed refit's, 1.3, " \
           f"in {moving['fit-10']})" in text
    assert _json("fit-20.json")["world_fields"]["payload_resistance"] == 1.35
    assert _json("fit.json")["world_fields"]["payload_resistance"] == 1  # the preset's
    assert f"0.25) in {20 - len(stops(CALIBRATION, SETS[:2]))} of them" in text
    # the preset: the load stops the robot in seed 6 of 1-40 and in 56 and 71 of the held-out 41-80
    held = tuple(f"seeds-{a}-{a + 9}/timeline-paper-robot.json" for a in (41, 51, 61, 71))
    assert stops(CALIBRATION, SETS) == [6] and "seed 6 only of the 40 seeds its fit saw" in text
    assert stops(CALIBRATION, held) == [56, 71] and "in 2 of the 40 held-out seeds 41–80 (56 and 71)" in text
    assert never(CALIBRATION, SETS) == [6, 28] and never(CALIBRATION, held) == [49, 71]
    assert "W never ends in 6 and in 28" in text and "of seeds 41–80, in 71 and in 49" in text
    # seed 28: no step of the square hit; AMA regressed after the load and is not back by 30 minutes
    sys.path.insert(0, str(ROOT / "bench"))
    import ms_after_load as m
    from tinydsm.config.world import PRESETS, WorldParams

    s28 = m.trace(WorldParams(**PRESETS["paper-robot"]), 28)
    since = m.last_regression(s28, "AMA")
    assert not s28["fell"] and since is not None and s28["f_end"]["AMA"] < s28["thr"]["AMA"]
    assert f"AMA, knocked below f_thr at {since:.2f} minutes of the run, is not back by 30" in text
    # under the load refit's preset (fit-load/): 2, 5 and 18; 6 of 21-40; every never-ending seed one of them
    load = CALIBRATION / "fit-load"
    assert _json("fit-load.json")["world_fields"]["payload_resistance"] == 1.1
    assert _json("fit-load.json")["world_fields"]["push_max_ms"] == 45
    assert stops(load, SETS[:2]) == [2, 5, 18] and len(stops(load, SETS[2:])) == 6
    assert "stopped the robot in seeds 2, 5 and 18 of 1–20 and in 6 of 21–40" in text
    assert set(never(load, SETS)) <= set(stops(load, SETS))
    assert f"({len(never(load, SETS))} of the {len(stops(load, SETS))})" in text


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


def test_the_learners_text_quotes_the_runs():
    """"Learners under both worlds": SA and Q complete every run under the preset, how far apart
    their mean minutes are, and random search's counts."""
    import csv

    with open(RESULTS / "learners_paper_robot" / "runs.csv") as f:
        runs = list(csv.DictReader(f))
    skills = ("AML", "AMA", "ML", "MA", "MS")
    assert all(r[f"learned_min_{s}"] for r in runs if r["learner"] in ("sa", "q") for s in skills)
    text = " ".join(DOC.read_text().split("#### Learners under both worlds\n", 1)[1].split("\n####", 1)[0].split())
    assert "In the calibrated world SA and Q complete every run (10 of 10 at every skill)" in text
    worlds = {w: json.loads((RESULTS / d / "results.json").read_text())["learners"]
              for w, d in (("kind", "learners"), ("paper", "learners_paper_robot"))}

    def mean(world, learner, skill):
        return worlds[world][learner]["skills"][skill]["mean_time_to_f_thr_min"]

    gap = max(abs(mean("paper", "sa", s) - mean("paper", "q", s)) for s in skills)
    assert f"within {gap:.2f} minutes of each other at every skill" in text
    assert mean("paper", "sa", "AML") < mean("paper", "q", "AML")
    assert all(mean("paper", "q", s) < mean("paper", "sa", s) for s in ("AMA", "ML", "MA"))
    sa, q = ({s: f"{mean('paper', n, s):.2f}" for s in skills} for n in ("sa", "q"))
    assert (f"SA is sooner at AML ({sa['AML']} against {q['AML']} minutes), Q at AMA, ML and MA ({q['AMA']}, "
            f"{q['ML']} and {q['MA']} against {sa['AMA']}, {sa['ML']} and {sa['MA']}), and both bring MS to f_thr "
            f"in {(mean('paper', 'sa', 'MS') + mean('paper', 'q', 'MS')) / 2:.1f} minutes on average "
            f"(SA {sa['MS']}, Q {q['MS']})") in text
    assert (f"(SA {mean('kind', 'sa', 'MS'):.2f} → {sa['MS']} minutes, Q {mean('kind', 'q', 'MS'):.2f} → {q['MS']})"
            in text)
    fin = {(w, n): f"{worlds[w][n]['final_mean_fitness']['mean']:.3f}" for w in worlds for n in ("sa", "q", "random")}
    assert (f"({fin['paper', 'sa']} and {fin['paper', 'q']} against {fin['kind', 'sa']} and {fin['kind', 'q']})"
            in text)
    reached = {w: [worlds[w]["random"]["skills"][s]["runs_reaching_f_thr"] for s in skills] for w in worlds}
    assert reached["paper"][4] == reached["kind"][4] == 0
    p, k = reached["paper"], reached["kind"]
    assert (f"Random search reaches AML in {p[0]} of 10 runs here, AMA in {p[1]}, ML in {p[2]} and MA in {p[3]} "
            f"(kind: {k[0]}, {k[1]}, {k[2]} and {k[3]} of 10)") in text
    assert f"Its final mean fitness, {fin['paper', 'random']} against {fin['kind', 'random']}," in text
    assert all(0.97 <= float(fin[w, n]) < 0.98 for w in worlds for n in ("sa", "q")) and "learners' 0.97–0.98" in text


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
    new = [m.trace(preset, s) for s in (3, 7, 10, 49)]
    labels = ["20-seed fit"] * 3 + ["10-seed fit"] * 3 + ["preset"] * 4
    assert rows[2:] == [m.table_rows(label, f) for label, f in zip(labels, old + new)]
    # the earlier fits' seeds are those whose W never ends because MS stays down
    assert all("MS" in f["fell"] and "MS" not in f["back"] and {"ML", "MA"} <= set(f["back"]) for f in old)
    # under the preset none of seeds 1-40 is: 6 is a load stop where MA never comes back, 28 hits no step
    never = [r["seed"] for name in SETS for r in _json(name)["runs"] if r["relearn_min"] is None]
    stops = [r["seed"] for name in SETS for r in _json(name)["runs"] if r["load_stops"]]
    assert never == [6, 28] and stops == [6]
    s6, s28 = m.trace(preset, 6), m.trace(preset, 28)
    assert "MA" in s6["fell"] and "MA" not in s6["back"] and not s28["fell"]
    # of the held-out seeds 41-80, 49 is one (71, the other that never ends, a load stop)
    held = [f"seeds-{a}-{a + 9}/timeline-paper-robot.json" for a in (41, 51, 61, 71)]
    assert [r["seed"] for name in held for r in _json(name)["runs"] if r["relearn_min"] is None] == [49, 71]
    assert [r["seed"] for name in held for r in _json(name)["runs"] if r["load_stops"]] == [56, 71]
    s49 = new[3]
    assert "MS" in s49["fell"] and "MS" not in s49["back"] and {"ML", "MA"} <= set(s49["back"])
    text = " ".join(body.split())
    assert "of its two that never end, in seed 6 the load stops the robot at AMA's forces and MA never comes back, " \
           "and in seed 28 no step of the square is hit" in text
    assert "Of the 40 held-out seeds 41–80 one is: seed 49 (the other that never ends, 71, is a load stop)" in text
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
    # the preset's seeds 3, 7 and 10: the square comes back, W its return after the load
    new, s49 = new[:3], new[3]
    assert all({"ML", "MA", "MS"} <= set(f["back"]) and not f["back_runs"] for f in new)
    ma = [f["back"]["MA"] for f in new]
    ma_old = [f["back"]["MA"] for f in old[:3]]
    assert f"MA is back at {min(ma):.2f}–{max(ma):.2f} minutes of the run (against {min(ma_old):.2f}–" \
           f"{max(ma_old):.2f} under the 20-seed fit's world)" in text
    assert f"at {new[0]['back']['MS']:.2f}, {new[1]['back']['MS']:.2f} and {new[2]['back']['MS']:.2f} minutes" in text
    after = [f["back"]["MS"] - f["back"]["MA"] for f in new]
    assert f"{after[0]:.2f}, {after[1]:.2f} and {after[2]:.2f} minutes after MA" in text
    w = [f["back"]["MS"] - m.LOAD_MIN for f in new]
    timeline = {r["seed"]: r["relearn_min"] for r in _json(SETS[0])["runs"]}
    assert all(math.isclose(x, timeline[s], abs_tol=1e-3) for x, s in zip(w, (3, 7, 10)))
    assert f"W is {w[0]:.2f}, {w[1]:.2f} and {w[2]:.2f} minutes" in text
    assert max(x for x in timeline.values() if x is not None) == timeline[3]  # "the longest that ended"
    # the load refit's preset (fit-load.json): seed 3's square back after failing 18 times
    load3 = m.trace(WorldParams(**_json("fit-load.json")["world_fields"]), 3)
    assert "MS" in load3["back"] and len(load3["back_runs"]) == 18
    assert f"in seed 3 only after failing {len(load3['back_runs'])} times" in text
    # seed 49: AML relearned after ML was, ML regressed in MS's next execution and never came back
    ch = s49["changes"]
    t = lambda e: [x for x, name in ch if name == e]  # noqa: E731
    assert t("learned:ML")[0] < t("regressed:AML")[0] < t("learned:AML")[0] < t("learned:MA")[0]
    assert f"AML, re-assessed at {t('regressed:AML')[0]:.2f} minutes, regressed and was learned again by " \
           f"{t('learned:AML')[0]:.2f}" in text
    last_ms = s49["ms_runs"][-1]
    since = m.last_regression(s49, "ML")
    assert since == last_ms[0] and last_ms[0] > s49["back"]["MA"]
    assert f"In MS's next execution ({since:.2f} minutes, MS {last_ms[1]:.3f}) ML regressed" in text
    ml = m.learning_after(s49, "ML", since)
    assert all(r[2] == 0 for r in ml) and s49["f_end"]["ML"] < s49["thr"]["ML"]
    assert f"its {len(ml)} learning executions from then to 30 minutes (τ {min(r[3] for r in ml):,}–" \
           f"{max(r[3] for r in ml):,} ms) moved the robot {min(r[4] for r in ml):.0f}–{max(r[4] for r in ml):.0f} mm" in text
    assert f"in it on {s49['in_pool']} of its {s49['steps']} steps below f_thr" in text
    ama_since = m.last_regression(s49, "AMA")
    ama = m.learning_after(s49, "AMA", ama_since)
    assert f"AMA regressed as well, at {ama_since:.2f} minutes, and its {len(ama)} learning executions since end " \
           f"at {s49['f_end']['AMA']:.3f}" in text and s49["f_end"]["AMA"] < s49["thr"]["AMA"]
    # why: every candidate at f = 0 accepted, a walk of +-2,000 ms steps that never entered the scoring band
    from tinydsm.config.robot import load_robot
    from tinydsm.model.learners.proposal import half_width
    from tinydsm.model.params import SaParams

    sa, spec = SaParams(), next(s for s in load_robot(None).skills if s.name == "ML")
    assert all(r[5] for r in ml) and f"at f = 0 all {len(ml)} were accepted" in text
    assert f"a quarter of τ's {spec.tau_min_ms}–{spec.tau_max_ms:,} ms range" in text
    half = half_width(spec.tau_min_ms, spec.tau_max_ms, 0, sa.step_gain, sa.step_min)
    assert f"by up to ±{half:,} ms a step" in text
    top = sum(r[3] == spec.tau_max_ms for r in ml)
    assert f"{top} times onto the range's top" in text
    band = m.scoring_taus(preset, 49, "ML", s49["base_forces"]["ML"])
    assert band == list(range(band[0], band[-1] + 1, 50))  # one band
    assert f"only at τ of {band[0]:,}–{band[-1]:,} ms, which the walk never entered: its lowest τ was " \
           f"{min(r[3] for r in ml):,} ms" in text and band[-1] < min(r[3] for r in ml)


def test_the_sections_summary_is_the_seed_tables():
    cal = _bench()
    doc = " ".join(DOC.read_text().split("In short, as measured below:", 1)[1].split("### The fit", 1)[0].split())
    fit = _json("fit.json")
    fig, res = fit["figures"], fit["residuals"]
    assert [k for k, *_ in cal.TARGETS if abs(res[k]) > cal.BAND] == ["relearn_min", "square_mm"]
    assert (f"the relearning ({fig['relearn_min']:.2f} minutes, {pct(res['relearn_min'])}) and the square's "
            f"error ({fig['square_mm']:.1f} mm, {pct(res['square_mm'])}) do not") in doc
    assert round(fig["load_stops"] * 40) == 1 and "the load stops the robot in 1 seed of 40" in doc
    late = cal.aggregate([r for d in _sets(names=LATE) for r in d["runs"]])
    lres = cal.residuals(late)
    assert [k for k, *_ in cal.TARGETS if abs(lres[k]) > cal.BAND] == ["relearn_min"]  # the square: -28 %
    assert (f"(the relearning {late['relearn_min']:.2f} minutes, {pct(lres['relearn_min'])}; the square "
            f"{late['square_mm']:.1f} mm, {pct(lres['square_mm'])})") in doc
    load_late = cal.aggregate([r for d in _sets(CALIBRATION / "fit-load", LATE) for r in d["runs"]])
    assert (f"with a loss of {cal.loss(lres):.3f} against the load refit's "
            f"{cal.loss(cal.residuals(load_late)):.3f} there") in doc
    assert round(load_late["load_stops"] * 40) == 19 and "stopped the robot in 19 of those 40 seeds" in doc
    every = [cal.within_band(d["residuals"]) for d in _sets() + _sets(names=LATE)]
    assert all(every)  # "No set of ten seeds meets every target under it"
    pool = [r for d in _sets() + _sets(names=LATE) for r in d["runs"]]
    shares = [cal.chance(pool[:40]), cal.chance(pool[40:])]
    assert [c["all"] for c in shares] == [0.0, 0.0] and cal.DRAWS == 2000
    assert round(sum(c["relearn_min"] for c in shares) * cal.DRAWS) == 1 and "in 1 of those 4,000" in doc
    load = [r for d in _sets(CALIBRATION / "fit-load") for r in d["runs"]]
    assert round(cal.chance(load)["all"] * 100) == 3 and "seeds 1–40 meet every target 3 times in 100" in doc
    ws = [r["relearn_min"] for r in pool if r["relearn_min"]]
    assert min(ws) < 1 and f"to {max(ws):.2f} minutes over eighty seeds" in doc
    both = [cal.relearn_figure([r[k] for r in pool[a:a + 40]])[0]
            for a in (0, 40) for k in ("relearn_min", "relearn_e_min")]
    assert f"its median over forty is at most {max(both):.2f} minutes under either" in doc


def _joint_cells(fit: dict) -> dict:
    """A fit's joint coordinate at its best point: (payload_resistance, payload_cornering) -> point."""
    seen = {(p["point"]["payload_resistance"], p["point"]["payload_cornering"]): p for p in fit["points"]
            if all(p["point"][k] == v for k, v in fit["best"].items() if k not in fit["joint"][0])}
    assert len(seen) == 60
    return seen


def test_the_joint_grids_are_the_fits_points():
    """The load refit's and the 40-seed fit's grids of payload_resistance x payload_cornering, and what
    the text reads off them."""
    cal, text = _bench(), section_text("### The fit")
    load, forty = _json("fit-load.json"), _json("fit.json")
    for fit, stop_floor in ((load, 0.7), (forty, 0.55)):
        assert fit["joint"] == [["payload_resistance", "payload_cornering"]]
        assert cal.joint_table(fit) in DOC.read_text()
        fig = {k: p["figures"] for k, p in _joint_cells(fit).items()}
        intact = [f["relearn_min"] for f in fig.values() if f["load_stops"] <= 0.15]
        assert f"the median W is {min(intact):.2f}–{max(intact):.2f} minutes" in text
        assert max(intact) == fit["figures"]["relearn_min"]  # "the refit's point has the longest"
        longer = [f for f in fig.values() if (f["relearn_min"] or 0) > max(intact)]
        assert min(f["load_stops"] for f in longer) == stop_floor
    assert "load_stops of 0.70 or more" in text and "load_stops of 0.55 or more" in text
    cells = _joint_cells(load)
    alone = [cells[(1.35, k)]["loss"] for k in load["search"]["payload_cornering"]]
    assert alone[0] == min(alone) == _json("fit-20.json")["loss"]  # "every value above 0 raises the loss"
    assert load["points"][0]["loss"] == _json("fit-20.json")["loss"]
    assert f"(loss {_json('fit-20.json')['loss']:.3f} → {load['loss']:.3f})" in text
    assert round(cells[(1.2, 0.25)]["figures"]["load_stops"] * 20) == 11 and "1.2 stops the robot in 11 of 20" in text


def test_the_40_seed_refit_is_judged_on_seeds_it_never_saw():
    cal, text = _bench(), section_text("### The fit")
    load, forty = _json("fit-load.json"), _json("fit.json")
    assert forty["points"][0]["point"]["push_max_ms"] == 45.0 and max(load["search"]["push_max_ms"]) == 45.0
    assert max(load["search"]["overhead_ms"]) == load["best"]["overhead_ms"] == forty["best"]["overhead_ms"]
    assert forty["search"]["push_max_ms"][-3:] == [55.0, 65.0, 80.0]
    assert forty["search"]["overhead_ms"][-3:] == [2000.0, 2250.0, 2500.0]
    old_early = cal.aggregate([r for d in _sets(CALIBRATION / "fit-load") for r in d["runs"]])
    assert cal.loss(cal.residuals(old_early)) == forty["points"][0]["loss"]  # the same point, the same seeds
    loss = lambda folder: cal.loss(cal.residuals(cal.aggregate(  # noqa: E731
        [r for d in _sets(folder, LATE) for r in d["runs"]])))
    assert loss(CALIBRATION) < loss(CALIBRATION / "fit-load")  # the rule it became the preset by
    assert (f"scored a loss of {loss(CALIBRATION / 'fit-load'):.3f} there against "
            f"{forty['points'][0]['loss']:.3f} on seeds 1–40") in text
    assert round(load["figures"]["load_stops"] * 20) == 3 and "against 3 of its twenty fitted" in text
    assert (f"(loss on seeds 1–40 {forty['points'][0]['loss']:.3f} → {forty['loss']:.3f}; on seeds 41–80 "
            f"{loss(CALIBRATION / 'fit-load'):.3f} → {loss(CALIBRATION):.3f})") in text
    moved = {k: (load["world_fields"][k], v) for k, v in forty["world_fields"].items() if load["world_fields"][k] != v}
    assert moved == {"push_max_ms": (45.0, 20.0), "payload_resistance": (1.1, 1.0)}


def test_the_push_line_is_the_fits_points():
    fit = _json("fit.json")
    seen = {tuple(sorted(p["point"].items())): p for p in fit["points"]}
    rows = tables("### The fit")[3]
    grid = fit["search"]["push_max_ms"]
    assert "| push_max_ms | " + " | ".join(f"{v:g}" for v in grid) + " |" in DOC.read_text()
    pts = [seen[tuple(sorted({**fit["best"], "push_max_ms": v}.items()))] for v in grid]
    f = [p["figures"] for p in pts]
    assert rows[0] == ["loss"] + [f"{p['loss']:.3f}" for p in pts]
    assert rows[1] == ["relearn_min (median seed)"] + [f"{x['relearn_min']:.2f}" for x in f]
    assert rows[2] == ["square_mm"] + [f"{x['square_mm']:.1f}" for x in f]
    assert rows[3] == ["load_stops (share of seeds)"] + [f"{x['load_stops']:.2f}" for x in f]
    text = section_text("### The fit")
    ws = [x["relearn_min"] for x in f]
    assert max(ws) == f[grid.index(fit["best"]["push_max_ms"])]["relearn_min"]
    assert f"moves between {min(ws):.2f} and {max(ws):.2f} minutes" in text
    sq = {v: x["square_mm"] for v, x in zip(grid, f)}
    assert min(v for v in grid if sq[v] > 6) == 55.0 and all(sq[v] > 6 for v in grid if v >= 55)
    assert f"only from 55 ms on ({sq[55.0]:.1f} mm)" in text


def test_the_trace_of_a_cornering_load_that_stops_ama():
    """The Fit's example in the load refit's world: seed 4 with payload_resistance 1.3 and
    payload_cornering 1, measured again."""
    from tinydsm.config.experiment import Event, ExperimentConfig
    from tinydsm.experiments.development import Development
    from tinydsm.model.fixed import q16_to_float

    cal, text = _bench(), section_text("### The fit")
    world = {**_json("fit-load.json")["world_fields"], "payload_resistance": 1.3, "payload_cornering": 1.0}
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


def _pool(folder, names) -> list[dict]:
    return [r for d in _sets(folder, names) for r in d["runs"]]


def test_a_set_of_ten_drawn_from_ten_is_that_set():
    """chance over exactly ten seeds draws that one set every time: its shares are the set's verdicts."""
    cal = _bench()
    for d in _sets(CALIBRATION / "fit-load")[:1] + _sets(names=LATE)[:1]:
        out = cal.within_band(d["residuals"])
        share = cal.chance(d["runs"])
        assert share == {k: float(k not in out) for k, *_ in cal.TARGETS} | {"all": float(not out)}


def test_the_chance_table_is_the_pools_drawn_again():
    cal = _bench()
    text = section_text("### How likely ten seeds meet the band")
    kind = [n.replace("paper-robot", "kind") for n in SETS]
    columns = [("kind, 1–40", _pool(CALIBRATION, kind)), ("10-seed fit, 1–40", _pool(CALIBRATION / "fit-10", SETS)),
               ("20-seed fit, 1–40", _pool(CALIBRATION / "fit-20", SETS)),
               ("load refit, 1–40", _pool(CALIBRATION / "fit-load", SETS)),
               ("load refit, 41–80", _pool(CALIBRATION / "fit-load", LATE)),
               ("40-seed fit, 1–40", _pool(CALIBRATION, SETS)), ("40-seed fit, 41–80", _pool(CALIBRATION, LATE))]
    assert all(len(runs) == 40 for _, runs in columns)
    assert cal.chance_table(columns) in DOC.read_text()
    c = {label: cal.chance(runs) for label, runs in columns}
    fits = [k for k in c if "fit" in k]
    assert max(c[k]["all"] for k in fits) == c["load refit, 1–40"]["all"]
    assert round(c["load refit, 1–40"]["all"], 2) == 0.03 and "at best 3 in 100" in text
    assert c["40-seed fit, 1–40"]["all"] == c["40-seed fit, 41–80"]["all"] == 0.0 and "none of the 4,000" in text
    assert round(max(c[k]["relearn_min"] for k in fits), 2) == 0.08
    assert round((c["40-seed fit, 1–40"]["relearn_min"] + c["40-seed fit, 41–80"]["relearn_min"]) * cal.DRAWS) == 1
    sq = [v["square_mm"] for v in c.values()]
    assert f"({min(sq):.2f}–{max(sq):.2f})" in text
    old, new = c["load refit, 1–40"], c["load refit, 41–80"]
    assert (f"falls from {old['ama_min']:.2f} and {old['ama_interactions']:.2f} to {new['ama_min']:.2f} and "
            f"{new['ama_interactions']:.2f}") in text
    lo = lambda label: cal.loss(cal.residuals(cal.aggregate(dict(columns)[label])))  # noqa: E731
    assert round(lo("load refit, 41–80") / lo("load refit, 1–40")) == 2  # "its pool's loss doubles"
    forty = [c["40-seed fit, 1–40"][k] for k in ("ama_min", "ama_interactions", "basics_min")] + [
        c["40-seed fit, 41–80"][k] for k in ("ama_min", "ama_interactions", "basics_min")]
    kinds = [c["kind, 1–40"][k] for k in ("ama_min", "ama_interactions", "basics_min")]
    assert f"in {min(forty):.2f}–{max(forty):.2f} of the sets under the" in text
    assert f"and in {min(kinds):.2f}–{max(kinds):.2f} under the kind world" in text


def test_the_readings_table_is_the_presets_runs():
    cal = _bench()
    text = section_text("### Two readings of W")
    datas = _sets() + _sets(names=LATE)
    assert cal.readings_table([("preset", d) for d in datas]) in DOC.read_text()
    med = lambda d, k: cal.relearn_figure([r[k] for r in d["runs"]])[0]  # noqa: E731
    diff = [(d["seeds"][0], med(d, "relearn_e_min") - med(d, "relearn_min")) for d in datas]
    longer = [x for _, x in diff if x > 0]
    assert len(longer) == 7 and [a for a, x in diff if x <= 0] == [31]
    assert f"on seven of the eight sets, by {min(longer):.2f}–{max(longer):.2f}" in text
    assert f"(on seeds 31–40 {-dict(diff)[31]:.2f} minutes shorter)" in text
    top = max(max(med(d, "relearn_min"), med(d, "relearn_e_min")) for d in datas)
    assert f"at most {top:.2f} minutes on a set" in text


@pytest.mark.parametrize("mode, column, says", [
    ("chance", "no-label", "must be LABEL=JSON"),
    ("chance", "a=/nonexistent/timeline.json", "cannot be read as a measured JSON"),
    ("chance", "a=README.md", "cannot be read as a measured JSON"),
    ("chance", "a=docs/results/calibration/fit.json", "has no runs"),
    ("readings", "a=docs/results/calibration/fit-20/timeline-paper-robot.json", "has no experience reading of W"),
    ("seeds", "a=/nonexistent/timeline.json", "cannot be read as a measured JSON")])
def test_a_bad_column_is_refused_in_one_line(mode, column, says, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    with pytest.raises(SystemExit) as e:
        _bench().main([mode, column])
    err = capsys.readouterr().err
    assert e.value.code == 2 and says in err and len(err.strip().splitlines()) == 1, err


#: Bad arguments and JSONs of every mode that reads one: ``{bad}`` is a JSON object of none of
#: the calibration's kinds, ``{broken}`` no JSON at all, ``{none}`` a file that does not exist.
BAD_INPUT = [
    (["measure", "--seeds", "0"], "argument --seeds: '0' is not a positive integer"),
    (["measure", "--seeds", "x"], "argument --seeds: 'x' is not a positive integer"),
    (["measure", "--workers", "0"], "argument --workers: '0' is not a positive integer"),
    (["measure", "--first-seed", "-1"], "argument --first-seed: '-1' is not a seed"),
    (["search", "--passes", "0"], "argument --passes: '0' is not a positive integer"),
    (["measure", "--assessment", "bogus=1"], "--assessment 'bogus=1': must be KEY=INTEGER"),
    (["measure", "--fit", "{none}"], "{none}: cannot be read as a fit.json that `search` wrote"),
    (["measure", "--fit", "{broken}"], "{broken}: cannot be read as a fit.json that `search` wrote"),
    (["measure", "--fit", "docs/results/calibration/timeline-paper-robot.json"], "has no search: not a fit.json"),
    (["measure", "--fit", "{badworld}"], "{badworld}: world_fields: world.mass_g must be in [1, 5000]"),
    (["measure", "--fit", "{rough}", "--world", "stall_force_mn=20"],
     "--world stall_force_mn=20: world.rolling_resistance leaves the motors at full duty 20.00 mN"),
    (["search", "--start-fit", "{none}"], "{none}: cannot be read as a fit.json"),
    (["profile", "--fit", "{bad}"], "{bad}: has no seeds: not a fit.json"),
    (["lines", "--fit", "{none}"], "{none}: cannot be read as a fit.json"),
    (["lines", "--profile", "{bad}"], "{bad}: has no seeds: not a profile.json"),
    (["lines", "--fit", "docs/results/calibration/fit-20.json"], "was measured through the best point of"),
    (["lines", "--line", "payload_drag"], "--line payload_drag: is not a parameter docs/results/calibration/fit.json"),
    (["grid", "--fit", "docs/results/calibration/fit-20.json"], "has no joint: not a fit.json"),
    (["check", "--json", "{none}"], "{none}: cannot be read as a measured JSON"),
    (["check", "--json", "docs/results/calibration/fit.json"], "has no runs: not a measured JSON"),
    (["table", "--folder", "{dir}"], "timeline-kind.json: cannot be read as a measured JSON"),
    (["options", "{bad}"], "{bad}: has no runs: not a measured JSON"),
    (["options", "{runless}"], "{runless}: runs[0] has no seed: not a measured JSON"),
    (["seeds", "a={runless}"], "{runless}: runs[0] has no seed: not a measured JSON"),
    (["seeds", "a="], "column 'a=': must be LABEL=JSON"),
    (["readings", "a={bad}"], "{bad}: has no runs"),
    (["relearning", "a={runless}"], "runs[0] has no seed"),
    (["chance", "a={broken}"], "{broken}: cannot be read as a measured JSON"),
    (["measure", "--out", "{broken}"], "--out = '{broken}': exists and is not a folder"),
    (["search", "--out", "{broken}/x"], "{broken} is a file, not a folder"),
    (["profile", "--first-seed", "41", "--out", "{broken}"], "exists and is not a folder"),
]


@pytest.mark.parametrize("argv, says", BAD_INPUT)
def test_a_bad_argument_or_json_is_refused_in_one_line(argv, says, capsys, monkeypatch, tmp_path):
    """Every mode, with what it reads: one line naming the argument or the file, exit status 2,
    before any run and with nothing written."""
    monkeypatch.chdir(ROOT)
    files = {"bad": tmp_path / "bad.json", "broken": tmp_path / "broken.json", "none": tmp_path / "none.json",
             "runless": tmp_path / "runless.json", "badworld": tmp_path / "badworld.json", "dir": tmp_path,
             "rough": tmp_path / "rough.json"}
    files["bad"].write_text('{"runs": 3}')
    files["broken"].write_text("{")
    measured = _json("timeline-paper-robot.json")
    files["runless"].write_text(json.dumps({**measured, "runs": [{"ama_min": 1.0}] * len(measured["seeds"])}))
    fit = _json("fit.json")
    files["badworld"].write_text(json.dumps({**fit, "world_fields": {**fit["world_fields"], "mass_g": -1.0}}))
    files["rough"].write_text(json.dumps({**fit, "world_fields": {**fit["world_fields"], "rolling_resistance": 0.03}}))
    out = tmp_path / "out"
    names = {k: str(v) for k, v in files.items()}
    argv = [a.format(**names) for a in argv]
    if argv[0] in ("measure", "search", "profile") and "--out" not in argv:
        argv += ["--out", str(out)]
    with pytest.raises(SystemExit) as e:
        _bench().main(argv)
    err = capsys.readouterr().err
    assert e.value.code == 2 and says.format(**names) in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


def test_chance_needs_ten_runs(capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    one = json.loads((CALIBRATION / "timeline-paper-robot.json").read_text())["runs"][:1]
    cal = _bench()
    monkeypatch.setattr(cal, "read_measured", lambda path: {"runs": one})
    with pytest.raises(SystemExit) as e:
        cal.main(["chance", "a=x.json"])
    assert e.value.code == 2 and "has 1 run(s); a set of ten seeds needs at least 10" in capsys.readouterr().err


def test_tinydsm_adapt_reads_w_as_the_calibration_does():
    """`tinydsm adapt`'s segment W, both readings, per seed: the calibration's own on the same runs
    (the preset, +380 g at 6.5 min, 30 minutes, seeds 1-10), and its summary line from its JSON."""
    cal = _bench()
    adapt = json.loads((RESULTS / "adapt_paper_robot_30min" / "results.json").read_text())["runs"]
    timeline = _json("timeline-paper-robot.json")["runs"]
    assert [r["seed"] for r in adapt] == [r["seed"] for r in timeline] == list(range(1, 11))
    assert [(r["w_min"], r["w_experience_min"]) for r in adapt] == [
        (r["relearn_min"], r["relearn_e_min"]) for r in timeline]
    for folder in sorted(RESULTS.glob("adapt*")):
        runs = json.loads((folder / "results.json").read_text())["runs"]
        line = next(ln for ln in (folder / "summary.md").read_text().splitlines() if ln.startswith("Segment W"))
        assert (f"{cal.w_cell([r['w_min'] for r in runs])} until every skill hit is back at f_thr; "
                f"{cal.w_cell([r['w_experience_min'] for r in runs])} until the experience E_t") in line, folder
    kind = json.loads((RESULTS / "adapt" / "results.json").read_text())["runs"]
    text = section_text("## Adaptation (Sec. V-B, Fig. ex_adaption)")
    med = [cal.relearn_figure([r[k] for r in kind])[0] for k in ("w_min", "w_experience_min")]
    assert (f"the median seed's W is {med[0]:.2f} minutes until every skill hit is back at f_thr, and {med[1]:.2f} "
            "minutes until the experience E_t is") in text
    assert all(r["w_min"] and r["w_experience_min"] for r in kind)  # "in no seed is W 0, and in every one it ends"


def _line(fit: dict, points: list[dict], name: str) -> list[dict]:
    seen = {tuple(sorted(p["point"].items())): p for p in points}
    return [seen[tuple(sorted({**fit["best"], name: v}.items()))] for v in fit["search"][name]]


def test_the_fits_lines_on_new_seeds_are_the_profiles_points():
    cal = _bench()
    fit, prof = _json("fit.json"), _json("profile/profile.json")
    heading = "### The fit's lines on seeds it never saw"
    doc = section(heading)
    # held out: no seed of the profile is one the fit saw, and it is the fit's best it went through
    assert prof["best"] == fit["best"] and prof["fit_seeds"] == fit["seeds"]
    assert not set(prof["seeds"]) & set(fit["seeds"]) and prof["seeds"] == list(range(41, 81))
    assert cal.lines_table(fit, prof) in doc
    assert cal.line_table(fit, prof, "push_max_ms") in doc
    assert [tuple(sorted(p.items())) for p in cal.profile_points(fit)] == \
        [tuple(sorted(p["point"].items())) for p in prof["points"]]
    c = prof["cost"]
    text = section_text(heading)
    assert f"{c['points']} points × {len(prof['seeds'])} seeds, {c['cpu_s']:.0f} CPU-s, {c['wall_s'] / 60:.1f} min" in text

    # six of eight lowest at the fit's value; the push's and the rolling load's elsewhere
    lowest = {n: min(_line(fit, prof["points"], n), key=lambda p: p["loss"])["point"][n] for n in fit["search"]}
    off = {n: v for n, v in lowest.items() if v != fit["best"][n]}
    assert off == {"push_max_ms": 25.0, "payload_resistance": 1.2} and len(lowest) == 8

    push_in, push_out = (_line(fit, pts, "push_max_ms") for pts in (fit["points"], prof["points"]))
    grid = fit["search"]["push_max_ms"]
    steps = [max(abs(a["loss"] - b["loss"]) for a, b in zip(line, line[1:])) for line in (push_in, push_out)]
    assert f"by up to {steps[0]:.2f} between neighbouring pushes on seeds 1–40 and up to {steps[1]:.2f}" in text
    rank = [sorted(grid, key=lambda v: line[grid.index(v)]["loss"]) for line in (push_in, push_out)]
    assert rank[0].index(55.0) == 1 and rank[1].index(55.0) == 2
    assert rank[1][0] == 25.0 and rank[0][-1] == 25.0
    best = grid.index(fit["best"]["push_max_ms"])
    assert all(abs(line[k]["loss"] - line[best]["loss"]) < 0.6 for line in (push_in, push_out) for k in range(len(grid)))

    rolling = _line(fit, prof["points"], "payload_resistance")
    assert "(" + ", ".join(f"{p['loss']:.3f}" for p in rolling[:3]) + ")" in text
    assert ", ".join(f"{p['figures']['load_stops']:.2f}" for p in rolling[:2]) + \
        f" and {rolling[2]['figures']['load_stops']:.2f} of the seeds" in text
    later = rolling[4:]  # from 1.35 on
    assert fit["search"]["payload_resistance"][4] == 1.35
    assert min(p["figures"]["load_stops"] for p in later) == 0.675
    ended = [(v, p["figures"]["relearn_min"]) for v, p in zip(fit["search"]["payload_resistance"][4:], later)
             if p["figures"]["relearn_min"] is not None]
    assert len(ended) == 1 and ended[0][0] == 1.6 and f"except at 1.6 ({ended[0][1]:.2f}" in text

    kept = [p["figures"] for p in prof["points"] if p["figures"]["load_stops"] <= 0.20]
    ws = [f["relearn_min"] for f in kept]
    assert None not in ws
    assert f"At the {len(kept)} points" in text and f"the median W is {min(ws):.2f}–{max(ws):.2f} minutes" in text
    longer = [p["figures"]["load_stops"] for p in prof["points"]
              if p["figures"]["relearn_min"] is None or p["figures"]["relearn_min"] > max(ws)]
    assert f"has load_stops of {min(longer):.2f} or more" in text


def test_a_profile_on_the_fits_own_seeds_is_refused(capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(ROOT)
    with pytest.raises(SystemExit) as e:
        _bench().main(["profile", "--first-seed", "38", "--seeds", "5", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert e.value.code == 2 and "overlaps the seeds 1-40 the fit saw" in err and len(err.strip().splitlines()) == 1
    assert not any(tmp_path.iterdir())


def test_the_drag_refit_and_the_pure_slowdown_are_the_jsons():
    cal = _bench()
    heading = "### A load that only slows the robot, and a refit with it"
    doc, text = section(heading), section_text(heading)
    sets = [f"{a}-{a + 9}" for a in range(11, 80, 10)]
    runs = lambda names: [r for n in names for r in _json(n)["runs"]]  # noqa: E731
    preset_in = runs(["timeline-paper-robot.json"] + [f"seeds-{s}/timeline-paper-robot.json" for s in sets[:3]])
    preset_out = runs([f"seeds-{s}/timeline-paper-robot.json" for s in sets[3:]])
    drag_in, drag_out = (_json(f"fit-drag/{p}timeline-paper-robot.json")["runs"] for p in ("", "seeds-41-80/"))
    grid = (0, 0.25, 0.5, 0.75, 1)
    slow = [_json(f"slowdown/drag-{d:g}/timeline-paper-robot.json") for d in grid]
    for d, data in zip(grid, slow):  # the preset with the drag alone
        assert data["world"] == {"payload_resistance": 0.0, "payload_cornering": 0.0, "payload_drag": float(d)}
        assert data["seeds"] == list(range(1, 41))
    columns = [("40-seed fit (the preset)", preset_in), ("40-seed fit (the preset)", preset_out),
               ("drag refit", drag_in), ("drag refit", drag_out)]
    columns += [(f"the preset, payload_drag {d:g}, no rolling or cornering load", data["runs"]) for d, data in zip(grid, slow)]
    assert cal.relearning_table(columns) in doc

    ws = [cal.relearn_figure([r["relearn_min"] for r in data["runs"]])[0] for data in slow]
    assert ws == sorted(ws) and f"the median W is {ws[-1]:.2f} minutes; from 0 to 1 it grows from {ws[0]:.2f}" in text
    assert all(r["load_stops"] is False for data in slow for r in data["runs"])

    fit = _json("fit-drag.json")
    c = fit["cost"]
    assert f"{c['points']} points × {len(fit['seeds'])} seeds, {c['cpu_s']:,.0f} CPU-s, {c['wall_s'] / 60:.1f} min" in text
    assert fit["search"]["payload_drag"] == list(grid) and fit["joint"] == [["payload_cornering", "payload_drag"]]
    start = {**{k: v[0] for k, v in fit["search"].items()}, **cal.PRESETS["paper-robot"]}
    moved = {k: (start[k], v) for k, v in fit["best"].items() if v != start.get(k)}
    assert moved == {"gain_right": (0.88, 0.84), "push_max_ms": (20.0, 30.0), "payload_cornering": (0.25, 0.0),
                     "payload_drag": (0.0, 1.0)}
    assert _json("fit-drag/timeline-paper-robot.json")["figures"] == fit["figures"]  # measure agrees with the search
    w = fit["figures"]["relearn_min"]
    assert f"loss is {fit['loss']:.3f} against {_json('fit.json')['loss']:.3f}, with a median W of {w:.2f} minutes ({pct(w / 9 - 1)})" in text
    held = _json("fit-drag/seeds-41-80/timeline-paper-robot.json")
    assert held["figures"]["relearn_min"] is None and "the median seed never relearns" in text
    assert f"stops the robot in {held['figures']['load_stops']:.2f} of the seeds, and the loss is {cal.loss(held['residuals']):.3f}" in text
    assert f"{sum(r['relearn_min'] is None for r in drag_in)} of those 40 seeds never relearn" in text
    odds = [cal.chance(r) for r in (drag_in, drag_out)]
    assert (f"meets the relearning's band in {odds[0]['relearn_min']:.2f} of the draws and every band in "
            f"{odds[0]['all']:.2f}; of its seeds 41–80, in {odds[1]['relearn_min']:.2f} and {odds[1]['all']:.2f}") in text

    assert cal.joint_table(fit) in doc
    cells = [p["figures"] for p in fit["points"]
             if all(p["point"][k] == v for k, v in fit["best"].items() if k not in ("payload_cornering", "payload_drag"))]
    assert len(cells) == 25
    short = max(f["relearn_min"] for f in cells if f["load_stops"] <= 0.25)
    longer = [f["load_stops"] for f in cells if f["relearn_min"] is None or f["relearn_min"] > short]
    assert f"at most 0.25 of the seeds the median W is at most {short:.2f} minutes" in text
    assert f"every cell with a longer one has load_stops of {min(longer):.2f} or more" in text


@pytest.mark.parametrize("option, value, says", [
    ("--world", "payload_drag=2", "world.payload_drag must be in [0, 1], got 2.0"),
    ("--world", "bogus=1", "must be KEY=NUMBER, KEY one of WorldParams' fields"),
    ("--world", "payload_drag=x", "must be KEY=NUMBER"),
    ("--sa", "step_gain=2", "learner.sa.step_gain = 2.0: must be in (0, 1]"),
    ("--sa", "bogus=1", "must be KEY=NUMBER, KEY one of SaParams' fields"),
    ("--sa", "step_gain=nan", "must be KEY=NUMBER")])
def test_a_bad_world_field_or_sa_key_is_refused_before_any_run(option, value, says, capsys, tmp_path):
    with pytest.raises(SystemExit) as e:
        _bench().main(["measure", "--seeds", "1", option, value, "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert e.value.code == 2 and says in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "out").exists()


def test_the_relearning_against_sa_s_gain_is_the_jsons():
    cal = _bench()
    heading = "### The relearning against SA's proposal gain"
    doc, text = section(heading), section_text(heading)
    gains = (0.1, 0.15, 0.2, 0.25, 0.3, 0.4)
    data = [_json(f"sa-gain/step_gain-{g:g}/timeline-paper-robot.json") for g in gains]
    for g, d in zip(gains, data):  # the preset's world, the built-in robot but for its gain
        assert d["sa"] == {"step_gain": g} and d["world_fields"] == cal.PRESETS["paper-robot"]
        assert d["seeds"] == list(range(1, 41)) and d["assessment"] == {}
    assert cal.seeds_table([(f"SA gain {g:g}", d) for g, d in zip(gains, data)]) in doc
    preset = [r for n in ["timeline-paper-robot.json"] + [f"seeds-{s}-{s + 9}/timeline-paper-robot.json"
                                                           for s in (11, 21, 31)] for r in _json(n)["runs"]]
    assert data[gains.index(0.25)]["runs"] == sorted(preset, key=lambda r: r["seed"])  # the gain is the built-in one

    w = {g: d["figures"]["relearn_min"] for g, d in zip(gains, data)}
    assert max(w, key=w.get) == 0.25 and f"longest at the built-in gain 0.25 ({w[0.25]:.2f} minutes)" in text
    assert all(abs(v / 9 - 1) > cal.BAND for v in w.values())
    ratio = {g: d["figures"]["relearn_min"] / d["figures"]["basics_min"] for g, d in zip(gains, data)}
    assert (f"{ratio[0.25]:.2f} of the basics' time at 0.25, {ratio[0.2]:.2f} at 0.2 and {ratio[0.15]:.2f} at 0.15, "
            f"and {ratio[0.3]:.2f} at 0.3 and {ratio[0.4]:.2f} at 0.4") in text
    slowest = data[0]["runs"]
    assert data[0]["figures"]["basics_min"] == 15.0
    assert not any(r["basics_min"] is not None and r["basics_min"] <= 6.5 for r in slowest)
    assert f"in {sum(r['relearn_min'] == 0 for r in slowest)} of the 40 seeds the load hits nothing" in text

