"""The world's presets (`[world] preset = NAME`, docs/world.md "Presets"): data only, the default
unchanged, a bad name refused, and every figure the docs quote of them checked against its JSON."""

from __future__ import annotations

import dataclasses
import json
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
                                         ("3", "3: must be str")])
def test_a_bad_preset_is_refused_in_one_line_naming_the_field(tmp_path, capsys, value, what):
    cfg = tmp_path / "robot.toml"
    cfg.write_text(robot_toml(f"preset = {value}\n"))
    out = tmp_path / "out"
    assert main(["run", "--config", str(cfg), "--minutes", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"world.preset = {what}" in err[0], err
    assert not out.exists()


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
        assert r[6] == f"{m['resolved']}/5"
    # "The load's parameters change nothing, exactly": the sweep carries no payload
    load = [m for m in data["moves"] if m["param"].startswith("payload_")]
    assert {m["param"] for m in load} == {"payload_resistance", "payload_cornering"} and len(load) == 4
    assert all(m["means"] == data["base"]["means"] and m["delta"] == 0 for m in load)
    assert {(m["param"], m["from"]) for m in load} == {(k, PRESETS["paper-robot"][k]) for k in
                                                        ("payload_resistance", "payload_cornering")}


@pytest.mark.slow
def test_the_calibrated_timeline_of_seed_1_is_what_the_json_records():
    """The bench's check mode: seed 1 under the preset, measured again, figure for figure."""
    cal = _bench()
    assert cal.main(["check", "--json", str(CALIBRATION / "timeline-paper-robot.json")]) == 0
