"""The envelope: its completion criterion on synthetic traces, its outputs, and bad arguments."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from tinydsm.cli import main
from tinydsm.cli.commands.envelope import GROUPS, SETTINGS, Setting, _robot_of
from tinydsm.cli.commands.envelope_stats import censored_median, completion_min, held_share, reached_all_min
from tinydsm.config.robot import load_robot
from tinydsm.model.errors import ConfigError

BUILT_IN = Path(__file__).resolve().parents[2] / "tinydsm" / "configs" / "millirobot.toml"

# A synthetic trace of five skills: interactions start every 2 s; E climbs to 5 at row 4,
# drops back at row 5 (a regression) and returns at row 7.
T = [i * 2 / 60 for i in range(9)]
E = [0, 1, 2, 4, 5, 4, 4, 5, 5]


def test_completion_is_the_end_of_the_first_interaction_with_every_skill_at_f_thr():
    assert completion_min(T, E, 5) == T[5]  # row 4 completes; it ends when row 5 starts
    assert completion_min(T, E, 6) is None  # a KG of six skills: never complete
    assert completion_min(T, [0] * 8 + [5], 5) is None  # the last interaction ends past the run
    assert completion_min([], [], 5) is None


def test_reaching_each_threshold_at_its_own_time_is_the_weaker_reading():
    assert reached_all_min({"AML": 1.0, "AMA": 0.5, "MS": 3.2}) == 3.2
    assert reached_all_min({"AML": 1.0, "MS": None}) is None


def test_the_median_counts_runs_that_never_completed_as_the_latest():
    assert censored_median([3.0, 1.0, None]) == 3.0
    assert censored_median([1.0, 2.0, 3.0, None]) == 2.5
    assert censored_median([1.0, None]) is None  # half never completed: the median is past the run
    assert censored_median([None, None, None, 1.0, 2.0]) is None
    assert censored_median([]) is None


def test_held_share_weighs_time_from_the_first_reaching_of_f_thr():
    # interactions start at 0..4 and the run ends at 5; a row's fitness holds from the end of
    # its interaction (the next start) to the next end, the last row's from 5 to 5: at f_thr
    # over 2..3 (row 1) and 4..5 (row 3), below over 3..4 (row 2)
    t = [0.0, 1.0, 2.0, 3.0, 4.0]
    assert held_share(t, [0.5, 0.96, 0.9, 0.97, 0.1], 0.95, 5.0) == pytest.approx(2 / 3)
    assert held_share(t, [0.5, 0.96, math.nan, 0.97, 0.1], 0.95, 5.0) == pytest.approx(2 / 3)  # out of the pool
    assert held_share(t, [0.5, 0.96, 0.96, 0.97, 0.1], 0.95, 5.0) == pytest.approx(1.0)
    assert held_share(t, [0.1, 0.2, 0.3, 0.4, 0.5], 0.95, 5.0) is None


def test_the_default_grid_covers_each_parameter_to_its_limit():
    assert len(SETTINGS) <= 30 and len({s.label for s in SETTINGS}) == len(SETTINGS)
    limit = lambda field: [dict(s.world)[field] for s in SETTINGS if field in dict(s.world)]  # noqa: E731
    assert min(limit("gain_right")) == 0.75 and max(limit("dead_zone")) == 0.20
    assert max(limit("camera_sigma_mm")) == 1.0 and max(limit("camera_sigma_deg")) == 1.0
    assert max(limit("mass_g")) == 250.0 and max(limit("push_max_ms")) > 15.0
    for s in SETTINGS:  # every setting is a valid world of the built-in robot
        _robot_of(load_robot(), s)


def test_a_setting_the_world_refuses_names_its_key():
    with pytest.raises(ConfigError, match="world.dead_zone"):
        _robot_of(load_robot(), Setting(group="dead_zone", label="too wide", world=(("dead_zone", 1.5),)))


@pytest.mark.slow
def test_the_command_writes_its_table_heatmap_and_sane_shares(tmp_path, capsys):
    out = tmp_path / "env"
    code = main(["envelope", "--seeds", "2", "--minutes", "0.2", "--params", "dead_zone", "--out", str(out)])
    assert code == 0
    for f in ("results.json", "summary.md", "envelope.png"):
        assert (out / f).stat().st_size > 0
    data = json.loads((out / "results.json").read_text())
    assert [s["label"] for s in data["settings"]] == [s.label for s in SETTINGS if s.group == "dead_zone"]
    for s in data["settings"]:
        for key in ("complete_by_end", "every_skill_reached", "complete_at_end"):
            assert 0.0 <= s[key] <= 1.0
        assert s["complete_by_end"] <= s["every_skill_reached"]  # together implies each at its time
        assert s["complete_by_early"] is None  # a 0.2-minute run says nothing of 15 minutes
        assert set(s["completion_min"]) == {"1", "2"}
        assert s["median_min"] is None or 0 < s["median_min"] <= 0.2
    assert "--params dead_zone" in (out / "summary.md").read_text()
    printed = capsys.readouterr().out
    assert "dead_zone 20 %" in printed and "by 0.2 min" in printed and "by 15 min" not in printed


@pytest.mark.parametrize("args, key", [
    (["--params", "warp_drive"], "--params"),
    (["--params", ","], "--params"),
    (["--params", "default,camera,default"], "--params = 'default,camera,default': names default twice"),
    (["--seeds", "0"], "--seeds"),
    (["--minutes", "-1"], "--minutes"),
    (["--minutes", "inf"], "--minutes"),
    (["--minutes", "1441"], "--minutes"),  # beyond a day of simulated time (config.MAX_MINUTES)
    (["--first-seed", "-1"], "--first-seed"),
    (["--workers", "0"], "--workers"),
])
def test_bad_arguments_exit_2_with_one_line_and_write_nothing(tmp_path, capsys, args, key):
    out = tmp_path / "out"
    code = main(["envelope", *args, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert key in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_groups_are_listed_in_the_help(capsys):
    with pytest.raises(SystemExit):
        main(["envelope", "--help"])
    help_text = capsys.readouterr().out
    assert all(g in help_text for g in GROUPS)


def test_the_median_group_repeats_its_bodies_with_a_median_reading():
    """Each median row is a body of the grid with pose_samples = 5 and nothing else changed."""
    median = [s for s in SETTINGS if s.group == "median"]
    bodies = {s.world: s for s in SETTINGS if s.group != "median"}
    assert "median" in GROUPS and len(median) >= 6
    assert {s.world for s in median} >= {s.world for s in SETTINGS if s.group == "camera"}
    timed = [s for s in median if s.frames]  # the extra frames charged
    assert len(timed) == 1 and _robot_of(load_robot(), timed[0]).world.overhead_ms == 1267
    for s in median:
        if s in timed:
            continue
        twin = bodies[s.world]
        assert s.label == f"{twin.label} · median 5" and twin.robot == ()
        robot = _robot_of(load_robot(), s)
        assert robot.pose_samples == 5 and robot.world == _robot_of(load_robot(), twin).world
        assert _robot_of(load_robot(), twin).pose_samples == 1


def test_the_frames_are_charged_on_top_of_the_config_s_own_turnaround(tmp_path):
    """Under a config whose turnaround is not the default's (the paper-robot preset's 1,750 ms),
    the charged row lengthens that one: it never shortens a slower robot's turnaround."""
    import dataclasses

    from tinydsm.cli.commands.envelope import FRAME_MS

    config = tmp_path / "paper-robot.toml"
    config.write_text(BUILT_IN.read_text() + '\n[world]\npreset = "paper-robot"\n')
    base = load_robot(str(config))
    (timed,) = [s for s in SETTINGS if s.frames]
    charged = round(base.world.overhead_ms + timed.frames * FRAME_MS)
    assert base.world.overhead_ms == 1750 and charged == 2017
    assert _robot_of(base, timed).world.overhead_ms == charged
    twin = dataclasses.replace(timed, frames=0)  # the same body and reading, no frames charged
    assert _robot_of(base, twin).world.overhead_ms == 1750
    # what results.json records of the setting: the fields as they were set
    assert timed.world_fields(base.world) == {"camera_sigma_mm": 1.0, "camera_sigma_deg": 1.0, "overhead_ms": charged}


# --- the share columns, and completion over the developable skills ---------------------------

def _figures(early: float | None) -> dict:
    return {"label": "x", "group": "g", "complete_by_early": early, "complete_by_end": 1.0,
            "median_min": 3.0, "every_skill_reached": 1.0, "complete_at_end": 1.0, "regressions_per_run": 0.0,
            "skills": {"A": {"reached": 1.0, "held": 0.9}}}


@pytest.mark.parametrize("minutes, columns", [(30.0, ["by 15 min", "by 30 min"]), (15.0, ["by 15 min"]),
                                              (10.0, ["by 10 min"]), (15.5, ["by 15 min", "by 15.5 min"])])
def test_the_share_columns_are_distinct_and_within_the_run(minutes, columns):
    from tinydsm.cli.commands.envelope import _table

    header = _table([_figures(None if minutes < 15 else 0.5)], ["A"], minutes).splitlines()[0]
    assert [c.strip() for c in header.split("|") if c.strip().startswith("by ")] == columns


def test_a_run_completes_when_every_developable_skill_is_at_f_thr():
    from types import SimpleNamespace

    from tinydsm.cli.commands.envelope import _setting_figures

    names = ["A", "B", "CAM"]  # CAM: a skill for a camera the body lacks; E = 2 after row 2, which ends at 3
    nan = math.nan
    run = SimpleNamespace(seed=1, t_min=[0.0, 1.0, 2.0, 3.0], experience=[0, 1, 2, 2], events=[],
                          learned_min={"A": 0.0, "B": 1.0, "CAM": None},
                          fitness={"A": [0.96] * 4, "B": [0.5, 0.96, 0.96, 0.96], "CAM": [nan] * 4})
    thresholds = dict.fromkeys(names, 0.95)
    d = _setting_figures(SETTINGS[0], [run], names, thresholds, 30.0, ["A", "B"], load_robot().world)
    assert d["completion_min"] == {"1": 3.0} and d["complete_by_end"] == 1.0 and d["complete_at_end"] == 1.0
    assert d["every_skill_reached"] == 1.0 and d["skills"]["CAM"] == {"reached": 0.0, "held": None}
    short = _setting_figures(SETTINGS[0], [run], names, thresholds, 10.0, ["A", "B"], load_robot().world)
    assert short["complete_by_early"] is None  # the run ends before 15 min: unknown, not the run's share


def test_the_summary_explains_every_column_of_its_table(tmp_path, capsys):
    out = tmp_path / "e"
    assert main(["envelope", "--seeds", "1", "--minutes", "0.5", "--params", "default", "--out", str(out)]) == 0
    text = (out / "summary.md").read_text()
    header = next(line for line in text.splitlines() if line.startswith("| setting"))
    columns = [c.strip() for c in header.strip("|").split("|")][1:]
    legend = text.split("\n\n")[3]  # the paragraph after the table
    for c in columns:
        term = {"by 0.5 min": "by 0.5", "median min": "median"}.get(c, c.split(" (")[0])
        assert f"{term}: " in legend, c
