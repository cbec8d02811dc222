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
