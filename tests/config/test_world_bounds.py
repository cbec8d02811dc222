"""The world's parameter bounds keep every pose inside the pose packet (docs/world.md)."""

from __future__ import annotations

import pytest

from tinydsm.config.world import BOUNDS, POSE_LIMIT_MM, WorldParams


def _extreme() -> WorldParams:
    """The robot that can travel farthest within the bounds (a stable physics step kept)."""
    hi = {k: BOUNDS[k][2] for k in ("arena_width_mm", "arena_height_mm", "gain_left", "gain_right",
                                    "free_speed_mm_s", "push_max_ms", "max_settle_ms")}
    return WorldParams(**hi, physics_step_ms=BOUNDS["physics_step_ms"][0], wall_margin_mm=0.0)


def test_the_farthest_one_interaction_can_reach_fits_the_pose_packet():
    p = _extreme()
    # the camera's noise adds at most a few sigma on top
    assert p.reach_mm() + 10 * BOUNDS["camera_sigma_mm"][2] < POSE_LIMIT_MM
    assert POSE_LIMIT_MM == (1 << 31) // (1 << 16) - 1  # Q16.16 in an int32


@pytest.mark.parametrize("name", sorted(BOUNDS))
def test_every_field_refuses_a_value_beyond_its_upper_bound(name):
    with pytest.raises(ValueError, match=rf"world\.{name} must be in"):
        WorldParams(**{name: BOUNDS[name][2] * 2 + 1})


@pytest.mark.parametrize("name, value", [("arena_width_mm", 70_000.0), ("camera_sigma_mm", 50_000.0),
                                         ("physics_step_ms", 1e-9), ("mass_g", 2**70), ("overhead_ms", 0.0)])
def test_values_that_overflowed_or_hung_a_run_are_refused(name, value):
    with pytest.raises(ValueError, match=rf"world\.{name} must be in"):
        WorldParams(**{name: value})


def test_a_light_body_blames_the_mass_not_the_physics_step_it_never_set():
    with pytest.raises(ValueError, match=r"world\.mass_g makes the stable physics step"):
        WorldParams(mass_g=5.0)
    with pytest.raises(ValueError, match=r"world\.physics_step_ms must be <="):
        WorldParams(mass_g=5.0, physics_step_ms=4.0)


@pytest.mark.parametrize("fields, blamed", [({"mass_g": 5000.0}, "mass_g"),
                                            ({"rolling_resistance": 0.3}, "rolling_resistance"),
                                            ({"stall_force_mn": 9.0}, "stall_force_mn"),
                                            ({"gain_left": 0.04, "gain_right": 0.04}, "gain_left")])
def test_a_world_no_command_can_move_is_refused_naming_what_the_config_changed(fields, blamed):
    with pytest.raises(ValueError, match=rf"world\.{blamed} leaves the motors at full duty .* no command could move"):
        WorldParams(**fields)


def test_the_stall_bound_is_where_the_world_stops_moving():
    """Just inside the bound a full-duty command drives the robot; just past it the wheels' Coulomb
    friction holds it (up to the friction solve's sub-millimetre creep), with or without a payload."""
    from tinydsm.model.sas import FORCE_MAX, Command
    from tinydsm.sim.world import World

    def travel(p: WorldParams, payload_g: float = 0.0) -> float:
        """mm driven plus degrees turned by 8 s at full duty (the weaker motor may stay held)."""
        world = World(p, 1)
        world.add_payload(payload_g)
        x0, y0, psi0 = world.true_pose()
        world.execute((Command(FORCE_MAX, 8000), Command(FORCE_MAX, 8000)))
        x, y, psi = world.true_pose()
        return ((x - x0) ** 2 + (y - y0) ** 2) ** 0.5 + abs((psi - psi0 + 180) % 360 - 180)

    p = WorldParams()
    bound = p.wheel_drive_mn() / p.wheel_rolling_mn()  # the rolling resistance's factor to the stall
    assert travel(WorldParams(rolling_resistance=p.rolling_resistance * bound * 0.97)) > 20
    with pytest.raises(ValueError, match="no command could move"):
        WorldParams(rolling_resistance=p.rolling_resistance * bound * 1.01)
    heavy = next(g for g in range(0, 10_001, 10) if p.stalls(g))  # the default robot's heaviest load + 10 g
    assert p.stall_reason(heavy).endswith(f"with {heavy:g} g on board: no command could move the robot")
    assert travel(p, heavy - 100) > 20 and travel(p, heavy + 100) < 0.5


def test_docs_world_quotes_the_stall_limits():
    """docs/world.md's figures of the default robot's stall: its forces, the heaviest body and load."""
    from pathlib import Path

    text = " ".join((Path(__file__).resolve().parents[2] / "docs" / "world.md").read_text().split())
    p = WorldParams()
    heaviest = p.wheel_drive_mn() / p.wheel_rolling_mn() * p.mass_g  # the body at which drive == rolling
    assert (f"The default robot's {p.wheel_drive_mn():g} mN stand against {p.wheel_rolling_mn():.2f} mN, so it "
            f"stalls only under a body of more than {heaviest:,.0f} g") in text
    with pytest.raises(ValueError) as info:
        WorldParams(mass_g=5000.0)
    assert f"`{str(info.value).replace('world.mass_g ', 'world.mass_g = 5000: ').rsplit('; change', 1)[0]}`" in text
    assert f"past the robot's limit, {heaviest - p.mass_g:,.0f} g for the default robot" in text
    assert not p.stalls(heaviest - p.mass_g - 1) and p.stalls(heaviest - p.mass_g + 1)


def test_docs_world_quotes_the_bounds_figures():
    """docs/world.md's "What a config may set": the farthest reach, the sequences' reach and their
    refusal, the default robot's stable step and a light body's refusal, as the code makes them."""
    import copy
    import tomllib
    from importlib import resources
    from pathlib import Path

    from tinydsm.config.robot import parse_robot
    from tinydsm.model.errors import ConfigError
    from tinydsm.model.sas import TAU_MAX_MS

    text = " ".join((Path(__file__).resolve().parents[2] / "docs" / "world.md").read_text().split())
    p = _extreme()
    v = max(p.gain_left, p.gain_right) * p.free_speed_mm_s
    s = (TAU_MAX_MS + p.push_max_ms + p.max_settle_ms) / 1000
    assert (f"`WorldParams.reach_mm()` is at most {p.arena_width_mm:,.0f} + {max(p.gain_left, p.gain_right):g} × "
            f"{p.free_speed_mm_s:g} mm/s × {s:g} s = {p.reach_mm():,.0f} mm") in text
    assert p.reach_mm() == p.arena_width_mm + v * s

    builtin = tomllib.loads(resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text())
    square = next(k for k in builtin["skills"] if k["kind"] == "sequence")
    robot = parse_robot(builtin)
    ml = next(k for k in robot.skills if k.kind == "move_linear")
    arena = max(robot.world.arena_width_mm, robot.world.arena_height_mm)
    assert f"the default square reaches {arena + square['repeat'] * 1.5 * ml.distance / 65536:,.0f} mm" in text
    far = copy.deepcopy(builtin)
    next(k for k in far["skills"] if k["kind"] == "move_linear")["distance_mm"] = 1000.0
    next(k for k in far["skills"] if k["kind"] == "sequence")["repeat"] = 64
    with pytest.raises(ConfigError) as info:
        parse_robot(far)
    assert f"(`{str(info.value).split(', beyond')[0]}` for 1 m moves;" in text

    assert f"({WorldParams().max_stable_step_ms():.0f} ms for the default robot)" in text
    with pytest.raises(ValueError) as info:
        WorldParams(mass_g=5.0)
    assert f"(`{str(info.value).replace('world.mass_g ', 'world.mass_g = 5: ').split('; change')[0]}`)" in text


def test_a_body_no_allowed_physics_step_keeps_stable_is_blamed_not_the_step():
    """A tiny, light body whose stable step lies below physics_step_ms's least (0.1 ms): lowering
    the step cannot help, so the error names the body's field and does not advise it."""
    tiny = {"track_width_mm": 5.0, "body_length_mm": 10.0, "body_width_mm": 8.0, "mass_g": 5.0}
    for step in ({}, {"physics_step_ms": BOUNDS["physics_step_ms"][0]}):
        with pytest.raises(ValueError) as info:
            WorldParams(**tiny, **step)
        text = str(info.value)
        assert text.startswith("world.mass_g makes the stable physics step 0.0518 ms"), text
        assert "physics_step_ms is at least 0.1 ms" in text and "lower physics_step_ms" not in text


def test_docs_world_s_table_of_ranges_is_bounds():
    """docs/world.md's "What a config may set" gives every field's range as BOUNDS holds it (and
    dead_zone's open top, which __post_init__ adds)."""
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / "docs" / "world.md").read_text()
    section = text.split("## What a config may set", 1)[1].split("\n## ", 1)[0]
    prose = {"body length, width, track": ["body_length_mm", "body_width_mm", "track_width_mm"],
             "arena width, height": ["arena_width_mm", "arena_height_mm"]}

    def number(t: str) -> float:
        return float(t.replace(",", "").replace("−", "-").replace("10^6", "1e6"))

    quoted = {}
    for line in section.splitlines():
        if not line.startswith("| ") or line.startswith("| field "):
            continue
        field, ranges = [c.strip() for c in line.strip("|").split("|")][:2]
        names = re.findall(r"`(\w+)`", field) or prose[field]
        found = re.findall(r"([\[(])\s*([−\d.,^]+)\s*,\s*([−\d.,^]+)\s*([\])])", ranges)
        found = found * len(names) if len(found) == 1 else found
        assert len(found) == len(names), line
        for name, (left, lo, hi, right) in zip(names, found):
            quoted[name] = (number(lo), left == "(", number(hi), right == ")")
    assert quoted == {n: (*b, n == "dead_zone") for n, b in BOUNDS.items()}
