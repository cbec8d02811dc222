"""The run summary's text: numbers as a reader expects them."""

from __future__ import annotations

import pytest

from tinydsm.experiments.summary import fixed


@pytest.mark.parametrize("value, digits, text", [(-0.0, 3, "0.000"), (-0.0004, 3, "0.000"), (-0.0005, 3, "-0.001"),
                                                 (0.25, 2, "0.25"), (-1.5, 1, "-1.5"), (-0.004, 2, "0.00")])
def test_fixed_never_prints_negative_zero(value, digits, text):
    assert fixed(value, digits) == text


def test_summary_of_a_one_selection_run_prints_h_as_zero(tmp_path, capsys):
    from tinydsm.cli import main

    assert main(["run", "--minutes", "0.001", "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "-0.000" not in out and "H 0.000" in out and "IM Score 0.000" in out


def test_experience_is_reported_over_the_developable_skills_beside_the_total(tmp_path, capsys):
    import json

    from tests.cli.bodies import camera_less
    from tinydsm.cli import main

    assert main(["run", "--config", str(camera_less(tmp_path)), "--minutes", "0.2", "--out", str(tmp_path / "o")]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("experience E = "))
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    e = summary["final_experience"]
    assert line.startswith(f"experience E = {e}/7 ({e}/5 of the developable skills; "
                           "the body can never develop AMC, MC); ")
    assert summary["developable_skills"] == 5
    assert {k["name"]: k["developable"] for k in summary["skills"]} == {
        "AML": True, "AMA": True, "ML": True, "MA": True, "MS": True, "AMC": False, "MC": False}


def test_a_body_that_can_develop_every_skill_reports_e_as_the_paper_does(tmp_path, capsys):
    import json

    from tinydsm.cli import main

    assert main(["run", "--minutes", "0.05", "--out", str(tmp_path / "o")]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("experience E = "))
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert line.startswith(f"experience E = {summary['final_experience']}/5; ")
    assert summary["developable_skills"] == 5 and all(k["developable"] for k in summary["skills"])


def test_developable_follows_the_prerequisites_through_the_kg(tmp_path):
    from tests.cli.bodies import camera_less
    from tinydsm.config.robot import load_robot
    from tinydsm.experiments.development import developable, never_developable

    robot = load_robot(str(camera_less(tmp_path)))
    assert developable(robot) == (True, True, True, True, True, False, False)  # MC only through AMC
    assert never_developable(robot) == ("AMC", "MC")
    assert developable(load_robot()) == (True,) * 5
    assert never_developable(load_robot("examples/no-motors.toml")) == ("AML", "AMA")


def test_the_skill_table_keeps_its_columns_for_a_name_of_31_characters():
    """A skill's name is the user's, up to 31 characters: the columns after it stay aligned."""
    from tinydsm.experiments.metrics import RunMetrics
    from tinydsm.experiments.summary import RunSummary, SkillSummary, format_summary

    skills = (SkillSummary("ATOMIC_MOVE_LINEAR_OF_MY_ROBOT1", 0.0, 1.5, 0.96, 12),
              SkillSummary("MS", None, None, 0.0, 0))
    assert len(skills[0].name) == 31
    s = RunSummary("r", "sa", 1, 2.0, 12, 1, skills, RunMetrics(0.5, 0.5, 1.0, 0.48))
    header, *rows = format_summary(s).splitlines()[1:4]
    assert len({len(header), *map(len, rows)}) == 1  # every field right-aligned to one edge
    end = header.index("discovered") + len("discovered")
    for line, name, discovered in zip(rows, ("ATOMIC_MOVE_LINEAR_OF_MY_ROBOT1", "MS"), ("0.00 min", "never")):
        assert line.startswith(name + " ") and line[:end].endswith(" " + discovered), line


def test_a_learned_time_is_its_interaction_s_start_and_paper_notes_give_how_long_it_lasts():
    """docs/paper-notes.md ("The physical timeline"): a "reached f_thr" time is the start of the
    interaction whose assessment first reads f_thr; how long each of those lasts in seed 1."""
    import re
    from pathlib import Path

    from tinydsm.config.experiment import ExperimentConfig
    from tinydsm.config.robot import load_robot
    from tinydsm.experiments.development import develop
    from tinydsm.experiments.summary import summarise

    robot = load_robot()
    rows = list(develop(robot, ExperimentConfig(minutes=7.0, seed=1)))
    learned = {k.name: k.learned_min for k in summarise(robot, rows, seed=1, minutes=7.0).skills}
    lasts = {}
    for r in rows:
        for name, s in r["skills"].items():
            if name not in lasts and s["f"] >= 0.95:
                assert learned[name] == r["t_ms"] / 60_000  # the start, not the end
                lasts[name] = (r["t_end_ms"] - r["t_ms"]) / 1000
    assert set(lasts) == {"AML", "AMA", "ML", "MA", "MS"}
    notes = Path(__file__).resolve().parents[2] / "docs" / "paper-notes.md"
    text = " ".join(notes.read_text(encoding="utf-8").split())
    said = re.search(r"\(seed 1, SA\) ([\d.]+) s later for AMA, ([\d.]+) s for AML, ([\d.]+) s for ML, "
                     r"([\d.]+) s for MA and ([\d.]+) s for MS", text)
    assert said, "the paragraph on learned times moved"
    for name, figure in zip(("AMA", "AML", "ML", "MA", "MS"), said.groups()):
        assert f"{lasts[name]:.{len(figure.split('.')[1])}f}" == figure, (name, lasts[name], figure)
