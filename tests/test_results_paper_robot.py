"""docs/results.md, "The other experiments under both worlds": every cell of its tables as the
JSON of the kind world's folder (docs/results/<experiment>) and the paper-robot world's
(docs/results/<experiment>_paper_robot) holds it."""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path

import pytest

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
            drops = [a["drop"] for a in runs if not math.isnan(a["drop"])]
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
    assert f"ML in {ml} of 20 runs, MA in {ma}," in text
    assert f"AML in {counts('AML')[0]} of 20, AMA in {counts('AMA')[0]}" in text
    assert f"ML comes back every time ({ml_back} of {ml}, in {ml_min:.2f} minutes on average)" in text and ml == ml_back
    assert f"MA in {ma_back} of {ma} ({ma_min:.2f} minutes) and the square, MS, in {ms_back} of {ms} " \
           f"({ms_min:.2f} minutes)" in text
    down = {n: [r["seed"] for r in runs if r["skills"][n]["fell_below_threshold"] and r["skills"][n]["relearn_min"]
                is None] for n in ("AML", "AMA", "ML", "MA", "MS")}
    assert down == {"AML": [], "AMA": [], "ML": [], "MA": [2, 5, 18], "MS": [3, 18]}
    assert "load is MA in seeds 2, 5 and 18 and MS in seeds 3 and 18" in text
    long = json.loads((RESULTS / "adapt_paper_robot_30min" / "results.json").read_text())["runs"]
    never = {r["seed"]: [n for n, a in r["skills"].items() if a["fell_below_threshold"] and a["relearn_min"] is None]
             for r in long}
    assert {s: n for s, n in never.items() if n} == {6: ["MA", "MS"]}  # seed 6: MA and the square stay down
    for name, never in (("timeline-paper-robot.json", [2, 5]), ("seeds-11-20/timeline-paper-robot.json", [18])):
        timeline = json.loads((RESULTS / "calibration" / name).read_text())["runs"]
        assert [r["seed"] for r in timeline if r["relearn_min"] is None] == never
        assert [r["seed"] for r in timeline if r["load_stops"]] == never
