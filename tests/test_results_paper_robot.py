"""docs/results.md, "The other experiments under both worlds": every cell of its tables as the
JSON of the kind world's folder (docs/results/<experiment>) and the paper-robot world's
(docs/results/<experiment>_paper_robot) holds it."""

from __future__ import annotations

import json
import math
import statistics
import sys
from pathlib import Path

import pytest

from tests.results_doc import tables

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
DOC = ROOT / "docs" / "results.md"
WORLDS = ("kind", "paper-robot")


def load(experiment: str, world: str) -> dict:
    """``world`` "kind", "paper-robot", or "paper-robot, N seeds" for a folder ending in _N."""
    folder = experiment if world == "kind" else f"{experiment}_paper_robot"
    if world.endswith(" seeds"):
        folder += "_" + world.split(", ")[1].split()[0]
    return json.loads((RESULTS / folder / "results.json").read_text())


def table(heading: str) -> list[list[str]]:
    """The rows of the first table under ``heading``, cells stripped."""
    lines = DOC.read_text().split(heading + "\n", 1)[1].splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("|"))
    end = next((i for i in range(start, len(lines)) if not lines[i].startswith("|")), len(lines))
    return [[c.strip() for c in ln.strip().strip("|").split("|")] for ln in lines[start + 2:end]]


def minutes(v: float | None) -> str:
    return "—" if v is None else f"{v:.2f}"


def learners_rows() -> list[list[str]]:
    rows = []
    for name in ("sa", "q", "random"):
        for world in WORLDS:
            data = load("learners", world)
            res = data["learners"][name]
            f = res["final_mean_fitness"]
            skills = [f"{minutes(s['mean_time_to_f_thr_min'])} ({s['runs_reaching_f_thr']}/{data['seeds']})"
                      for s in res["skills"].values()]
            rows.append([name, world, f"{f['mean']:.3f}", f"{f['min']:.3f}–{f['max']:.3f}", *skills])
    return rows


def adapt_rows(experiment: str, worlds: tuple[str, ...]) -> list[list[str]]:
    rows = []
    names = list(load(experiment, worlds[0])["runs"][0]["skills"])
    for name in names:
        for world in worlds:
            runs = [r["skills"][name] for r in load(experiment, world)["runs"]]
            drops = [a["drop"] for a in runs if a["drop"] is not None]
            fell = sum(a["fell_below_threshold"] for a in runs)
            rel = [a["relearn_min"] for a in runs if a["relearn_min"] is not None]
            rows.append([name, world, f"{statistics.fmean(drops):.3f}", f"{fell}/{len(runs)}",
                         minutes(statistics.fmean(rel)) if rel else "—", f"{len(rel)}/{fell}"])
    return rows


def square_rows() -> list[list[str]]:
    rows = []
    for world in WORLDS:
        data = load("square", world)
        errs = [r["error_mm"] for r in data["runs"]]
        rows.append([world, str(data["seed"]), f"{data['mean_error_mm']:.2f}", f"{min(errs):.2f}–{max(errs):.2f}",
                     f"{statistics.fmean(r['camera_error_mm'] for r in data['runs']):.2f}"])
    return rows


def envelope_rows() -> list[list[str]]:
    kind, paper = load("envelope", "kind"), load("envelope", "paper-robot")
    by_label = {s["label"]: s for s in kind["settings"]}
    rows = []
    for p in paper["settings"]:
        k = by_label[p["label"]]
        rows.append([p["label"]] + [f"{a:.1f} → {b:.1f}" for a, b in (
            (k["complete_by_early"], p["complete_by_early"]), (k["complete_by_end"], p["complete_by_end"]))]
                    + [f"{minutes(k['median_min'])} → {minutes(p['median_min'])}",
                       f"{k['regressions_per_run']:.0f} → {p['regressions_per_run']:.0f}"])
    return rows


@pytest.mark.parametrize("heading, expected", [
    ("#### Learners under both worlds", learners_rows),
    ("#### Adaptation under both worlds", lambda: adapt_rows("adapt", WORLDS)),
    ("#### Adaptation under the preset, 20 seeds", lambda: adapt_rows("adapt", ("paper-robot, 20 seeds",))),
    ("#### The square under both worlds", square_rows),
    ("#### The envelope under both worlds", envelope_rows)])
def test_docs_results_quote_both_worlds(heading, expected):
    assert table(heading) == expected()


def test_the_paper_robot_folders_ran_the_kind_commands_under_the_preset():
    """Same seeds, minutes and load as the kind world's folders (the envelope's summary names its config)."""
    assert "--config paper-robot.toml" in (RESULTS / "envelope_paper_robot" / "summary.md").read_text()
    for experiment, keys in (("learners", ("seeds", "first_seed", "minutes")), ("square", ("seed", "minutes")),
                             ("envelope", ("seeds", "first_seed", "minutes"))):
        kind, paper = load(experiment, "kind"), load(experiment, "paper-robot")
        assert [kind[k] for k in keys] == [paper[k] for k in keys], experiment
    kind, paper = load("adapt", "kind"), load("adapt", "paper-robot")
    assert [r["seed"] for r in kind["runs"]] == [r["seed"] for r in paper["runs"]]
    assert (kind["at_min"], kind["grams"]) == (paper["at_min"], paper["grams"])


def test_the_20_seed_text_quotes_the_runs():
    """"Adaptation under the preset, 20 seeds": the counts its text quotes, the seeds whose skill
    stayed down, and the 30-minute run's seeds that never end (the calibration's timelines)."""
    text = " ".join(DOC.read_text().split("#### Adaptation under the preset, 20 seeds\n", 1)[1]
                    .split("\n#### ", 1)[0].split())
    runs = load("adapt", "paper-robot, 20 seeds")["runs"]

    def counts(name: str) -> tuple[int, int, float]:
        a = [r["skills"][name] for r in runs if r["skills"][name]["fell_below_threshold"]]
        rel = [x["relearn_min"] for x in a if x["relearn_min"] is not None]
        return len(a), len(rel), statistics.fmean(rel)

    (ml, ml_back, ml_min), (ma, ma_back, ma_min), (ms, ms_back, ms_min) = map(counts, ("ML", "MA", "MS"))
    assert ml == ma and f"ML and MA in {ml} of 20 runs, MS in {ms}," in text
    kind = {r[0]: r[2].split("/")[0] for r in tables("## Adaptation (Sec. V-B, Fig. ex_adaption)", "\n## ")[1]}
    assert f"against {kind['ML']}, {kind['MA']} and {kind['MS']} of 20 in the kind world's 20 seeds above" in text
    assert f"AML in {counts('AML')[0]} of 20, AMA in {counts('AMA')[0]}" in text
    assert f"ML comes back every time ({ml_back} of {ml}, in {ml_min:.2f} minutes on average)" in text and ml == ml_back
    assert f"MA in {ma_back} of {ma} ({ma_min:.2f} minutes) and the square, MS, in {ms_back} of {ms} " \
           f"({ms_min:.2f} minutes)" in text
    down = {n: [r["seed"] for r in runs if r["skills"][n]["fell_below_threshold"] and r["skills"][n]["relearn_min"]
                is None] for n in ("AML", "AMA", "ML", "MA", "MS")}
    assert down == {"AML": [], "AMA": [], "ML": [], "MA": [6], "MS": [6]}
    assert "load is MA and MS in seed 6." in text
    long = json.loads((RESULTS / "adapt_paper_robot_30min" / "results.json").read_text())["runs"]
    never = {r["seed"]: [n for n, a in r["skills"].items() if a["fell_below_threshold"] and a["relearn_min"] is None]
             for r in long}
    assert {s: n for s, n in never.items() if n} == {6: ["MA", "MS"]}  # seed 6: MA and the square stay down
    sys.path.insert(0, str(ROOT / "bench"))
    from calibrate_world import threshold_reach

    for name, never in (("timeline-paper-robot.json", [6]), ("seeds-11-20/timeline-paper-robot.json", [])):
        timeline = json.loads((RESULTS / "calibration" / name).read_text())["runs"]
        assert [r["seed"] for r in timeline if r["relearn_min"] is None] == never
        assert [r["seed"] for r in timeline if r["load_stops"]] == never
    reach = json.loads((RESULTS / "calibration" / "timeline-paper-robot.json").read_text())["runs"][5]["load_reach"]
    least = threshold_reach(90.0, 0.95)
    assert reach["mm"] >= threshold_reach(50.0, 0.95) and reach["deg"] < least
    assert (f"AMA's forces turn the loaded robot at most {reach['deg']:.1f}°, short of the {least:.2f}° that "
            "scores MA's f_thr") in text


def _text(heading: str) -> str:
    """The subsection's text up to the next heading, its line breaks as single spaces."""
    return " ".join(DOC.read_text().split(heading + "\n", 1)[1].split("\n#", 1)[0].split())


def test_the_5_seed_text_quotes_the_runs():
    """"Adaptation under both worlds": under the preset the load hits the move skills in every run
    and the atomic ones in none, and each comes back."""
    text = _text("#### Adaptation under both worlds")
    rows = {(r[0], r[1]): r for r in adapt_rows("adapt", WORLDS)}
    assert [rows[n, "paper-robot"][3] for n in ("AML", "AMA", "ML", "MA", "MS")] == ["0/5", "0/5", "5/5", "5/5", "5/5"]
    assert all(rows[n, "paper-robot"][5] == "5/5" for n in ("ML", "MA", "MS"))
    kind = [rows[n, "kind"][3].split("/")[0] for n in ("ML", "MA", "MS")]
    assert f"(kind: {kind[0]}, {kind[1]} and {kind[2]} of 5) and neither atomic skill (kind: AMA once)" in text
    assert (rows["AMA", "kind"][3], rows["AML", "kind"][3]) == ("1/5", "0/5")
    assert (f"ML in {rows['ML', 'paper-robot'][4]} minutes on average (kind {rows['ML', 'kind'][4]}), "
            f"MA in {rows['MA', 'paper-robot'][4]} ({rows['MA', 'kind'][4]}), "
            f"MS in {rows['MS', 'paper-robot'][4]} ({rows['MS', 'kind'][4]})") in text


def test_the_square_text_quotes_the_calibration():
    text = _text("#### The square under both worlds")
    kind, paper = load("square", "kind"), load("square", "paper-robot")
    assert (f"err by {paper['mean_error_mm']:.2f} mm, less than in the kind world ({kind['mean_error_mm']:.2f} mm"
            in text and paper["mean_error_mm"] < kind["mean_error_mm"])
    sq = [json.loads((RESULTS / "calibration" / n / "timeline-paper-robot.json").read_text())["figures"]["square_mm"]
          for n in (".", "seeds-11-20", "seeds-21-30", "seeds-31-40")]
    assert (f"median over seeds 1–10 is {sq[0]:.1f} mm, seeds 11–20 {sq[1]:.1f} mm, 21–30 {sq[2]:.1f} mm and "
            f"31–40 {sq[3]:.1f} mm: seed 1 is not a typical seed") in text
    assert paper["mean_error_mm"] < min(sq)


def test_the_envelope_text_quotes_the_settings():
    """"The envelope under both worlds": the shares and medians its text quotes, and "push 45 ms"
    as the load refit's preset without a payload."""
    import dataclasses

    from tinydsm.config.world import PRESETS, WorldParams

    text = _text("#### The envelope under both worlds")
    kind = {s["label"]: s for s in load("envelope", "kind")["settings"]}
    paper = {s["label"]: s for s in load("envelope", "paper-robot")["settings"]}

    def n(d, label, key):
        return round(d[label][key] * 10)

    preset = WorldParams(**PRESETS["paper-robot"])
    refit = WorldParams(**json.loads((RESULTS / "calibration" / "fit-load.json").read_text())["world_fields"])
    assert paper["push 45 ms"]["world"] == {"push_max_ms": 45.0}
    assert dataclasses.replace(preset, push_max_ms=45.0, payload_resistance=refit.payload_resistance) == refit
    assert preset.push_max_ms == 20 and refit.payload_resistance != 1
    d = paper["default robot"]
    assert (n(paper, "default robot", "complete_by_early"), n(paper, "default robot", "complete_by_end")) == (10, 10)
    assert f"in a median of {d['median_min']:.1f} minutes (kind {kind['default robot']['median_min']:.1f})" in text
    c7, c1, c13, c5 = "camera 0.7 mm, 0.7°", "camera 1 mm, 1°", "camera 1 mm, 0.3°", "camera 0.5 mm, 0.5°"
    assert (f"camera 0.7 mm, 0.7° completes {n(paper, c7, 'complete_by_early')} of 10 by 15 minutes and "
            f"{n(paper, c7, 'complete_by_end')} of 10 by 30 (kind {n(kind, c7, 'complete_by_early')}/10 and "
            f"{n(kind, c7, 'complete_by_end')}/10), 1 mm, 1° {n(paper, c1, 'complete_by_early')} of 10 and "
            f"{n(paper, c1, 'complete_by_end')} of 10 ({n(kind, c1, 'complete_by_early')}/10 and "
            f"{n(kind, c1, 'complete_by_end')}/10), 1 mm, 0.3° {n(paper, c13, 'complete_by_early')} of 10 by 15 "
            f"minutes ({n(kind, c13, 'complete_by_early')}/10); at 0.5 mm, 0.5° all 10 complete by 15 minutes, in a "
            f"median of {paper[c5]['median_min']:.1f} minutes (kind {kind[c5]['median_min']:.1f})") in text
    assert n(paper, c5, "complete_by_early") == 10
    slow = ("gain_right 0.85", "gain_right 0.80", "dead_zone 20 %")
    assert [n(paper, s, "complete_by_early") for s in slow] == [8, 8, 7]
    assert all(n(paper, s, "complete_by_end") == 10 for s in slow + ("gain_right 0.75",))
    assert n(paper, "gain_right 0.75", "complete_by_early") == 10
    assert f"the dead zone at 20 % 7 of 10 (median {paper['dead_zone 20 %']['median_min']:.1f} minutes)" in text
    assert [n(paper, s, k) for s in ("mass 200 g", "mass 250 g") for k in ("complete_by_early", "complete_by_end")] \
        == [10, 10, 9, 10]
    m = "mass 250 g + dead zone 20 %"
    assert (f"250 g completes {n(paper, m, 'complete_by_early')} of 10 by 15 minutes and "
            f"{n(paper, m, 'complete_by_end')} of 10 by 30, in a median of {paper[m]['median_min']:.1f} minutes "
            f"(kind {n(kind, m, 'complete_by_early')}/10 and {n(kind, m, 'complete_by_end')}/10, "
            f"{kind[m]['median_min']:.1f})") in text
    p30, p45 = paper["push 30 ms"], paper["push 45 ms"]
    assert (f"push 30 ms completes {n(paper, 'push 30 ms', 'complete_by_early')} of 10 by 15 minutes in a median of "
            f"{p30['median_min']:.1f} minutes, push 45 ms {n(paper, 'push 45 ms', 'complete_by_early')} of 10 in "
            f"{p45['median_min']:.1f}, against the preset's {d['median_min']:.1f}") in text
    assert max(p30["median_min"], p45["median_min"]) < d["median_min"]
    assert all(paper[s]["regressions_per_run"] < kind[s]["regressions_per_run"] for s in paper)
    assert (f"(e.g. {kind['default robot']['regressions_per_run']:.0f} → {d['regressions_per_run']:.0f} for the "
            "preset itself)") in text
    assert preset.overhead_ms == 1750 and WorldParams().overhead_ms == 1000
    top = "all at the limit"
    assert n(kind, top, "complete_by_end") == n(paper, top, "complete_by_end") == 1

