"""The simulated world: determinism, motion physics, payload, push, camera, timing."""

from __future__ import annotations

import dataclasses
import math
import statistics
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings, strategies as st

from tinydsm.sim.world import World
from tinydsm.config.world import WorldParams
from tinydsm.model.sas import FORCE_MAX, Command

P = WorldParams()
QUIET = dataclasses.replace(P, push_max_ms=0.0)  # the repeatable part of the motion only
ROOT = Path(__file__).resolve().parents[2]


def straight_f1(p: WorldParams = P) -> float:
    """Left duty that matches full right duty: g1 * u1 == g2 * u2 beyond the dead zone."""
    return p.dead_zone + p.gain_right / p.gain_left * (1.0 - p.dead_zone)


def act(f1: float, f2: float, tau1: int, tau2: int | None = None):
    tau2 = tau1 if tau2 is None else tau2
    return (Command(round(f1 * FORCE_MAX), tau1), Command(round(f2 * FORCE_MAX), tau2))


def move(world: World, f1: float, f2: float, tau: int) -> tuple[float, float]:
    """(distance mm, heading change deg) of one interaction, from the true pose."""
    x0, y0, p0 = world.true_pose()
    world.execute(act(f1, f2, tau))
    x, y, p1 = world.true_pose()
    return math.hypot(x - x0, y - y0), (p1 - p0 + 180.0) % 360.0 - 180.0


def script(world: World) -> list:
    out = [world.read_pose()]
    for f1, f2, tau in ((0.93, 1.0, 450), (-0.93, 1.0, 640), (1.0, 1.0, 300), (0.5, -0.7, 200)):
        world.execute(act(f1, f2, tau))
        out.append((world.read_pose(), world.true_pose(), world.time_ms))
    return out


# (1) determinism
def test_same_seed_identical_and_other_seed_differs():
    assert script(World(P, 7)) == script(World(P, 7))
    a, b = script(World(P, 7)), script(World(P, 8))
    assert a[0] != b[0]  # camera noise differs at once
    assert [r[1] for r in a[1:]] != [r[1] for r in b[1:]]  # the push differs too


def test_idle_time_passes_at_rest_and_draws_nothing():
    """World.idle (a link timeout): only the clock moves for a robot at rest, and no random
    draw is taken, so the interactions after it move exactly as they would have."""
    a, b = World(P, 7), World(P, 7)
    a.execute(act(0.93, 1.0, 450))
    b.execute(act(0.93, 1.0, 450))
    pose, t = a.true_pose(), a.time_ms
    a.idle(1000)
    assert a.true_pose() == pose and a.time_ms == t + 1000
    a.execute(act(-0.93, 1.0, 640))
    b.execute(act(-0.93, 1.0, 640))
    assert a.true_pose() == b.true_pose() and a.time_ms == b.time_ms + 1000


def test_bit_identical_across_processes():
    code = (f"import runpy; script = runpy.run_path({str(Path(__file__))!r})['script']\n"
            "from tinydsm.config.world import WorldParams\nfrom tinydsm.sim.world import World\n"
            "print(repr(script(World(WorldParams(), 7))))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, check=True).stdout.strip()
    assert out == repr(script(World(P, 7)))


@pytest.mark.parametrize("compiled", [False, None])
def test_a_pickled_or_copied_world_continues_the_same_trajectory(compiled):
    """Mid-run, still coasting (a settle phase that ran out), with a payload: a deep copy, and a
    pickle loaded in another process, step on exactly as the original does."""
    import copy
    import pickle

    world = World(dataclasses.replace(P, max_settle_ms=1.0), 7, compiled=compiled)
    world.execute(act(0.93, 1.0, 450))
    world.add_payload(380.0)
    world.execute(act(1.0, 1.0, 300))
    assert world._moving
    clone, blob = copy.deepcopy(world), pickle.dumps(world)
    code = ("import pickle, runpy, sys\n"
            f"script = runpy.run_path({str(Path(__file__))!r})['script']\n"
            "print(repr(script(pickle.loads(sys.stdin.buffer.read()))))")
    there = subprocess.run([sys.executable, "-c", code], cwd=ROOT, input=blob, capture_output=True,
                           check=True).stdout.decode().strip()
    here = script(world)
    assert script(clone) == here and there == repr(here)


@pytest.mark.skipif(not hasattr(__import__("os"), "fork"), reason="no fork on this platform")
def test_a_forked_world_continues_the_same_trajectory():
    """A process pool's fork: the child's copy of a compiled world (its drive's pointers into the
    inherited body) steps on exactly as the parent's does."""
    import os

    world = World(dataclasses.replace(P, max_settle_ms=1.0), 7)
    world.execute(act(0.93, 1.0, 450))
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: its trajectory down the pipe, then out without pytest's teardown
        try:
            os.write(write, repr(script(world)).encode())
        finally:
            os._exit(0)
    os.close(write)
    with os.fdopen(read, "rb") as pipe:
        child = pipe.read().decode()
    os.waitpid(pid, 0)
    assert child == repr(script(world))


# (2) straight vs curve
def test_compensated_gains_drive_straight_equal_forces_curve():
    straight = [move(World(P, s), straight_f1(), 1.0, 600) for s in range(8)]
    curved = [move(World(P, s), 1.0, 1.0, 600) for s in range(8)]
    assert all(d > 50 for d, _ in straight)
    assert abs(statistics.mean(h for _, h in straight)) < 0.5
    assert all(abs(h) < 2.0 for _, h in straight)
    # the right motor is weaker: equal duties veer clockwise (psi decreases)
    assert statistics.mean(h for _, h in curved) < -2.5
    d, h = move(World(QUIET, 0), straight_f1(), 1.0, 600)
    assert abs(h) < 0.01 and d > 50  # without the push, straight up to Q16 rounding of f1


# (3) turn in place
def test_opposite_forces_turn_in_place():
    d, h = move(World(P, 1), -straight_f1(), 1.0, 640)
    assert 80 < h < 100 and d < 1.0  # f1 < 0 < f2: counter-clockwise
    d, h = move(World(P, 1), 1.0, -1.0, 640)
    assert -100 < h < -70 and d < 5.0  # uncompensated: clockwise, a little drift


# (4) dead zone
def test_below_dead_zone_nothing_moves():
    w = World(P, 2)
    before = w.true_pose()
    f = P.dead_zone * 0.95
    w.execute(act(f, -f, 800))
    assert w.true_pose() == before
    assert w.time_ms == 800 + P.overhead_ms


# (5) monotonic and smooth in tau
@pytest.mark.parametrize("params", [QUIET, P], ids=["quiet", "push"])
def test_longer_tau_travels_further_smoothly(params):
    dists = [move(World(params, 3), straight_f1(), 1.0, tau)[0] for tau in range(200, 810, 10)]
    steps = [b - a for a, b in zip(dists, dists[1:])]
    assert all(0 < s < 2.0 for s in steps)
    one_ms = [move(World(params, 3), straight_f1(), 1.0, tau)[0] for tau in (450, 451)]
    assert 0 < one_ms[1] - one_ms[0] < 0.2


# (6) payload
def test_payload_shortens_moves_but_keeps_the_straight_ratio():
    light = World(QUIET, 4)
    heavy = World(QUIET, 4)
    heavy.add_payload(380.0)
    assert heavy.payload_g == 380.0
    d0, h0 = move(light, straight_f1(), 1.0, 500)
    d1, h1 = move(heavy, straight_f1(), 1.0, 500)
    assert 0.15 < 1 - d1 / d0 < 0.35
    assert abs(h0) < 0.01 and abs(h1) < 0.01
    loaded = World(P, 4)
    loaded.add_payload(380.0)
    assert abs(move(loaded, straight_f1(), 1.0, 500)[1]) < 2.0
    with pytest.raises(ValueError):
        loaded.add_payload(-500.0)


# (7) push
def test_push_spreads_identical_commands_slightly():
    dists = [move(World(P, s), straight_f1(), 1.0, 450)[0] for s in range(30)]
    assert 45 < statistics.mean(dists) < 55
    assert statistics.pstdev(dists) > 0.05
    assert max(dists) - min(dists) < 2.0


# (8) wall reset
def test_wall_reset_moves_robot_to_middle_keeping_heading():
    w = World(P, 5)
    assert not w.reset_if_near_wall()
    for _ in range(20):  # 880 mm arena, ~110 mm per move: the wall comes within 4 moves
        w.execute(act(straight_f1(), 1.0, 1000))
        x, _, psi = w.true_pose()
        if w.reset_if_near_wall():
            break
    else:
        pytest.fail("never reached the wall")
    assert x > P.arena_width_mm - P.wall_margin_mm
    x, y, psi2 = w.true_pose()
    assert (x, y) == (P.arena_width_mm / 2, P.arena_height_mm / 2)
    assert psi2 == psi
    assert not w.reset_if_near_wall()


def test_the_walls_do_not_stop_a_long_move_the_reset_comes_after_it():
    """docs/world.md, "Time": from the middle, one 8 s straight move ends past the wall, its
    reading sees the robot there, and it is carried back only between interactions."""
    w = World(P, 5)
    w.execute(act(straight_f1(), 1.0, 8000))
    x, _, _ = w.true_pose()
    assert x > P.arena_width_mm and w.read_pose().x / 65536 > P.arena_width_mm
    assert x < P.reach_mm()
    assert w.reset_if_near_wall()


# (9) camera packet
def test_read_pose_encodes_q16_within_noise():
    w = World(P, 6)
    w.execute(act(-straight_f1(), 1.0, 1300))  # about 180 deg: exercises the wrap
    x, y, psi = w.true_pose()
    seqs = []
    for _ in range(300):
        pk = w.read_pose()
        seqs.append(pk.seq)
        assert all(isinstance(v, int) for v in (pk.x, pk.y, pk.psi, pk.seq))
        assert -180 << 16 <= pk.psi < 180 << 16
        assert abs(pk.x / FORCE_MAX - x) < 5 * P.camera_sigma_mm + P.camera_step_mm
        assert abs(pk.y / FORCE_MAX - y) < 5 * P.camera_sigma_mm + P.camera_step_mm
        dpsi = (pk.psi / FORCE_MAX - psi + 180) % 360 - 180
        assert abs(dpsi) < 5 * P.camera_sigma_deg + P.camera_step_deg
        steps = pk.x / FORCE_MAX / P.camera_step_mm
        assert abs(steps - round(steps)) < 1e-3  # on the camera grid
    assert seqs == list(range(300))
    exact = World(dataclasses.replace(P, camera_sigma_mm=0.0, camera_sigma_deg=0.0), 6)
    pk = exact.read_pose()
    assert (pk.x, pk.y, pk.psi) == (440 << 16, 290 << 16, 0)


def test_camera_lags_while_the_robot_still_moves():
    p = dataclasses.replace(P, max_settle_ms=1.0, camera_sigma_mm=0.0, camera_sigma_deg=0.0)
    w = World(p, 6)
    w.execute(act(straight_f1(p), 1.0, 600))  # settle cut off: still at ~110 mm/s
    lag_mm = w.true_pose()[0] - w.read_pose().x / FORCE_MAX
    assert 0.8 * 110 * p.camera_latency_ms / 1000 < lag_mm < 1.2 * 120 * p.camera_latency_ms / 1000


# (10) timing
def test_interaction_time_is_tau_plus_settle_plus_overhead():
    w = World(P, 9)
    lo_extra = P.overhead_ms
    hi_extra = P.overhead_ms + P.push_max_ms + P.max_settle_ms + 1
    for f1, f2, tau1, tau2 in ((0.93, 1.0, 450, 450), (-0.93, 1.0, 640, 640), (1.0, 0.5, 100, 700)):
        t0 = w.time_ms
        w.execute(act(f1, f2, tau1, tau2))
        dt = w.time_ms - t0
        assert isinstance(w.time_ms, int)
        assert max(tau1, tau2) + lo_extra + 20 <= dt <= max(tau1, tau2) + hi_extra
        assert 1500 <= dt <= 2500  # a typical interaction, as on the real set-up


# (11) parameter validation
@pytest.mark.parametrize(("name", "value"), [
    ("mass_g", 0.0), ("dead_zone", 1.0), ("gain_right", -0.5), ("physics_step_ms", 50.0),
    ("wall_margin_mm", 400.0), ("camera_sigma_mm", float("nan")), ("push_max_ms", -1.0),
    ("track_width_mm", "26"), ("overhead_ms", True),
])
def test_invalid_params_name_the_field(name, value):
    with pytest.raises(ValueError, match=rf"world\.{name} must be .*, got {value!r}"):
        WorldParams(**{name: value})


def test_params_are_frozen_and_keyword_only():
    with pytest.raises(TypeError):
        WorldParams(40.0)  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        P.mass_g = 1.0  # type: ignore[misc]


# (12) the compiled drive (tinydsm/sim/drive.c) is the Python loop, bit for bit
def _drive_or_skip() -> None:
    from tinydsm.sim import drive

    if drive.load() is None:
        pytest.skip("no C compiler: the world runs its Python loop only")


def _trajectory(world: World, actions, payload_at: int = -1) -> list:
    out = []
    for i, a in enumerate(actions):
        if i == payload_at:
            world.add_payload(380.0)
        world.execute(a)
        reset = world.reset_if_near_wall()
        out.append((world.true_pose(), world.time_ms, world.read_pose(), reset,
                    tuple(world._body.velocity), world._body.angular_velocity))
    return out


_PARAMS = {"default": P, "quiet": QUIET, "no settle": dataclasses.replace(P, max_settle_ms=1.0),
           "fine step": dataclasses.replace(P, physics_step_ms=1.3),
           "slippery": dataclasses.replace(P, lateral_friction=0.01, rolling_resistance=0.001),
           "loaded cornering": dataclasses.replace(P, payload_cornering=1.0, payload_resistance=1.35),
           "loaded drag": dataclasses.replace(P, payload_drag=1.0, payload_cornering=0.25)}


@pytest.mark.parametrize("name", list(_PARAMS))
def test_the_compiled_drive_gives_the_python_loops_trajectory(name):
    _drive_or_skip()
    p = _PARAMS[name]
    actions = [act(f1, f2, tau1, tau2) for f1, f2, tau1, tau2 in (
        (0.93, 1.0, 450, 450), (-0.93, 1.0, 640, 640), (1.0, 0.5, 100, 700), (0.05, 0.1, 300, 300),
        (0.3, -1.0, 0, 800), (1.0, 1.0, 8000, 8000), (-1.0, -0.2, 77, 3), (0.13, 0.12, 999, 1))] * 3
    py, c = World(p, 5, compiled=False), World(p, 5, compiled=True)
    assert _trajectory(py, actions, payload_at=10) == _trajectory(c, actions, payload_at=10)


_force = st.integers(-FORCE_MAX, FORCE_MAX)
_tau = st.integers(0, 2000)


@settings(max_examples=40)
@given(st.lists(st.tuples(_force, _tau, _force, _tau), min_size=1, max_size=12), st.integers(0, 2**32))
def test_the_compiled_drive_matches_on_any_commands(cmds, seed):
    _drive_or_skip()
    actions = [(Command(f1, t1), Command(f2, t2)) for f1, t1, f2, t2 in cmds]
    half = len(actions) // 2
    py, c = World(P, seed, compiled=False), World(P, seed, compiled=True)
    assert _trajectory(py, actions, payload_at=half) == _trajectory(c, actions, payload_at=half)


def test_docs_world_counts_the_variants_both_loops_are_checked_on():
    text = " ".join((ROOT / "docs" / "world.md").read_text().split())
    words = {5: "five", 6: "six", 7: "seven", 8: "eight", 9: "nine"}
    assert f"over fixed and random commands, {words[len(_PARAMS)]} world variants and a payload change" in text
