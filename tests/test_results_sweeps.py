"""The IM sweep's figures beyond seeds 1-10, in docs/paper-notes.md and docs/results.md, as the JSON
of the runs that measured them holds them: docs/results/sweep_readings/ (`tinydsm sweep` under each
run length, seed set and reading; `window/`, bench/sweep_window.py's averages over a window of
each run; `progress_post/`, the other post-threshold formulas) and docs/results/sweep_noise/
(bench/sweep_noise.py). Each table is rebuilt from its runs, cell by cell, and each number a
cell quotes is found in them."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import pytest

from tests.bench_module import load_bench
from tests.results_doc import section_text, tables

ROOT = Path(__file__).resolve().parents[1]
NOTES = ROOT / "docs" / "paper-notes.md"
RESULTS = ROOT / "docs" / "results"
READINGS = RESULTS / "sweep_readings"
SWEEP_HEADING = "### The sweep's ranking against the paper's"
POST_HEADING = '### Progress after the threshold: `im.progress_post = "complement" | "literal" | "slope"`'
#: How the doc's cells shorten a configuration's name.
SHORT = {"Nlimit": "high_Nlimit", "postslope": "high_postslope", "explore": "high_explore",
         "exploit": "high_exploit", "lower_fthr": "lower_fthr"}


def _load(folder: Path) -> dict:
    return json.loads((folder / "results.json").read_text())


def _runs(folder: Path) -> list[dict]:
    with (folder / "runs.csv").open() as fh:
        return list(csv.DictReader(fh))


def _sweeps() -> dict[tuple, Path]:
    """Every `tinydsm sweep` of the built-in robot, by (seeds, first seed, minutes, health, p_post)."""
    out = {}
    for folder in [RESULTS / "sweep", *sorted(p.parent for p in READINGS.glob("*/results.json"))]:
        d = _load(folder)
        key = (d["seeds"], d["first_seed"], d["minutes"], d["health"], d["p_post"])
        assert key not in out, f"{folder} repeats {out[key]}"
        out[key] = folder
    return out


def _flags(run: str) -> tuple:
    """A run cell's sweep: its flags, with the sweep's defaults for the rest."""
    flag = lambda name, default: (m.group(1) if (m := re.search(rf"--{name} (\S+?)[` ]", run + " ")) else default)  # noqa: E731
    return (int(flag("seeds", 10)), int(flag("first-seed", 1)), float(flag("minutes", 30)),
            flag("health", "kg"), flag("p-post", "offset"))


def _signed(v: float) -> str:
    return f"{v:+.3f}".replace("-", "−")


def _ranking(order: list[str], configs: dict) -> str:
    return " > ".join(f"{c} {configs[c]['score']['mean']:.3f}" for c in order)


def _check_paired_cell(cell: str, data: dict) -> None:
    """Every "<config> ±d ± se" of the cell is its paired difference from the baseline; "is resolved"
    only where it is; "all within 2 SE" and "only X is resolved" as the runs say; the odds quoted."""
    paired, odds = data["paired_vs_baseline"], data["rank_odds"]
    rest = cell
    for m in re.finditer(r"(?:(only) )?(?:(high_\w+|lower_fthr|Nlimit|postslope|explore|exploit)"
                         r"( is resolved(?: ahead)?)?:? )([+−]\d\.\d{3}) ± (\d\.\d{3})", cell):
        only, name, resolved, mean, se = m.groups()
        c = SHORT.get(name, name)
        assert (mean, se) == (_signed(paired[c]["mean"]), f"{paired[c]['se']:.3f}"), (c, m.group(0))
        assert paired[c]["resolved"] == bool(resolved), (c, "resolved" if paired[c]["resolved"] else "within noise")
        if only:
            assert [k for k, d in paired.items() if d["resolved"]] == [c], cell
        rest = rest.replace(m.group(0), "")
    if "all within 2 SE" in cell:
        assert not any(d["resolved"] for d in paired.values()), cell
        rest = rest.replace("2 SE", "")
    for m in re.finditer(r"(\w+) (first|last) (\d\.\d\d)", cell):
        assert m.group(3) == f"{odds[m.group(1)][m.group(2)]:.2f}", m.group(0)
        rest = rest.replace(m.group(0), "")
    assert not re.search(r"\d", rest), f"a figure of {cell!r} is not checked: {rest!r}"


def test_every_sweep_row_of_the_paper_notes_is_its_run():
    rows = tables(SWEEP_HEADING, doc=NOTES)[0]
    sweeps = _sweeps()
    cited = set()
    for run, ranking, paired in rows:
        if run.startswith("developed regime"):
            continue
        folder = sweeps[_flags(run)]
        data = _load(folder)
        cited.add(folder)
        assert ranking == _ranking(data["ranking"], data["configs"]), run
        _check_paired_cell(paired, data)
    assert cited == set(sweeps.values()), sorted(str(p) for p in set(sweeps.values()) - cited)


def test_the_developed_regime_row_is_the_window_run():
    data = json.loads((READINGS / "window" / "developed.json").read_text())
    (row,) = [r for r in tables(SWEEP_HEADING, doc=NOTES)[0] if r[0].startswith("developed regime")]
    assert row[0].startswith(f"developed regime (minutes {data['from_min']:g}–{data['minutes']:g} of "
                             f"{data['minutes']:g}, `progress_min = {data['progress_min']:g}`, seeds "
                             f"{data['first_seed']}–{data['first_seed'] + data['seeds'] - 1}, `{data['health']}`, "
                             f"`{data['p_post']}`")
    assert row[1] == _ranking(data["ranking"], data["configs"])
    se = sorted(c["score"]["se"] for c in data["configs"].values())
    lead = data["lead"]
    verdict = "is resolved" if lead["resolved"] else "is within noise"
    assert row[2] == f"standard errors of {se[0]:.3f}–{se[-1]:.3f} per configuration: {data['ranking'][0]}'s lead {verdict}"


def test_the_post_threshold_table_is_the_three_readings_runs():
    from tinydsm.experiments.paper import figures

    paper = figures()["im"]["scores"]
    rows = tables(POST_HEADING, doc=NOTES)[0]
    folders = {"`complement` (default)": READINGS / "pool_post", "`literal`": READINGS / "progress_post" / "literal",
               "`slope`": READINGS / "progress_post" / "slope"}
    assert [r[0] for r in rows] == ["paper (Table im_scores)", *folders]
    order = sorted(paper, key=lambda c: -paper[c]["score"])
    b = paper["baseline"]
    assert rows[0][1:] == [f"{b['H']:.3f}", f"{b['Nmax']:.2f}", f"{b['score']:.3f}", " > ".join(order)]
    for r in rows[1:]:
        d = _load(folders[r[0]])
        assert (d["seeds"], d["first_seed"], d["minutes"], d["health"], d["p_post"]) == (10, 1, 30.0, "pool", "post")
        c, order = d["configs"], d["ranking"]
        ranking = order[0] + "".join((" = " if c[a]["score"]["mean"] == c[z]["score"]["mean"] else " > ") + z
                                     for a, z in zip(order, order[1:]))
        s = c["baseline"]
        assert r[1:] == [f"{s['H']['mean']:.3f}", f"{s['Nmax']['mean']:.2f}", f"{s['score']['mean']:.3f}", ranking], r[0]
    text = section_text(POST_HEADING, doc=NOTES)
    slope = _load(READINGS / "progress_post" / "slope")["configs"]
    assert (f"their H̄ falls to {slope['lower_fthr']['H']['mean']:.2f} and {slope['high_postslope']['H']['mean']:.2f}, "
            f"against the paper's {paper['lower_fthr']['H']:.3f} and {paper['high_postslope']['H']:.3f}, and their "
            f"IM Scores to {slope['lower_fthr']['score']['mean']:.3f} and {slope['high_postslope']['score']['mean']:.3f}, "
            f"far below the paper's high_explore ({paper['high_explore']['score']:.3f})") in text
    kg = _load(RESULTS / "sweep")["configs"]["baseline"]
    assert f"its baseline has H̄ {kg['H']['mean']:.3f} and N̄max {kg['Nmax']['mean']:.2f}" in text


def _cell_figures(cell: str) -> list[tuple[str, str]]:
    return re.findall(r"(H̄|N̄max) (\d\.\d+)", cell)


def test_the_table_against_the_paper_s_text_is_the_50_seed_runs():
    from tinydsm.experiments.paper import figures

    paper = figures()["im"]["scores"]
    defaults, pool = _load(READINGS / "seeds50")["configs"], _load(READINGS / "pool_post_seeds50")["configs"]
    rows = tables(SWEEP_HEADING, doc=NOTES)[1]
    assert sorted(r[0] for r in rows) == sorted(paper)
    for r in rows:
        for cell, values in ((r[2], {"H̄": paper[r[0]]["H"], "N̄max": paper[r[0]]["Nmax"]}),
                             (r[3], {k: defaults[r[0]][j]["mean"] for k, j in (("H̄", "H"), ("N̄max", "Nmax"))}),
                             (r[4], {k: pool[r[0]][j]["mean"] for k, j in (("H̄", "H"), ("N̄max", "Nmax"))})):
            found = _cell_figures(cell)
            assert found, (r[0], cell)
            for name, text in found:
                assert text == f"{values[name]:.{len(text.split('.')[1])}f}", (r[0], cell)
        assert _cell_figures(r[3]) and [n for n, _ in _cell_figures(r[3])] == [n for n, _ in _cell_figures(r[4])]


def test_the_sweep_section_s_sentences_are_the_runs():
    text = section_text(SWEEP_HEADING, doc=NOTES)
    s50, s10 = _load(READINGS / "seeds50"), _load(RESULTS / "sweep")
    c50, p50 = s50["configs"], s50["paired_vs_baseline"]
    scores = [c["score"]["mean"] for c in c50.values()]
    others = [p50[c] for c in p50 if c != "high_explore"]
    lead = sorted(-d["mean"] for d in others)
    ses = sorted(d["se"] for d in others)
    assert (f"({lead[0]:.3f}–{lead[-1]:.3f} ± {ses[0]:.3f}–{ses[-1]:.3f} at 50 seeds), and the odds give the first "
            f"place to the baseline in {s50['rank_odds']['baseline']['first']:.0%} of resamples there, but only in "
            f"{s10['rank_odds']['baseline']['first']:.0%} at 10 seeds").replace("%", " %") in text
    assert f"ours {min(scores):.3f}–{max(scores):.3f}" in text
    m60 = [_load(READINGS / "minutes60")["configs"], _load(READINGS / "minutes60_seeds30_from11")["configs"]]
    fs = [c[k]["f"]["mean"] for c in m60 for k in c]
    assert f"f̄ ({min(fs):.3f}–{max(fs):.3f}) is closest to the paper's" in text
    long = m60[1]
    assert f"the baseline's N̄max over those 30 runs of 60 minutes is {long['baseline']['Nmax']['mean']:.2f}" in text
    assert (f"(f̄ {long['lower_fthr']['f']['mean']:.3f} against {long['baseline']['f']['mean']:.3f}), which keeps its "
            f"skills further from that zero, and its N̄max is {long['lower_fthr']['Nmax']['mean']:.2f}") in text
    pool = _load(READINGS / "pool_post_seeds50")["configs"]
    developed = json.loads((READINGS / "window" / "developed.json").read_text())["configs"]
    nm = lambda c, k: f"{c[k]['Nmax']['mean']:.2f}"  # noqa: E731
    assert (f"high_exploit has an N̄max of {nm(pool, 'high_exploit')}, against {nm(pool, 'baseline')} for the "
            f"baseline. In the developed regime it has {nm(developed, 'high_exploit')} against "
            f"{nm(developed, 'baseline')}") in text
    assert (f"({c50['high_exploit']['f']['mean']:.3f} against {c50['baseline']['f']['mean']:.3f})") in text
    assert (f"high_exploit's N̄max is then {nm(c50, 'high_exploit')} against {nm(c50, 'baseline')}, and its H̄ the "
            f"lowest of all ({c50['high_exploit']['H']['mean']:.3f} against {c50['baseline']['H']['mean']:.3f})") in text
    h = lambda k: f"{c50[k]['H']['mean']:.3f}"  # noqa: E731
    assert (f"lower_fthr does not increase neglect ({nm(c50, 'lower_fthr')} against {nm(c50, 'baseline')}); "
            f"high_postslope's entropy is not lower ({h('high_postslope')} against {h('baseline')}), though its "
            f"neglect is higher ({nm(c50, 'high_postslope')} against {nm(c50, 'baseline')})") in text
    by_h = sorted(c50, key=lambda k: c50[k]["H"]["mean"])
    assert by_h[:2] == ["high_exploit", "high_explore"]
    assert f"It is the second lowest ({h('high_explore')}, after high_exploit's {h('high_exploit')})" in text
    seeds = [(_load(READINGS / f)["seeds"], c) for f, c in (("minutes60", m60[0]), ("minutes60_seeds30_from11", m60[1]))]
    mean = lambda k: sum(n * c[k]["Nmax"]["mean"] for n, c in seeds) / sum(n for n, _ in seeds)  # noqa: E731
    assert sum(n for n, _ in seeds) == 40
    assert f"60 minutes (seeds 1–40: N̄max {mean('high_exploit'):.2f} against {mean('baseline'):.2f})" in text


def test_the_p_post_section_s_figures_are_the_runs():
    text = section_text("### What Table im_configs' p_post sets: `tinydsm sweep --p-post offset | post`", doc=NOTES)
    post = _load(READINGS / "post")
    runs = _runs(READINGS / "post")
    score = {(r["config"], r["seed"]): r["im_score"] for r in runs}
    same = sum(score[("high_postslope", s)] == score[("baseline", s)] for c, s in score if c == "baseline")
    d = post["paired_vs_baseline"]["high_postslope"]
    assert (f"high_postslope then makes the same decisions as the baseline on {same} of seeds 1–10 and edges it at "
            f"the top of the sweep ({_signed(d['mean'])} ± {d['se']:.3f})").replace("−", "-") in text.replace("−", "-")
    c = _load(READINGS / "seeds50")["configs"]
    p, b = c["high_postslope"], c["baseline"]
    assert (f"({p['f']['mean']:.3f} and {p['H']['mean']:.3f}, against {b['f']['mean']:.3f} and {b['H']['mean']:.3f}), "
            f"and its deficit is all neglect (N̄max {p['Nmax']['mean']:.2f} against {b['Nmax']['mean']:.2f})") in text


def test_the_progress_floor_section_s_neglect_is_the_window_runs():
    text = section_text("### A perfectly assessed skill is never selected again: `im.progress_min`", doc=NOTES)
    runs = {p.stem: json.loads(p.read_text()) for p in (READINGS / "window").glob("baseline_*.json")}
    for name, d in runs.items():  # baseline_<from>_<to>_seeds<first>-<last>: what the name says is what ran
        start, stop, seeds = name.removeprefix("baseline_").split("_")
        first, last = map(int, seeds.removeprefix("seeds").split("-"))
        assert (d["from_min"], d["minutes"], d["first_seed"], d["seeds"], d["health"], d["progress_min"]) == (
            float(start), float(stop), first, last - first + 1, "pool", None), name
    w = lambda name: runs[name]["configs"]["baseline"]["Nmax"]["mean"]  # noqa: E731
    assert f"N̄max is {w('baseline_30_60_seeds1-10'):.2f} over minutes 30–60 (seeds 1–10, `--health pool`;" in text
    assert (f"For seeds 11–30 it is {w('baseline_30_60_seeds11-30'):.2f} over minutes 30–60 and "
            f"{w('baseline_60_90_seeds11-30'):.2f} over minutes 60–90") in text
    developed = json.loads((READINGS / "window" / "developed.json").read_text())["configs"]["baseline"]
    assert f"the baseline's N̄max over minutes 30–60 stays at {developed['Nmax']['mean']:.2f} (seeds 1–10)" in text


def test_the_results_im_section_s_30_and_50_seed_rankings_are_the_runs():
    text = section_text("## IM configurations (Sec. V-E-2, Tables im_configs and im_scores, Fig. im_health, Appendix D)")
    s30, s50 = _load(READINGS / "seeds30_from11"), _load(READINGS / "seeds50")
    assert f"`tinydsm sweep --seeds 30 --first-seed 11` ranks {_ranking(s30['ranking'], s30['configs'])}." in text
    assert f"`tinydsm sweep --seeds 50` ranks {_ranking(s50['ranking'], s50['configs'])} (" in text
    odds, d = s50["rank_odds"], s50["paired_vs_baseline"]
    first, last = s50["ranking"][0], s50["ranking"][-1]
    assert max(odds, key=lambda c: odds[c]["first"]) == first and max(odds, key=lambda c: odds[c]["last"]) == last
    assert (f"There the {first} is the likeliest first ({odds[first]['first']:.2f}) and "
            f"{last} the likeliest last ({odds[last]['last']:.2f}), and {last} is the one configuration whose "
            f"difference from the baseline is resolved ({_signed(d[last]['mean'])} ± {d[last]['se']:.3f})") in text
    assert [c for c, v in d.items() if v["resolved"]] == [last]
    scores = [c["score"]["mean"] for c in s50["configs"].values()]
    assert f"({min(scores):.3f}–{max(scores):.3f} at 50 seeds, against 0.403–0.673)" in text
    b = _load(RESULTS / "sweep")["configs"]["baseline"]
    assert (f"The baseline's entropy is close to the paper's ({b['H']['mean']:.3f} against 0.834 at 10 seeds), and its "
            f"neglect is higher ({b['Nmax']['mean']:.2f} against 1.38)") in text


NOISE = RESULTS / "sweep_noise"
NOISE_HEADING = "### The sweep against camera noise"


def _levels() -> dict[str, Path]:
    return {p.name.removeprefix("sigma-"): p for p in sorted(NOISE.glob("sigma-*"))}


def test_the_noise_table_is_the_noise_bench_s_runs():
    bench = load_bench("sweep_noise")
    rows = tables(NOISE_HEADING)[0]
    levels = _levels()
    assert [r[0].removesuffix(" (default)") for r in rows] == list(levels)
    for r in rows:
        sigma = r[0].removesuffix(" (default)")
        want = bench.level_row(levels[sigma], float(sigma))
        assert r[:8] == [r[0], *want[1:8]], sigma
        m = re.fullmatch(r"Ranking within noise: (\d) of (\d) paired differences from baseline lie within 2 SE of zero;.*",
                         want[8])
        assert m, want[8]
        assert r[8] in (f"within noise: {m[1]} of {m[2]} paired differences within 2 SE", f"within noise: {m[1]} of {m[2]}")


def test_the_noise_section_s_sentences_are_the_runs():
    text = section_text(NOISE_HEADING, "\n## ")
    levels = {s: (_load(p), _runs(p)) for s, p in _levels().items()}
    regs = {s: sum(int(r["regressions"]) for r in runs if r["config"] == "baseline") / 10 for s, (_, runs) in levels.items()}
    assert (f"Without camera noise a 30-minute baseline run has {regs['0']:.0f} regressions instead of {regs['0.3']:.0f}, "
            f"and with 0.1 mm, {regs['0.1']:.0f}") in text
    spread = {s: max(c["score"]["mean"] for c in d["configs"].values()) - min(c["score"]["mean"] for c in d["configs"].values())
              for s, (d, _) in levels.items()}
    assert f"At σ 0 the spread is {spread['0']:.3f}" in text and f"the default's {spread['0.3']:.3f}" in text
    assert f"the spread of {spread['1']:.3f} is that scatter" in text
    paper = 0.673 - 0.403  # Table im_scores' range (tinydsm.experiments.paper.figures)
    assert f"(the paper's: {paper:.3f})" in text and f"the {round(paper / round(spread['0.3'], 3))}-fold gap" in text
    assert f"twice the default's" in text and round(spread["0"] / spread["0.3"]) == 2
    resolved = {s: [c for c, v in d["paired_vs_baseline"].items() if v["resolved"]] for s, (d, _) in levels.items()}
    assert max(len(v) for v in resolved.values()) <= 1
    (s, (c,)), = [(s, v) for s, v in resolved.items() if v]
    assert levels[s][0]["ranking"][-1] == c and f"({c}, last at σ {s})" in text
    for s, (d, _) in levels.items():
        lead = d["ranking"][0]
        assert d["rank_odds"][lead]["first"] < 0.5, s
    b = {s: d["configs"]["baseline"] for s, (d, _) in levels.items()}
    assert (f"its IM Score is lowest without noise ({b['0']['score']['mean']:.3f}, ranked "
            f"{'last' if levels['0'][0]['ranking'][-1] == 'baseline' else 'first'}) and highest at the default "
            f"({b['0.3']['score']['mean']:.3f}, ranked {'first' if levels['0.3'][0]['ranking'][0] == 'baseline' else 'last'})") in text
    assert f"(baseline N̄max {b['0']['Nmax']['mean']:.2f} at σ 0 against {b['0.3']['Nmax']['mean']:.2f} at σ 0.3)" in text
    sd = lambda ss: sorted(c["score"]["sd"] for s in ss for c in levels[s][0]["configs"].values())  # noqa: E731
    low, high = sd(("0", "0.1", "0.3")), sd(("1",))
    assert f"(a configuration's sd over seeds is {low[0]:.2f}–{low[-1]:.2f} at σ ≤ 0.3)" in text
    assert f"a configuration's sd over seeds reaches {high[0]:.2f}–{high[-1]:.2f}" in text


def test_the_time_average_sections_figures_are_the_runs():
    text = section_text("### Time averages are over simulated time", doc=NOTES)
    f15 = _load(READINGS / "minutes15")["configs"]["baseline"]["f"]["mean"]
    assert f"(15 minutes gives f̄ ≈ {f15:.2f})" in text
    text = section_text("### Short runs: no neglect is no bonus", doc=NOTES)
    (seed1,) = [r for r in _runs(RESULTS / "sweep") if r["config"] == "baseline" and r["seed"] == "1"]
    assert f"(seed 1: 0.4582 → {seed1['im_score']})" in text


def _rerun(robot, name: str, data: dict, seed: int) -> dict[str, str]:
    """One run of a committed sweep, made again, as its runs.csv row prints it."""
    from tinydsm.config.experiment import ExperimentConfig
    from tinydsm.experiments.jobs import Job, execute_job
    from tinydsm.experiments.paper import with_im_config

    job = Job(name, with_im_config(robot, name, data["p_post"]),
              ExperimentConfig(minutes=data["minutes"], seed=seed, health=data["health"]))
    m = execute_job(job).metrics
    return {"f_bar": f"{m.f_bar:.4f}", "H_bar": f"{m.h_bar:.4f}", "Nmax_bar": f"{m.nmax_bar:.4f}",
            "im_score": f"{m.score:.4f}"}


@pytest.mark.slow
def test_the_committed_runs_are_what_the_code_runs_now(tmp_path):
    """The first seed of high_postslope (the configuration every reading changes) in each committed
    sweep, run again: a change of the model or the world that moves a figure fails here until the
    runs are made again, so the JSON the tables are checked against cannot go stale."""
    import dataclasses

    from tinydsm.config.robot import load_robot

    base = load_robot()
    robots = {folder: base for folder in _sweeps().values()}
    robots |= {READINGS / "progress_post" / k: dataclasses.replace(base, im=dataclasses.replace(base.im, progress_post=k))
               for k in ("literal", "slope")}
    noise = load_bench("sweep_noise")
    for sigma, folder in _levels().items():
        (tmp_path / f"{sigma}.toml").write_text(noise.config_text(float(sigma)))
        robots[folder] = load_robot(tmp_path / f"{sigma}.toml")
    for folder, robot in robots.items():
        data = _load(folder)
        (row,) = [r for r in _runs(folder) if r["config"] == "high_postslope" and int(r["seed"]) == data["first_seed"]]
        assert _rerun(robot, "high_postslope", data, data["first_seed"]) == {k: row[k] for k in
                                                                             ("f_bar", "H_bar", "Nmax_bar", "im_score")}, folder
    window = load_bench("sweep_window")
    developed = json.loads((READINGS / "window" / "developed.json").read_text())
    floor = dataclasses.replace(base, im=dataclasses.replace(base.im, progress_min=window.q16_from_float(developed["progress_min"])))
    from tinydsm.config.experiment import ExperimentConfig
    from tinydsm.experiments.jobs import Job
    from tinydsm.experiments.paper import with_im_config

    job = Job("high_exploit", with_im_config(floor, "high_exploit", developed["p_post"]),
              ExperimentConfig(minutes=developed["minutes"], seed=1, health=developed["health"]))
    (run,) = [r for r in developed["runs"] if r["config"] == "high_exploit" and r["seed"] == 1]
    assert window.window_metrics(job, developed["from_min"] * 60_000) == run
