"""docs/results.md, "Relearning with the base re-assessment": its tables as the JSON of
docs/results/calibration/recheck-R (bench/calibrate_world.py measure --assessment) and of the
adaptation folders (tinydsm adapt) hold them, and the figures its text quotes."""

from __future__ import annotations

import json
import math
import statistics
import sys

import pytest

from tests import results_doc
from tests.test_results_paper_robot import DOC, RESULTS, ROOT

HEADING = "#### Relearning with the base re-assessment (an extension)"
CALIBRATION = RESULTS / "calibration"
#: The adaptation folders of the section, and their row label.
ADAPT = (("adapt_paper_robot_recheck_1", "r = 1, 18 min"), ("adapt_paper_robot_recheck_1_30min", "r = 1, 30 min"),
         ("adapt_paper_robot_30min", "off, 30 min"))


def _bench():
    sys.path.insert(0, str(ROOT / "bench"))
    import calibrate_world

    return calibrate_world


def timeline(r: int | None, first: int = 1) -> dict:
    folder = CALIBRATION if first == 1 else CALIBRATION / "seeds-11-20"
    path = folder / ("timeline-paper-robot.json" if r is None else f"recheck-{r}/timeline-paper-robot.json")
    return json.loads(path.read_text())


def section_text() -> str:
    """The section's text, its line breaks and indents as single spaces."""
    return results_doc.section_text(HEADING, "\n#### ")


def tables() -> list[list[list[str]]]:
    """Every table of the section, in order, cells stripped."""
    return results_doc.tables(HEADING, "\n#### ")


def adapt_runs(folder: str) -> list[dict]:
    return json.loads((RESULTS / folder / "results.json").read_text())["runs"]


def segment_w(run: dict) -> tuple[str, float | None]:
    """The skills the load knocked below f_thr, and W: the minutes until the last was back
    (None: one never was; 0 when none was hit)."""
    hit = {n: a for n, a in run["skills"].items() if a["fell_below_threshold"]}
    if any(a["relearn_min"] is None for a in hit.values()):
        return ", ".join(hit), None
    return ", ".join(hit) or "none", max((a["relearn_min"] for a in hit.values()), default=0.0)


def w_cell(run: dict) -> str:
    hit, w = segment_w(run)
    if hit == "none":
        return "—"
    if w is None:
        return "never (" + ", ".join(n for n, a in run["skills"].items()
                                     if a["fell_below_threshold"] and a["relearn_min"] is None) + ")"
    return f"{w:.2f}"


def w_rows() -> list[list[str]]:
    off, on = adapt_runs("adapt_paper_robot_30min"), adapt_runs("adapt_paper_robot_recheck_1_30min")
    assert [r["seed"] for r in off] == [r["seed"] for r in on] == list(range(1, 11))
    return [[str(a["seed"]), segment_w(a)[0], w_cell(a), segment_w(b)[0], w_cell(b)] for a, b in zip(off, on)]


def adapt_table_rows() -> list[list[str]]:
    """The per-skill adaptation table: skill by skill, each folder's row in ADAPT's order."""
    per = [_adapt_rows_of(folder, label) for folder, label in ADAPT]
    return [rows[i] for i in range(len(per[0])) for rows in per]


def _adapt_rows_of(folder: str, label: str) -> list[list[str]]:
    rows = []
    for name, drops, fell, rel, a in results_doc.adapt_skills(adapt_runs(folder)):
        rows.append([name, label, f"{statistics.fmean(drops):.3f}", f"{fell}/{len(a)}",
                     f"{statistics.fmean(rel):.2f}" if rel else "—", f"{len(rel)}/{fell}"])
    return rows


def median_w_of_hit_seeds() -> float:
    ws = [segment_w(r) for r in adapt_runs("adapt_paper_robot_recheck_1_30min")]
    return statistics.median(math.inf if w is None else w for hit, w in ws if hit != "none")


@pytest.mark.parametrize("index, runs, first", [(0, (None, 1, 50), 1), (1, (None, 1), 11), (2, (2, 5, 10, 20), 1)])
def test_the_timeline_tables_are_the_options_json(index, runs, first):
    cal = _bench()
    datas = [timeline(r, first) for r in runs]
    for d, r in zip(datas, runs):
        assert d["preset"] == "paper-robot" and d["seeds"] == list(range(first, first + 10))
        assert d.get("assessment", {}) == ({} if r is None else {"recheck_base_after": r})
    want = [[c.strip() for c in ln.strip().strip("|").split("|")] for ln in cal.option_table(datas).splitlines()[2:]]
    assert tables()[index] == want


def test_the_seed_by_seed_w_and_the_per_skill_table_are_the_adaptation_json():
    assert tables()[3] == w_rows()
    assert tables()[4] == adapt_table_rows()


def _ended(runs: list[dict]) -> int:
    """Of the runs the load hit, how many relearned every skill it hit."""
    return sum(r["never_relearned"] == 0 for r in runs if r["affected"])


def _hit(runs: list[dict]) -> int:
    return sum(bool(r["affected"]) for r in runs)


def _per_skill(folder: str, name: str) -> tuple[int, int, int]:
    """(runs below f_thr, of them relearned, runs) of one skill in an adaptation folder."""
    a = [r["skills"][name] for r in adapt_runs(folder)]
    fell = [x for x in a if x["fell_below_threshold"]]
    return len(fell), sum(x["relearn_min"] is not None for x in fell), len(a)


def test_the_text_quotes_the_measured_figures():
    text = section_text()
    on, off = timeline(1), timeline(None)
    assert f"relearn_min is {on['figures']['relearn_min']:.2f} minutes ({results_doc.percent(on['residuals']['relearn_min'])}), " \
           f"against {off['figures']['relearn_min']:.2f} minutes with the option off" in text
    assert f"The median seed relearns in {off['figures']['relearn_min']:.2f} minutes " \
           f"({results_doc.percent(off['residuals']['relearn_min'])}), out of the ±30 % band" in text
    assert "relearn_min" in _bench().within_band(off["residuals"])  # the keys outside the band
    off11 = timeline(None, 11)
    assert f"on seeds 11–20 in {off11['figures']['relearn_min']:.2f} " \
           f"({results_doc.percent(off11['residuals']['relearn_min'])})" in text
    # the load refit's preset (fit-load/): within the band
    load = json.loads((CALIBRATION / "fit-load" / "timeline-paper-robot.json").read_text())
    assert load["world_fields"]["push_max_ms"] == 45 and load["world_fields"]["payload_resistance"] == 1.1
    assert "relearn_min" not in _bench().within_band(load["residuals"])
    assert f"it was {load['figures']['relearn_min']:.2f} minutes, {results_doc.percent(load['residuals']['relearn_min'])}, " \
           f"within the band" in text
    old = json.loads((CALIBRATION / "fit-20" / "timeline-paper-robot.json").read_text())  # the 20-seed fit's world
    assert old["figures"]["relearn_min"] is None and old["world_fields"]["payload_resistance"] == 1.35
    assert "payload_cornering" not in old["world_fields"]
    assert f"counted as longest, is {median_w_of_hit_seeds():.2f} minutes" in text
    hit = lambda d: sum(r["affected"] for r in d["runs"])  # noqa: E731
    assert f"{on['figures']['never_relearned']} of the {hit(on)} skills hit stayed down (off: " \
           f"{off['figures']['never_relearned']} of {hit(off)})" in text
    words = {7: "seven", 8: "eight", 9: "nine"}
    assert f"{words[_ended(on['runs'])].capitalize()} of the {words[_hit(on['runs'])]} hit seeds" in text
    assert f"(off: {words[_ended(off['runs'])]} of {words[_hit(off['runs'])]})" in text
    assert f"basics take {on['figures']['basics_min']:.2f} minutes ({results_doc.percent(on['residuals']['basics_min'])}, out of " \
           f"the band; off {off['figures']['basics_min']:.2f})" in text
    assert f"all five skills {on['figures']['all_min']:.2f} (off {off['figures']['all_min']:.2f})" in text
    assert f"error rises to {on['figures']['square_mm']:.1f} mm ({results_doc.percent(on['residuals']['square_mm'])}; " \
           f"off {off['figures']['square_mm']:.1f} mm)" in text and on["figures"]["square_mm"] > off["figures"]["square_mm"]
    assert timeline(50)["figures"] == off["figures"]  # "r = 50 changes nothing measurable"
    mid = [timeline(r) for r in (2, 5, 10, 20)]
    ws = [d["figures"]["relearn_min"] for d in mid]
    lo, hi = (results_doc.percent(f(d["residuals"]["relearn_min"] for d in mid)) for f in (min, max))
    assert f"relearns in {min(ws):.1f}–{max(ws):.1f} minutes ({lo.removesuffix(' %')} to {hi})" in text
    w_off = off["figures"]["relearn_min"]
    assert ws[0] < w_off < ws[1] and w_off < ws[2] and ws[3] == w_off  # r = 2 sooner, 5 and 10 later, 20 the same
    assert f"r = 5 and 10 later ({ws[1]:.2f} and {ws[2]:.2f} minutes), r = 20 at the same {w_off:.2f}" in text
    assert [d["figures"]["never_relearned"] for d in mid] == [0, 2, 2, 2] and off["figures"]["never_relearned"] == 2
    assert _ended(mid[0]["runs"]) == _hit(mid[0]["runs"]) == 10  # "with r = 2 every one of the ten hit seeds"
    every = [on] + mid  # "no r from 1 to 20 brings it into the band"
    assert all("relearn_min" in _bench().within_band(d["residuals"]) for d in every)
    rel = [d["figures"]["relearn_min"] for d in every]
    assert f"({min(rel):.2f} to {max(rel):.2f} minutes)" in text
    out = lambda d: set(_bench().within_band(d["residuals"])) - {"load_stops"}  # noqa: E731
    assert out(on) - out(off) == {"basics_min"}  # "r = 1 also pushes the basics out"
    assert f"relearns without the extension in {w_off:.2f} minutes" in text


def test_the_text_quotes_the_per_skill_counts():
    text = section_text()
    off, on = "adapt_paper_robot_30min", "adapt_paper_robot_recheck_1_30min"
    ml, ma = _per_skill(off, "ML"), _per_skill(off, "MA")
    assert f"ML and MA come back in {ml[1]} of {ml[0]} and {ma[1]} of {ma[0]} runs" in text
    assert f"(AML {_per_skill(off, 'AML')[0]} of 10, AMA {_per_skill(off, 'AMA')[0]})" in text
    aml, ama = _per_skill(on, "AML"), _per_skill(on, "AMA")
    assert f"AML below f_thr in {aml[0]} of {aml[2]} runs and AMA in {ama[0]}, against " \
           f"{_per_skill(off, 'AML')[0]} and {_per_skill(off, 'AMA')[0]} with the option off" in text
    rel = [r["skills"]["AML"]["relearn_min"] for r in adapt_runs(on) if r["skills"]["AML"]["relearn_min"] is not None]
    assert f"({aml[1]} of {aml[0]}, {statistics.fmean(rel):.2f} minutes" in text and f"AMA in {ama[1]} of {ama[0]}." in text
    runs = {r["seed"]: r for r in adapt_runs(off)}
    never = [s for s, r in runs.items() if segment_w(r)[1] is None and segment_w(r)[0]]
    assert never == [6] and w_cell(runs[6]) == "never (MA, MS)"
    assert "One of the eight hit seeds never ends, 6: MA stays down, and the square with it" in text
    assert sum(segment_w(r)[0] != "none" for r in runs.values()) == 8
    stops = [r["seed"] for r in timeline(None)["runs"] if r["load_stops"]]
    assert stops == [6]  # "there the load stops the robot at AMA's forces"
    assert "deg" in timeline(None)["runs"][5]["load_reach"]
    ms = _per_skill(off, "MS")
    assert f"and the square in {ms[1]} of {ms[0]}," in text
    # r = 1 in the seed where the load stops the robot: AMA hit too, and not back by 30 minutes
    recheck = {r["seed"]: r for r in adapt_runs(on)}
    hit, w = segment_w(recheck[6])
    assert hit.split(", ") == ["AMA", "ML", "MA"] and w is None and w_cell(recheck[6]) == "never (AMA, MA)"
    assert f"AMA falls below f_thr as well (to {recheck[6]['skills']['AMA']['f_min_after']:.3f}) but is not back" in text
    assert [r["seed"] for r in timeline(1)["runs"] if r["load_stops"]] == []
    reach = [timeline(r)["runs"][5]["load_reach"]["deg"] for r in (1, None)]
    assert f"turn the loaded robot {reach[0]:.1f}°, against {reach[1]:.1f}° with the option off" in text
    never_on = [s for s, r in recheck.items() if segment_w(r)[0] and segment_w(r)[1] is None]
    assert never_on == [6]


def test_the_text_quotes_the_unseen_seeds_as_measured():
    text = section_text()
    on, off = timeline(1, 11), timeline(None, 11)
    hit_on = [r for r in on["runs"] if r["affected"]]
    hit_off = [r for r in off["runs"] if r["affected"]]
    assert f"in {len(hit_on)} of them (off: {len(hit_off)}); {_ended(on['runs'])} of the {len(hit_on)} hit seeds " \
           f"relearned everything by 30 minutes (off: {_ended(off['runs'])} of {len(hit_off)})" in text
    assert f"{on['figures']['never_relearned']} of {sum(r['affected'] for r in on['runs'])} skills hit stayed down " \
           f"(off: {off['figures']['never_relearned']} of {sum(r['affected'] for r in off['runs'])})" in text
    assert f"relearn_min is {on['figures']['relearn_min']:.2f} minutes ({results_doc.percent(on['residuals']['relearn_min'])}; " \
           f"off {off['figures']['relearn_min']:.2f})" in text
    assert on["figures"]["relearn_min"] > off["figures"]["relearn_min"]  # "lengthens W"
    assert f"basics take {on['figures']['basics_min']:.2f} minutes ({results_doc.percent(on['residuals']['basics_min'])}; " \
           f"off {off['figures']['basics_min']:.2f})" in text
    assert f"{on['figures']['square_mm']:.1f} mm (off {off['figures']['square_mm']:.1f})" in text
    assert f"{off['figures']['ama_min']:.2f} → {on['figures']['ama_min']:.2f} min" in text
    assert (on["figures"]["complete_by_15"], off["figures"]["complete_by_15"]) == (1.0, 0.9)
