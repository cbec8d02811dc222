"""Every figure docs/world.md's table of the imperfections quotes (and docs/results.md repeats),
measured again on the world: the veer of equal forces, the straight force ratio, the dead
zone's plateau, the push's scatter, the camera's and the payload's effect."""

from __future__ import annotations

import math
import re
import statistics
from pathlib import Path

import pytest

from tinydsm.config.robot import load_robot
from tinydsm.model.fitness import fitness
from tinydsm.model.fixed import Q16_ONE
from tinydsm.model.reasoner import Motion
from tinydsm.model.skills import fitness_vectors

from .test_world import QUIET, P, World, move, straight_f1

ROOT = Path(__file__).resolve().parents[2]
WORLD_MD = " ".join((ROOT / "docs" / "world.md").read_text().split())


def row(name: str) -> str:
    """The imperfections table's row ``name``: its default and effect cells."""
    return re.search(rf"\| {re.escape(name)} \|([^\n]*?)\| \|", WORLD_MD + " | |").group(1)


def test_equal_forces_veer_and_the_straight_ratio():
    d, h = move(World(QUIET, 0), 1.0, 1.0, 600)
    assert f"equal forces veer about {h:.1f}° over {d:.0f} mm".replace("-", "−") in row("unequal motor gains")
    assert f"driving straight needs f1 ≈ {straight_f1():.2f}·f2" in row("unequal motor gains")


def test_the_dead_zone_s_plateau_is_the_fitness_of_no_motion():
    aml = next(s for s in load_robot().skills if s.kind == "atomic_linear")
    f = fitness(*fitness_vectors(aml, Motion(0, 0, 0))) / Q16_ONE
    assert f"plateau at f ≈ {f:.2f}" in row("dead zone")


def test_the_push_scatters_a_move_and_a_turn_as_the_table_says():
    seeds = range(1000)
    moves = [move(World(P, s), straight_f1(), 1.0, 442)[0] for s in seeds]  # a 50 mm move
    turns = [move(World(P, s), -straight_f1(), 1.0, 640)[1] for s in seeds]  # a 90° turn
    assert round(statistics.mean(moves)) == 50 and round(statistics.mean(turns) / 10) == 9
    cell = row('gearbox "push" on braking')
    assert (f"a 50 mm move: σ {statistics.pstdev(moves):.2f} mm, {max(moves) - min(moves):.1f} mm from the "
            f"shortest to the longest of 1,000 seeds; a 90° turn: σ {statistics.pstdev(turns):.2f}°, "
            f"{max(turns) - min(turns):.1f}°") in cell
    results = " ".join((ROOT / "docs" / "results.md").read_text().split())
    assert f"a 50 mm move has σ {statistics.pstdev(moves):.2f} mm at 15 ms" in results
    assert f"the push (σ {statistics.pstdev(moves):.2f} mm)" in results


def test_a_difference_of_two_readings_has_the_camera_s_noise_times_root_two():
    cell = row("camera noise")
    assert f"σ {P.camera_sigma_mm} mm per axis, σ {P.camera_sigma_deg}°" in cell
    assert f"σ ≈ {P.camera_sigma_mm * math.sqrt(2):.2f} mm / {P.camera_sigma_deg * math.sqrt(2):.2f}°" in cell


def test_the_payload_shortens_a_move_and_a_turn_as_the_table_says():
    light, heavy = World(QUIET, 4), World(QUIET, 4)
    heavy.add_payload(380.0)
    d0, d1 = move(light, straight_f1(), 1.0, 500)[0], move(heavy, straight_f1(), 1.0, 500)[0]
    light, heavy = World(QUIET, 4), World(QUIET, 4)
    heavy.add_payload(380.0)
    h0, h1 = move(light, -straight_f1(), 1.0, 600)[1], move(heavy, -straight_f1(), 1.0, 600)[1]
    cell = row("payload (an event)")
    assert (f"a 500 ms straight move goes {d0:.1f} → {d1:.1f} mm ({(d1 / d0 - 1) * 100:+.0f} %) and a 600 ms "
            f"turn {h0:.1f}° → {h1:.1f}°").replace("-", "−") in cell


def test_the_time_section_s_costs_are_the_world_s():
    cell = " ".join(WORLD_MD.split("## Time", 1)[1].split("## ", 1)[0].split())
    assert f"(at most {P.max_settle_ms / 1000:g} s), then {P.overhead_ms / 1000:g} s of radio" in cell
    assert f"within {P.wall_margin_mm:g} mm of a wall" in cell


@pytest.mark.slow
def test_fifteen_minutes_hold_the_interactions_and_actions_the_time_section_says():
    """Seeds 1-3 of the built-in robot, 15 minutes each (some 5 s)."""
    from tinydsm.config.experiment import ExperimentConfig
    from tinydsm.experiments.development import Development

    robot = load_robot()
    steps, actions, medians, square = [], [], [], set()
    for seed in (1, 2, 3):
        rows = list(Development(robot, ExperimentConfig(minutes=15.0, seed=seed)).rows())
        steps.append(len(rows))
        actions.append(sum(len(r["motor"]) for r in rows))
        medians.append(statistics.median(r["t_end_ms"] - r["t_ms"] for r in rows if len(r["motor"]) == 1) / 1000)
        square |= {len(r["motor"]) for r in rows if r["selected"] == "MS"}
    text = " ".join(WORLD_MD.split("## Time", 1)[1].split("## ", 1)[0].split())
    assert (f"a median of {min(medians):.1f} to {max(medians):.1f} s of simulated time, and 15 simulated minutes "
            f"hold {min(steps)} to {max(steps)} interactions of {min(actions)} to {max(actions)} actions "
            f"(seeds 1–3): a MOVE SQUARE's interaction executes eight") in text
    assert square == {8}
    assert f"against an interaction of {min(medians):.1f} to {max(medians):.1f} s" in WORLD_MD


@pytest.mark.slow
def test_a_fifteen_minute_run_takes_the_physics_steps_the_stepping_section_says(monkeypatch):
    """Seeds 1-3 of the built-in robot on the Python loop, whose steps can be counted (some 10 s);
    the compiled drive takes the same steps (tests/sim/test_world.py)."""
    import pymunk

    from tinydsm.config.experiment import ExperimentConfig
    from tinydsm.experiments.development import Development
    from tinydsm.sim import drive

    count = {"all": 0, "driving": 0}
    driving = [False]
    step, advance = pymunk.Space.step, World._advance

    def counted_step(space, dt):
        count["all"] += 1
        count["driving"] += driving[0]
        return step(space, dt)

    def counted_advance(world, e1, e2, *args, **kwargs):
        driving[0] = bool(e1 or e2)
        return advance(world, e1, e2, *args, **kwargs)

    monkeypatch.setattr(drive, "load", lambda: None)
    monkeypatch.setattr(pymunk.Space, "step", counted_step)
    monkeypatch.setattr(World, "_advance", counted_advance)
    steps, shares = [], []
    for seed in (1, 2, 3):
        count.update(all=0, driving=0)
        list(Development(load_robot(), ExperimentConfig(minutes=15.0, seed=seed)).rows())
        steps.append(count["all"])
        shares.append(count["driving"] / count["all"])
    assert (f"A 15-minute run of the built-in robot takes {min(steps):,} to {max(steps):,} such steps (seeds 1–3), "
            f"{round(100 * min(shares))} to {round(100 * max(shares))} % of them with a motor driving") in WORLD_MD
