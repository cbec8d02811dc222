"""The figures docs/link.md quotes of the pose sources, the markers, the calibration and the
session's timing, each read from the one definition it quotes (the parser's defaults, the link's
settings and constants). (That the parser's defaults are the dataclasses': tests/cli/test_defaults.py;
the accuracy tables and the README's wiring: test_link_docs.py.)"""

from __future__ import annotations

from pathlib import Path

from tinydsm.cli import build_parser
from tinydsm.link.session import LinkSettings

ROOT = Path(__file__).resolve().parents[2]
TEXT = " ".join((ROOT / "docs" / "link.md").read_text().split())


def _defaults(*command: str) -> dict:
    sub = next(a for a in build_parser([command[0]])._actions if a.dest == "command").choices[command[0]]
    if len(command) > 1:
        sub = next(a for a in sub._actions if a.dest == "link_action").choices[command[1]]
    return {a.option_strings[-1]: a.default for a in sub._actions if a.option_strings}


def test_the_pose_domain_is_the_model_s():
    from tinydsm.model.sas import POSE_XY_MAX

    assert f"(|x| or |y| ≥ {round(POSE_XY_MAX / 65536):,} mm) is lost" in TEXT


def test_the_markers_defaults_are_link_s():
    from tinydsm.link.aruco import MarkerSetup

    m = MarkerSetup()
    assert (f"(`--marker-id`, default {m.robot_id}, `--marker-mm` its black square's side, default "
            f"{m.robot_mm:g} mm, from `--dictionary`, default `{m.dictionary}`)") in TEXT
    assert f"`--world-marker-mm` default {m.world_mm:g}," in TEXT
    assert f"reading is put at the arena's centre ({m.origin[0]:g}, {m.origin[1]:g}) with psi 0" in TEXT
    assert f"frame is averaged over the first {m.world_frames} frames that show its marker" in TEXT
    assert f"(default: the median of the marker's PnP height over the first {m.world_frames} frames)" in TEXT


def test_the_first_pose_origin_is_the_arena_s_centre():
    from tinydsm.config.world import WorldParams
    from tinydsm.link.aruco import MarkerSetup

    w = WorldParams()
    assert MarkerSetup().origin == (w.arena_width_mm / 2, w.arena_height_mm / 2)


def test_the_calibration_s_figures_are_calibrate_s():
    from tinydsm.link.calibrate import MAX_PRINT_MM, MIN_CORNERS, MIN_VIEWS
    from tinydsm.link.calibration import VERSION

    d = _defaults("link", "calibrate")
    assert f"keeps `--views` frames (default {d['--views']}) that show at least {MIN_CORNERS} of its corners" in TEXT
    assert f"with `cv2.calibrateCamera` (at least {MIN_VIEWS} views)" in TEXT
    assert f"or one to print larger than {MAX_PRINT_MM} mm a side, is refused in one line" in TEXT
    assert f"| `version` | {VERSION} |" in TEXT
    terms = ((ROOT / "tinydsm" / "link" / "calibration.py").read_text()
             .split("_DIST_TERMS = (", 1)[1].split(")", 1)[0].split(", "))
    assert f"`[k1, k2, p1, p2, k3]` ({', '.join(terms[:-1])} or {terms[-1]} numbers)" in TEXT


def test_the_session_s_timing_is_its_settings():
    from tinydsm.codegen.pico import USB_CONNECT_WAIT_MS

    s = LinkSettings()
    assert f"`--settle-ms` (default {s.settle_ms} ms, so the robot rests)" in TEXT
    assert f"when no line follows a frame within {s.resend_ms} ms (it was lost or early)" in TEXT
    assert f"a baud that is not the firmware's shows as no firmware line within {s.boot_s:g} s" in TEXT
    assert f"no line for {s.quiet_s:g} s beyond every wait it has" in TEXT
    assert f"the firmware waits {USB_CONNECT_WAIT_MS // 1000} s at boot for the host to open its USB port" in TEXT
    assert f"start `tinydsm link` within those {USB_CONNECT_WAIT_MS // 1000} s" in TEXT


def test_a_stalled_camera_is_given_the_settings_seconds():
    s = LinkSettings()
    assert f"for {s.stall_s:g} s (a hung driver), ends it with its last step" in TEXT


def test_an_emulated_board_s_rate_is_hil_s():
    from tinydsm.sim.defaults import DEFAULT_RATE_HZ

    assert f"`1 / --rate` (default {DEFAULT_RATE_HZ}, `tinydsm hil`'s)" in TEXT
