"""Robots with many skills, and a capacity figure that such a robot confirms."""

from __future__ import annotations

import dataclasses
import tomllib
from importlib import resources

import pytest

from tinydsm.plan.capacity import plan_total, skill_capacity
from tinydsm.cli import main
from tinydsm.config.robot import load_robot, parse_robot
from tinydsm.model.errors import ConfigError
from tinydsm.model.kg import MAX_SKILLS
from tinydsm.model.memory.requests import MemoryConfig
from tinydsm.plan.scale import scaled_toml, with_copies

BASE_TEXT = resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text()


@pytest.mark.parametrize("template", ["ML", "MA", "AML", "AMA"])
def test_the_written_config_is_the_robot_with_copies(template):
    robot = load_robot()
    parsed = parse_robot(tomllib.loads(scaled_toml(BASE_TEXT, robot, template, 40)))
    assert parsed == with_copies(robot, template, 39)


def test_copies_of_a_linear_move_share_its_atomic_skill():
    robot = with_copies(load_robot(), "ML", 100)
    copies = robot.skills[5:]
    assert {s.requires for s in copies} == {("AML",)}
    assert len({s.distance for s in copies}) == 81  # 20..100 mm


@pytest.mark.parametrize("skills", ["0", "-3", str(MAX_SKILLS)])
def test_scale_refuses_a_count_outside_what_the_representation_holds(skills, tmp_path, capsys):
    out = tmp_path / "big.toml"
    assert main(["scale", "--skills", skills, "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--skills" in err[0]
    assert not out.exists()


def test_a_config_with_more_skills_than_indices_is_refused():
    doc = tomllib.loads(BASE_TEXT)
    doc["skills"] = doc["skills"] * (MAX_SKILLS // 5 + 1)
    with pytest.raises(ConfigError, match="at most 65535") as exc:
        parse_robot(doc)
    assert exc.value.key == "skills"


@pytest.mark.parametrize("policy, budget", [("compact", 253_952), ("paper", 65_536), ("compact", 40_000)])
def test_the_capacity_is_the_largest_count_whose_plan_fits(policy, budget):
    robot = load_robot()
    memory = MemoryConfig(policy=policy)
    cap = skill_capacity(robot, "ML", memory, budget)
    assert cap.limited_by == "memory" and cap.count > 0
    fits = plan_total(with_copies(robot, "ML", cap.count), memory)
    over = plan_total(with_copies(robot, "ML", cap.count + 1), memory)
    assert fits is not None and fits <= budget
    assert over is None or over > budget
    # every per-skill byte counted: the records and the growth of the agent's tables
    assert cap.instance_bytes * cap.count >= fits - plan_total(robot, memory) - cap.instance_bytes


def test_a_huge_budget_is_limited_by_the_representation_not_counted_forever():
    robot = load_robot()
    cap = skill_capacity(robot, "ML", MemoryConfig(), 10 ** 30)
    assert cap.count == MAX_SKILLS - len(robot.skills)
    assert cap.limited_by.startswith("representation")


def test_a_thousand_skill_robot_budgets_and_develops(tmp_path, capsys):
    config = tmp_path / "s1000.toml"
    assert main(["scale", "--skills", "1000", "-o", str(config)]) == 0
    assert main(["budget", "--config", str(config)]) == 0
    assert main(["run", "--config", str(config), "--minutes", "5", "--out", str(tmp_path / "run")]) == 0
    assert (tmp_path / "run" / "summary.json").exists()
    robot = load_robot(config)
    assert len(robot.skills) == 1004
    assert dataclasses.replace(robot, skills=robot.skills[:5]) == load_robot()
