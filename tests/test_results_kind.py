"""docs/results.md's kind-world sections (development run, learners, IM sweep, square, the
development envelope and its median readings): their tables and figures as the JSON of
docs/results/run, learners, sweep, square, envelope and envelope_median holds them."""

from __future__ import annotations

import json
from pathlib import Path

from tests.results_doc import adapt_skills, section_text, tables

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results"


def at(v: float | None) -> str:
    return "never" if v is None else f"{v:.2f} min"


def test_the_development_table_is_the_run_s_summary():
    run = json.loads((RESULTS / "run" / "summary.json").read_text())
    heading = "## Development (Sec. V-A, Fig. x_A_01)"
    (rows,) = tables(heading, "\n## ")
    assert rows == [[s["name"], at(s["discovered_min"]), at(s["learned_min"]), f"{s['final_fitness']:.3f}"]
                    for s in run["skills"]]
    assert f"Seed {run['seed']}, {run['learner'].upper()}:" in section_text(heading, "\n## ")


def test_the_learners_table_and_the_development_sentence_are_the_learners_json():
    data = json.loads((RESULTS / "learners" / "results.json").read_text())
    (rows,) = tables("## Learners (Sec. V-E-1, Fig. sim_experience)", "\n## ")
    want = []
    for name in ("sa", "q", "random"):
        res = data["learners"][name]
        f = res["final_mean_fitness"]
        skills = [("—" if s["mean_time_to_f_thr_min"] is None else f"{s['mean_time_to_f_thr_min']:.2f}")
                  + f" ({s['runs_reaching_f_thr']}/{data['seeds']})" for s in res["skills"].values()]
        want.append([name, f"{f['mean']:.3f}", f"{f['min']:.3f}–{f['max']:.3f}", *skills])
    assert rows == want
    sa = {k: v["mean_time_to_f_thr_min"] for k, v in data["learners"]["sa"]["skills"].items()}
    basic = max(sa[k] for k in ("AML", "AMA", "ML", "MA"))
    assert (f"Across seeds 1–{data['seeds']} (the learners experiment below), SA brings AMA to f_thr at "
            f"{sa['AMA']:.1f} min on average and the four basic skills at {basic:.1f} min") in \
        section_text("## Development (Sec. V-A, Fig. x_A_01)", "\n## ")


def test_the_im_sweep_table_rankings_and_verdict_are_the_sweep_json():
    from tinydsm.experiments.paper import figures

    data, paper = json.loads((RESULTS / "sweep" / "results.json").read_text()), figures()["im"]["scores"]
    heading = "## IM configurations (Sec. V-E-2, Tables im_configs and im_scores, Fig. im_health, Appendix D)"
    rows = tables(heading, "\n## ")[0]
    want = []
    for name in data["ranking"]:
        c, p, odds = data["configs"][name], paper[name], data["rank_odds"][name]
        d = data["paired_vs_baseline"].get(name)
        delta = "—" if d is None else f"{d['mean']:+.3f} ± {d['se']:.3f}" + ("" if d["resolved"] else " (within noise)")
        want.append([name, f"{c['f']['mean']:.3f}", f"{c['H']['mean']:.3f}", f"{c['Nmax']['mean']:.2f}",
                     f"{c['score']['mean']:.3f} ± {c['score']['sd']:.3f}", f"{p['f']:.3f}", f"{p['H']:.3f}",
                     f"{p['Nmax']:.2f}", f"{p['score']:.3f} ± {p['score_sd']:.3f}", delta,
                     f"{odds['first']:.2f} · {odds['last']:.2f}"])
    assert rows == want
    text = section_text(heading, "\n## ")
    assert f"Our ranking: {' > '.join(data['ranking'])}." in text
    assert f"The paper's: {' > '.join(data['paper_ranking'])}." in text
    assert f'"{data["verdict"]}"' in text


def test_the_pareto_sentences_are_the_sweep_json():
    from tinydsm.cli.commands.sweep_stats import pareto_efficient

    configs = json.loads((RESULTS / "sweep" / "results.json").read_text())["configs"]
    two, three = pareto_efficient(configs), pareto_efficient(configs, with_entropy=True)
    named = lambda names: ", ".join(names[:-1]) + " and " + names[-1]  # noqa: E731
    text = section_text("## IM configurations (Sec. V-E-2, Tables im_configs and im_scores, Fig. im_health, "
                        "Appendix D)")
    assert f"in both f̄ and N̄max: {named([c for c in configs if two[c]])}." in text
    added = [c for c in configs if three[c] and not two[c]]
    assert added == ["lower_fthr"] and max(configs, key=lambda c: configs[c]["H"]["mean"]) == "lower_fthr"
    assert "adds lower_fthr, the highest H̄" in text
    assert [c for c in configs if not three[c]] == ["high_explore"] and "Only high_explore is dominated" in text


def test_the_square_figures_are_the_square_json():
    data = json.loads((RESULTS / "square" / "results.json").read_text())
    text = section_text("## Square accuracy (Sec. V-C, Fig. x_f_s)", "\n## ")
    steps = len(data["runs"][0]["path"]) - 1
    assert (f"The mean cumulative endpoint error is **{data['mean_error_mm']:.2f} mm** over {len(data['runs'])} "
            f"squares of {steps} movements each") in text
    assert f"develop {data['minutes']:g} min with seed {data['seed']}, then execute o_{data['skill']} {len(data['runs'])} times" in text
    gap = sum(abs(r["error_mm"] - r["camera_error_mm"]) for r in data["runs"]) / len(data["runs"])
    assert "agrees to within about 0.5 mm" in text and gap <= 0.5


def _envelope(folder: str) -> dict[str, dict]:
    return {s["label"]: s for s in json.loads((RESULTS / folder / "results.json").read_text())["settings"]}


def _minutes(v: float | None) -> str:
    return "—" if v is None else f"{v:.2f}"


def test_the_envelope_table_is_the_envelope_json():
    settings = _envelope("envelope")
    rows = tables("## The development envelope", "\n## ")[0]
    assert [r[0] for r in rows] == list(settings)
    for r in rows:
        s = settings[r[0]]
        held = " · ".join(f"{v['held']:.2f}" for v in s["skills"].values())
        assert r[1:] == [f"{s['complete_by_early']:.1f}", f"{s['complete_by_end']:.1f}", _minutes(s["median_min"]),
                         f"{s['every_skill_reached']:.1f}", f"{s['complete_at_end']:.1f}", held,
                         f"{s['regressions_per_run']:.0f}"], r[0]


def test_the_median_envelope_table_sets_each_body_before_and_after():
    before, after = {**_envelope("envelope"), **_envelope("envelope_median")}, _envelope("envelope_median")
    rows = tables("### Median readings: the envelope before and after", "\n## ")[0]  # its 10-seed table
    for r in rows:
        label = r[0].replace(", 8 frames charged", "")
        a, b = after[label + (" + 8 frames" if "frames" in r[0] else "") + " · median 5"], before[label]
        pair = lambda key, fmt: f"{fmt(b[key])} → {fmt(a[key])}"  # noqa: E731
        one = lambda v: f"{v:.1f}"  # noqa: E731
        held = [f"{b['skills'][k]['held']:.2f} → {a['skills'][k]['held']:.2f}" for k in ("AML", "ML", "MS")]
        assert r[1:] == [pair("complete_by_early", one), pair("complete_by_end", one), pair("median_min", _minutes),
                         *held, f"{b['regressions_per_run']:.0f} → {a['regressions_per_run']:.0f}"], r[0]


def test_the_30_seed_median_table_and_its_sentences_are_the_30_seed_json():
    """The 30-seed table counts runs exactly (k/30): each camera body before (its single-packet
    setting) and after (its "· median 5" setting), and the bodies measured only with the median."""
    data = json.loads((RESULTS / "envelope_median_30" / "results.json").read_text())
    settings, n = {s["label"]: s for s in data["settings"]}, data["seeds"]
    heading = "### Median readings: the envelope before and after"
    rows = tables(heading, "\n## ")[1]
    count = lambda share: f"{round(share * n)}/{n}"  # noqa: E731
    cells = lambda s: [count(s["complete_by_early"]), count(s["complete_by_end"]), _minutes(s["median_min"]),  # noqa: E731
                       f"{s['skills']['ML']['held']:.2f}", f"{s['skills']['MS']['held']:.2f}"]
    quoted = set()
    for r in rows:
        body = r[0]
        if body.endswith(" · median 5 only"):
            quoted.add(body.removesuffix(" only"))
            assert r[1:] == cells(settings[body.removesuffix(" only")]), body
            continue
        charged = body.endswith(", 8 frames charged")
        label = body.removesuffix(", 8 frames charged")
        quoted |= {label, label + (" + 8 frames" if charged else "") + " · median 5"}
        b, a = settings[label], settings[label + (" + 8 frames" if charged else "") + " · median 5"]
        assert r[1:] == [f"{x} → {y}" for x, y in zip(cells(b), cells(a))], body
    assert quoted == set(settings), "a setting of the run is not in the table"
    text = section_text(heading, "\n## ")
    assert f"--seeds {n} --out docs/results/envelope_median_30`, {len(data['settings']) * n} runs" in text
    cameras = [s for s in data["settings"] if s["group"] == "camera"]
    after = [settings[s["label"] + " · median 5"] for s in cameras]
    assert all(round(s["complete_by_end"] * n) == n for s in after)
    early_after = sorted({round(s["complete_by_early"] * n) for s in after})
    early_before = [round(s["complete_by_early"] * n) for s in cameras]
    assert f"within 15 minutes in {' or '.join(map(str, early_after))} of {n} (before: {min(early_before)}–{max(early_before)})" in text
    one, charged = settings["camera 1 mm, 1° · median 5"], settings["camera 1 mm, 1° + 8 frames · median 5"]
    assert f"reaches the 0.5 mm single-packet row's ({count(settings['camera 0.5 mm, 0.5°']['complete_by_early'])})" in text
    assert f"({one['median_min']:.1f} minutes; {charged['median_min']:.1f} with the frames charged)" in text
    assert (f"between the 0.5 mm and 0.7 mm rows' ({settings['camera 0.5 mm, 0.5°']['median_min']:.1f} and "
            f"{settings['camera 0.7 mm, 0.7°']['median_min']:.1f})") in text
    limit = settings["all at the limit · median 5"]
    assert f"({count(limit['complete_by_early'])} by 15 minutes)".replace("/", " of ") in text


def _adapt_table(folder: str, spike: bool) -> list[list[str]]:
    """`tinydsm adapt`'s table as its results.json holds it (commands/adapt.py); ``spike``: with the
    relearned and motivation spike columns (the 5-seed table), else the first four."""
    import statistics

    runs = json.loads((RESULTS / folder / "results.json").read_text())["runs"]
    rows = []
    for name, drops, fell, rel, a in adapt_skills(runs):
        row = [name, f"{statistics.fmean(drops):.3f}".replace("-0.000", "0.000") if drops else "—",
               f"{fell}/{len(runs)}", f"{statistics.fmean(rel):.2f}" if rel else "—"]
        if spike:
            ratios = [x["m_after_max"] / x["m_before_mean"] for x in a
                      if x["m_before_mean"] and x["m_after_max"] is not None]
            row += [f"{len(rel)}/{fell}", f"{statistics.median(ratios):.1f}×" if ratios else "—"]
        rows.append(row)
    return rows


def test_the_adaptation_tables_and_counts_are_the_adapt_json():
    """The 5-seed table (docs/results/adapt), the 20-seed one (adapt_20) and the random start's
    counts (adapt_20_random_start), each with the command that made its folder."""
    heading = "## Adaptation (Sec. V-B, Fig. ex_adaption)"
    five, twenty = tables(heading, "\n## ")
    assert five == _adapt_table("adapt", spike=True)
    assert twenty == _adapt_table("adapt_20", spike=False)
    text = section_text(heading, "\n## ")
    for folder, seeds, config in (("adapt", 5, ""), ("adapt_20", 20, ""),
                                  ("adapt_20_random_start", 20, " --config random-start.toml")):
        made = (RESULTS / folder / "summary.md").read_text()
        assert f"`tinydsm adapt --seeds {seeds} --minutes 18 --at 6.5 --grams 380{config}`" in made, folder
        if folder != "adapt":
            assert f"`tinydsm adapt --seeds {seeds}{config} --out docs/results/{folder}`" in text, folder
    random = {r[0]: r[2] for r in _adapt_table("adapt_20_random_start", spike=False)}
    assert 'With `initial_action = "random"`' in text
    assert f"AML and AMA fall below f_thr in {random['AML']} and {random['AMA']} runs" in text


def test_the_adaptation_s_account_of_the_atomic_skills_is_the_robot_s_and_the_world_s():
    """"AML's target is max(Δx, 20 mm), and SA stops at the first A whose fitness reaches 0.95
    ... The load shortens a low-duty move by about half, against 25 % at full force": the
    built-in skills' parameters, and the world's move of AML's minimum with and without the
    adaptation's 380 g (the full-force move is docs/world.md's payload row)."""
    from tinydsm.config.robot import load_robot
    from tinydsm.model.fixed import Q16_ONE

    from tests.sim.test_world import QUIET, P, World, move, straight_f1

    skills = {s.name: s for s in load_robot().skills}
    aml, ama = skills["AML"], skills["AMA"]
    text = section_text("## Adaptation (Sec. V-B, Fig. ex_adaption)", "\n## ")
    assert (f"AML's target is max(Δx, {aml.min_distance / Q16_ONE:g} mm), and SA stops at the first A whose "
            f"fitness reaches {aml.f_threshold / Q16_ONE:.2f}") in text
    assert f"AMA's {ama.min_angle / Q16_ONE:g}° minimum turn fails in the same way" in text

    def shrink(scale: float) -> tuple[float, float]:
        """The loaded move's loss and the unloaded move's mm, at duties scaled above the dead
        zone (1: full force, straight), for AML's tau."""
        light, heavy = World(QUIET, 4), World(QUIET, 4)
        heavy.add_payload(380.0)
        f1 = P.dead_zone + (straight_f1() - P.dead_zone) * scale
        f2 = P.dead_zone + (1.0 - P.dead_zone) * scale
        d0 = move(light, f1, f2, aml.tau_ms)[0]
        return 1 - move(heavy, f1, f2, aml.tau_ms)[0] / d0, d0

    low = next(s / 100 for s in range(20, 101) if shrink(s / 100)[1] >= aml.min_distance / Q16_ONE)
    loss, _ = shrink(low)
    assert 0.4 <= loss <= 0.6, loss  # "about half"
    full, _ = shrink(1.0)
    assert f"by about half, against {full:.0%} at full force".replace("%", " %") in text
