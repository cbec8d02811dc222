"""The world's presets (`[world] preset = NAME`, docs/world.md "Presets"): data only, the default
unchanged, a bad name refused, and every figure the docs quote of them checked against its JSON."""

from __future__ import annotations

import dataclasses
import json
import math
import sys
from importlib import resources
from pathlib import Path

import pytest

from tinydsm.config.world import DEFAULT_PRESET, PRESETS, WorldParams
from tinydsm.cli import main
from tinydsm.config.robot import load_robot, parse_robot

ROOT = Path(__file__).resolve().parents[2]
CALIBRATION = ROOT / "docs" / "results" / "calibration"


def robot_toml(world: str) -> str:
    return resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text() + "\n[world]\n" + world


def parsed(world: str):
    import tomllib

    return parse_robot(tomllib.loads(robot_toml(world)))


def test_the_default_preset_is_the_kind_world_and_sets_nothing():
    assert DEFAULT_PRESET == "kind" and PRESETS["kind"] == {}
    assert load_robot(None).world == WorldParams() == parsed('preset = "kind"\n').world


def test_a_preset_is_a_table_of_world_fields_and_a_config_key_goes_on_top_of_it():
    known = {f.name for f in dataclasses.fields(WorldParams)}
    for name, values in PRESETS.items():
        assert set(values) <= known, name
        assert WorldParams(**values)  # every preset is a valid world
    paper = parsed('preset = "paper-robot"\n').world
    assert paper == WorldParams(**PRESETS["paper-robot"]) != WorldParams()
    own = parsed('preset = "paper-robot"\nmass_g = 200.0\n').world
    assert own == dataclasses.replace(paper, mass_g=200.0)


@pytest.mark.parametrize("value, what", [('"paper"', "'paper': must be one of 'kind', 'paper-robot'"),
                                         ('"paper_robot"', "'paper_robot': must be one of 'kind', 'paper-robot' "
                                                           "(did you mean 'paper-robot'?)"),
                                         ("3", "3: must be a string")])
def test_a_bad_preset_is_refused_in_one_line_naming_the_field(tmp_path, capsys, value, what):
    cfg = tmp_path / "robot.toml"
    cfg.write_text(robot_toml(f"preset = {value}\n"))
    out = tmp_path / "out"
    assert main(["run", "--config", str(cfg), "--minutes", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"world.preset = {what}" in err[0], err
    assert not out.exists()
    if value != "3":  # docs/world.md quotes both refusals of a name
        assert f"`world.preset = {what}`" in " ".join((ROOT / "docs" / "world.md").read_text().split())


def test_payload_resistance_brakes_only_the_payload():
    """At 1 the rolling resistance is the body's and the payload's mass alike (the default world
    unchanged, tests/golden); above it a load brakes more, and an unloaded robot is not touched."""
    from tinydsm.sim.world import World

    def path(params: WorldParams, grams: float) -> tuple:
        w = World(params, seed=3)
        w.add_payload(grams)
        for _ in range(3):
            w.drive((0.6, 0.6), (400.0, 400.0), 400.0)
        return w.true_pose()

    heavy = WorldParams(payload_resistance=3.0)
    assert path(heavy, 0.0) == path(WorldParams(), 0.0)
    assert path(heavy, 380.0) != path(WorldParams(), 380.0)
    assert path(heavy, 380.0)[0] < path(WorldParams(), 380.0)[0]  # it drives along +x, less far


def test_payload_cornering_slows_only_a_loaded_turn():
    """At 0 (the default) a payload leaves the yaw damping alone (tests/golden); above it a loaded
    robot turns less far on the same command, and an unloaded robot is not touched."""
    from tinydsm.sim.world import World

    def turn(params: WorldParams, grams: float) -> float:
        w = World(params, seed=3)
        w.add_payload(grams)
        w.drive((-0.6, 0.6), (600.0, 600.0), 600.0)
        return w.true_pose()[2]

    cornering = WorldParams(payload_cornering=1.0)
    assert turn(cornering, 0.0) == turn(WorldParams(), 0.0)
    assert 0 < turn(cornering, 380.0) < turn(WorldParams(), 380.0)  # counter-clockwise, less far


def test_payload_drag_slows_a_loaded_robot_in_proportion_without_stopping_it():
    """At 0 (the default) a payload adds no speed-proportional loss (tests/golden); at d the
    loaded wheels' damping is (1 + d * payload / body) times the motors', so without Coulomb
    friction a long drive's speed, and so its distance, falls by that factor at every force: a
    pure slowdown. An unloaded robot is not touched."""
    from tinydsm.sim.world import World

    def reach(params: WorldParams, grams: float, duty: float) -> float:
        w = World(params, seed=3)
        w.add_payload(grams)
        w.drive((duty, duty), (4000.0, 4000.0), 4000.0)
        return w.true_pose()[0] - params.arena_width_mm / 2

    smooth = WorldParams(rolling_resistance=1e-6, push_max_ms=0.0)
    drag = dataclasses.replace(smooth, payload_drag=1.0)
    assert reach(drag, 0.0, 0.6) == reach(smooth, 0.0, 0.6)
    for duty in (0.6, 0.2):  # the same factor at a low force as at a high one
        ratio = reach(drag, 380.0, duty) / reach(smooth, 380.0, duty)
        assert ratio == pytest.approx(150.0 / (150.0 + 380.0), rel=0.03)


def _table(doc: Path, heading: str) -> list[list[str]]:
    """The rows of the first table under ``heading`` in ``doc``, cells stripped of backticks."""
    lines = doc.read_text().split(heading + "\n", 1)[1].splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("|"))
    end = next((i for i in range(start, len(lines)) if not lines[i].startswith("|")), len(lines))
    return [[c.strip().strip("`") for c in ln.strip("|").split("|")] for ln in lines[start + 2:end]]


def test_docs_world_lists_every_preset_value():
    rows = {r[0]: r for r in _table(ROOT / "docs" / "world.md", "### The presets' values")}
    paper = WorldParams(**PRESETS["paper-robot"])
    for f in dataclasses.fields(WorldParams):
        assert f.name in rows, f.name
        assert rows[f.name][1] == f"{f.default:g}", f.name
        assert rows[f.name][2] == f"{getattr(paper, f.name):g}", f.name


def _bench():
    sys.path.insert(0, str(ROOT / "bench"))
    import calibrate_world

    return calibrate_world


@pytest.mark.parametrize("heading, folder, first", [
    ("### The timeline under both worlds", CALIBRATION, 1),
    ("### The timeline under both worlds, seeds 11–20", CALIBRATION / "seeds-11-20", 11)])
def test_docs_results_quote_the_calibration_json(heading, folder, first):
    """docs/results.md's timeline tables: each world's median figures and residuals as measured."""
    cal = _bench()
    rows = {r[0]: r for r in _table(ROOT / "docs" / "results.md", heading)}
    for col, preset in ((2, "kind"), (4, "paper-robot")):
        data = json.loads((folder / f"timeline-{preset}.json").read_text())
        assert data["world_fields"] == PRESETS[preset] and data["seeds"] == list(range(first, first + 10))
        for key, *_ in cal.TARGETS:
            assert rows[key][col] == cal.figure_cell(data["figures"], key), (preset, key)
            assert rows[key][col + 1] == f"{data['residuals'][key]:+.2f}", (preset, key)
        assert rows["complete by 15 min"][col] == f"{data['figures']['complete_by_15']:.1f}"


def test_the_fit_json_ends_at_the_preset():
    """(Its figures are the preset's seeds 1-40 measured again: tests/test_results_calibration.py.)"""
    fit = json.loads((CALIBRATION / "fit.json").read_text())
    assert WorldParams(**fit["world_fields"]) == WorldParams(**PRESETS["paper-robot"])


def test_docs_results_quote_the_sweep_under_the_preset():
    """The sweep's table and its spread, as docs/results/sweep*/results.json hold them."""
    kind, paper = (json.loads((ROOT / "docs" / "results" / d / "results.json").read_text())
                   for d in ("sweep", "sweep_paper_robot"))
    rows = _table(ROOT / "docs" / "results.md", "### The IM sweep under the calibrated world")
    assert [r[0] for r in rows] == paper["ranking"]
    for r in rows:
        for cell, res in ((r[1], kind), (r[2], paper)):
            score = res["configs"][r[0]]["score"]
            assert cell == f"{score['mean']:.3f} ± {score['sd']:.3f}", r[0]
    spread = [f"{max(m) - min(m):.3f}" for m in ([v["score"]["mean"] for v in res["configs"].values()]
                                                  for res in (kind, paper))]
    assert f"| spread of the six mean IM Scores | {spread[0]} | {spread[1]} | 0.270 |" in (
        ROOT / "docs" / "results.md").read_text()


def test_docs_results_quote_the_one_at_a_time_study():
    data = json.loads((ROOT / "docs" / "results" / "im_sensitivity" / "results.json").read_text())
    rows = _table(ROOT / "docs" / "results.md", "### The IM spread, one world parameter at a time")
    assert rows[0][2] == f"{data['base']['spread']:.3f}"
    assert len(rows) == 1 + len(data["moves"])
    for r, m in zip(rows[1:], data["moves"]):
        noise = "within noise" if m["within_noise"] else "beyond 2 SE"
        assert r[:4] == [m["param"], f"{m['from']:g} → {m['to']:g}", f"{m['spread']:.3f}",
                         f"{m['delta']:+.3f} ± {m['delta_se']:.3f} ({noise})"]
        assert r[4:] == [m["ranking"][0], m["ranking"][-1], f"{m['resolved']}/5"]
    # every move starts at the preset's world (a field it does not list at its default) and goes to
    # the ends of the fit's grid other than that value: one way only where it is one of them
    search, world = _bench().SEARCH, WorldParams(**PRESETS["paper-robot"])
    moved, start = {}, {}
    for m in data["moves"]:
        moved.setdefault(m["param"], []).append(m["to"])
        start[m["param"]] = m["from"]
        assert m["from"] == getattr(world, "camera_sigma_mm" if m["param"] == "camera_sigma" else m["param"])
    for name, grid in search.items():
        assert moved[name] == sorted({min(grid), max(grid)} - {start[name]}), name
    one_way = [n for n, to in moved.items() if len(to) == 1]
    assert one_way == ["dead_zone", "rolling_resistance", "camera_sigma", "payload_resistance", "payload_drag"]
    # "The load's parameters change nothing, exactly": the sweep carries no payload
    load = [m for m in data["moves"] if m["param"].startswith("payload_")]
    assert {m["param"] for m in load} == {"payload_resistance", "payload_cornering", "payload_drag"} and len(load) == 4
    assert all(m["means"] == data["base"]["means"] and m["delta"] == 0 for m in load)


def test_docs_results_quote_the_one_at_a_time_findings():
    """The figures the text under the study's table quotes, as its results.json holds them."""
    data = json.loads((ROOT / "docs" / "results" / "im_sensitivity" / "results.json").read_text())
    ten = json.loads((ROOT / "docs" / "results" / "sweep_paper_robot" / "results.json").read_text())
    text = " ".join((ROOT / "docs" / "results.md").read_text().split(
        "### The IM spread, one world parameter at a time\n", 1)[1].split("\n### ", 1)[0].split())
    base, moves = data["base"], {(m["param"], m["to"]): m for m in data["moves"]}
    assert "The dead zone is at its grid's lowest, 12 %, and payload_resistance at its grid's lowest, 1 " in text
    ten_means = [v["score"]["mean"] for v in ten["configs"].values()]
    assert (f"the preset's own spread is {base['spread']:.3f} ({max(ten_means) - min(ten_means):.3f} at 10 seeds"
            in text)
    ses = [m["delta_se"] for m in data["moves"]]
    assert f"has a standard error of {min(ses):.3f}–{max(ses):.3f}" in text
    (res,) = [c for c, p in base["paired"].items() if p["resolved"]]
    p5, p10 = base["paired"][res], ten["paired_vs_baseline"][res]
    assert not any(p["resolved"] for p in ten["paired_vs_baseline"].values())
    assert (f"At 5 seeds {res} lies below the baseline beyond two standard errors "
            f"({p5['mean']:+.3f} ± {p5['se']:.3f}".replace("-", "−") + f"); at 10 seeds it does not "
            f"({p10['mean']:+.3f} ± {p10['se']:.3f})".replace("-", "−")) in text
    # no move beyond 2 SE; the widest four and the narrowest two as quoted
    assert all(m["within_noise"] for m in data["moves"])
    by_spread = sorted(data["moves"], key=lambda m: m["spread"])
    assert [(m["param"], m["to"]) for m in by_spread[-4:]] == [
        ("dead_zone", 0.2), ("push_max_ms", 15.0), ("rolling_resistance", 0.03), ("camera_sigma", 0.5)]
    assert [(m["param"], m["to"]) for m in by_spread[:2]] == [("gain_right", 0.92), ("gain_right", 0.76)]
    cam, roll, dz, push = (moves[k] for k in (("camera_sigma", 0.5), ("rolling_resistance", 0.03),
                                              ("dead_zone", 0.2), ("push_max_ms", 15.0)))
    g92, g76 = moves[("gain_right", 0.92)], moves[("gain_right", 0.76)]
    assert (f"camera noise 0.5 mm and ° ({cam['spread']:.3f}), the rolling resistance of 0.03 ({roll['spread']:.3f}), "
            f"a push of 15 ms ({push['spread']:.3f}) and the dead zone of 20 % ({dz['spread']:.3f}), and the "
            f"narrowest, at the right motor's gain 0.92 ({g92['spread']:.3f}) and 0.76 ({g76['spread']:.3f}), "
            f"all lie within noise of the preset's {base['spread']:.3f}") in text

    def rng(d: dict, digits: int = 2) -> str:
        return f"{min(d.values()):.{digits}f}–{max(d.values()):.{digits}f}"

    # the preset's own spread: its three lowest have the lowest f̄, and no run fails
    low3 = base["ranking"][-3:]
    assert sorted(base["f_bar"], key=base["f_bar"].get)[:3] == sorted(low3, key=base["f_bar"].get)
    assert (f"{low3[0]} ({base['means'][low3[0]]:.3f}), {low3[1]} ({base['means'][low3[1]]:.3f}) and "
            f"{low3[2]} ({base['means'][low3[2]]:.3f}), have the lowest mean fitness "
            f"(f̄ {rng({c: base['f_bar'][c] for c in low3}, 3)}), but every run of the six ends at a final "
            f"mean fitness of {math.floor(min(base['final_fitness_min'].values()) * 100) / 100:.2f} or more") in text
    # a push of 15 ms: one configuration alone, no run fails
    last = push["ranking"][-1]
    rest = {c: v for c, v in push["means"].items() if c != last}
    assert (f"the spread is {last}'s alone: {push['means'][last]:.3f} (sd {push['sd'][last]:.3f}), mean fitness "
            f"{push['f_bar'][last]:.3f}, the others {rng(rest, 3)}, and every run ends at "
            f"{math.floor(min(push['final_fitness_min'].values()) * 100) / 100:.2f} or more") in text
    assert min(push["f_bar"], key=push["f_bar"].get) == last
    # the camera, rolling resistance and dead zone: failed development in some run
    assert (f"at camera noise 0.5 mm and ° the six configurations' mean fitness is {rng(cam['f_bar'])} "
            f"(the preset: {rng(base['f_bar'])}) and their IM Scores' sds {rng(cam['sd'])} (the preset: "
            f"{rng(base['sd'])}); at the rolling resistance of 0.03, {rng(roll['f_bar'])} (sds {rng(roll['sd'])}); "
            f"at the dead zone of 20 %, {rng(dz['f_bar'])} (sds {rng(dz['sd'])})") in text
    lows = [min(m["final_fitness_min"].values()) for m in (cam, roll, dz)]
    assert all(v < 0.6 for v in lows) and min(base["final_fitness_min"].values()) >= 0.86
    assert f"(the lowest {lows[0]:.2f}, {lows[1]:.2f} and {lows[2]:.2f}), where no run of the preset's ends below 0.86" in text
    # the overhead: every configuration up at 1000 ms and down at 2500 ms, the spread within noise
    fast, slow = moves[("overhead_ms", 1000.0)], moves[("overhead_ms", 2500.0)]
    assert all(fast["means"][c] > v > slow["means"][c] for c, v in base["means"].items())
    assert fast["within_noise"] and slow["within_noise"]
    assert (f"({rng(fast['means'], 3)} against {rng(base['means'], 3)}), at 2500 ms every one is lower "
            f"({rng(slow['means'], 3)}), and the spread stays within noise ({fast['spread']:.3f} and "
            f"{slow['spread']:.3f})") in text
    widest = max(m["spread"] for m in data["moves"])
    assert widest < 0.270 and f"the widest ({widest:.3f}) comes with failed development in some runs" in text


@pytest.mark.slow
def test_the_calibrated_timeline_of_seed_1_is_what_the_json_records():
    """The bench's check mode: seed 1 under the preset, measured again, figure for figure."""
    cal = _bench()
    assert cal.main(["check", "--json", str(CALIBRATION / "timeline-paper-robot.json")]) == 0


@pytest.mark.slow
def test_a_timeline_with_the_drag_is_what_its_json_records():
    """check takes a measure --world JSON: the preset with its fields on top, seed 1 again."""
    cal = _bench()
    path = CALIBRATION / "slowdown" / "drag-1" / "timeline-paper-robot.json"
    assert json.loads(path.read_text())["world"]["payload_drag"] == 1.0
    assert cal.main(["check", "--json", str(path)]) == 0


@pytest.mark.slow
def test_a_timeline_with_another_sa_gain_is_what_its_json_records():
    """check takes a measure --sa JSON: the built-in robot with its [learner.sa] key, seed 1 again."""
    cal = _bench()
    path = CALIBRATION / "sa-gain" / "step_gain-0.15" / "timeline-paper-robot.json"
    assert json.loads(path.read_text())["sa"] == {"step_gain": 0.15}
    assert cal.main(["check", "--json", str(path)]) == 0
