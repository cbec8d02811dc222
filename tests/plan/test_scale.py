"""Robots with many skills, and a capacity figure that such a robot confirms."""

from __future__ import annotations

import dataclasses
import re
import tomllib
from importlib import resources

import pytest

from tinydsm.plan.capacity import plan_total, skill_capacity
from tinydsm.cli import main
from tinydsm.config.robot import load_robot, parse_robot
from tinydsm.model.errors import ConfigError
from tinydsm.model.kg import MAX_SKILLS
from tinydsm.model.memory.requests import MemoryConfig
from tinydsm.config.tables import toml_value
from tinydsm.plan.scale import scaled_toml, with_copies

BASE_TEXT = resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text()


@pytest.mark.parametrize("template", ["ML", "MA", "AML", "AMA", "MS"])
def test_the_written_config_is_the_robot_with_copies(template):
    robot = load_robot()
    parsed = parse_robot(tomllib.loads(scaled_toml(BASE_TEXT, robot, template, 40)))
    assert parsed == with_copies(robot, template, 39)


@pytest.mark.parametrize("template", ["ML", "MS", "AMA"])
def test_a_written_robots_copies_are_its_own_tables_renamed(template):
    text = (resources.files("tinydsm").joinpath("../examples/millirobot-written.toml")).read_text()
    robot = parse_robot(tomllib.loads(text))
    parsed = parse_robot(tomllib.loads(scaled_toml(text, robot, template, 12)))
    assert parsed == with_copies(robot, template, 11)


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


def test_the_capacity_of_a_sequence_skill_is_one_scale_writes():
    """budget --capacity-skill MS counts copies of the square; scale writes that robot, and its plan
    fits where the capacity says and not one copy later."""
    robot, memory = load_robot(), MemoryConfig()
    cap = skill_capacity(robot, "MS", memory, 253_952)
    written = parse_robot(tomllib.loads(scaled_toml(BASE_TEXT, robot, "MS", cap.count + 1)))
    assert written == with_copies(robot, "MS", cap.count)
    assert plan_total(written, memory) <= 253_952
    over = plan_total(with_copies(robot, "MS", cap.count + 1), memory)
    assert over is None or over > 253_952


def test_a_thousand_skill_robot_budgets_and_develops(tmp_path, capsys):
    config = tmp_path / "s1000.toml"
    assert main(["scale", "--skills", "1000", "-o", str(config)]) == 0
    assert main(["budget", "--config", str(config)]) == 0
    assert main(["run", "--config", str(config), "--minutes", "5", "--out", str(tmp_path / "run")]) == 0
    assert (tmp_path / "run" / "summary.json").exists()
    robot = load_robot(config)
    assert len(robot.skills) == 1004
    assert robot.persist.sectors == 52  # its store holds two snapshots (scale's [persist])
    assert dataclasses.replace(robot, skills=robot.skills[:5], persist=load_robot().persist) == load_robot()


def test_the_capacity_figures_docs_memory_md_quotes_are_the_built_in_robots():
    """docs/memory.md: the capacity line's count and bytes for the built-in robot, and the two
    generated robots around it (one fits with the bytes it says to spare, one more does not)."""
    from pathlib import Path

    text = " ".join((Path(__file__).resolve().parents[2] / "docs" / "memory.md").read_text().split())
    m = re.search(r"under `compact` the line says ([\d,]+) more ML skills \((\d+) B each\), a generated robot "
                  r"with ([\d,]+) ML skills fits with (\d+) B to spare and one with ([\d,]+) does not", text)
    assert m, "docs/memory.md no longer quotes the capacity line's figures"
    count, each, fits_n, spare, over_n = (int(v.replace(",", "")) for v in m.groups())
    robot = load_robot()
    memory = robot.memory
    cap = skill_capacity(robot, "ML", memory, memory.budget_bytes)
    assert (cap.count, cap.instance_bytes) == (count, each)
    assert (fits_n, over_n) == (count + 1, count + 2)  # the template ML and its copies
    assert memory.budget_bytes - plan_total(with_copies(robot, "ML", count), memory) == spare
    assert plan_total(with_copies(robot, "ML", count + 1), memory) > memory.budget_bytes


def test_copies_skip_the_names_the_robot_has_already(tmp_path, capsys):
    """A config of its own may already name a skill ML_1: the copies are ML_2, ML_3, ... and the
    written config loads, where it was refused as holding two skills ML_1."""
    config = tmp_path / "robot.toml"
    config.write_text(BASE_TEXT.replace('name = "ML"\n', 'name = "ML_1"\n', 1) + BASE_TEXT[BASE_TEXT.index(
        "# MOVE [LINEAR]"):BASE_TEXT.index("# MOVE [ANGULAR]")])
    robot = load_robot(config)
    assert [s.name for s in robot.skills] == ["AML", "AMA", "ML_1", "MA", "MS", "ML"]
    assert [s.name for s in with_copies(robot, "ML", 3).skills[6:]] == ["ML_2", "ML_3", "ML_4"]
    out = tmp_path / "scaled.toml"
    assert main(["scale", "--skills", "4", "--config", str(config), "-o", str(out)]) == 0
    assert load_robot(out) == with_copies(robot, "ML", 3)


@pytest.mark.parametrize("template, problem", [
    ("M" * 30, f"its copy {'M' * 30}_1 is 32 characters; at most 31"),
    ("ML_", "its copy ML__1 is reserved to the C implementation: a double underscore (or --), or _ (or -) and a capital"),
])
def test_a_template_whose_copies_names_break_the_naming_rule_is_refused_naming_it(tmp_path, capsys, template, problem):
    config = tmp_path / "robot.toml"
    config.write_text(BASE_TEXT.replace('"ML"', f'"{template}"'))
    out = tmp_path / "scaled.toml"
    assert main(["scale", "--skills", "3", "--template", template, "--config", str(config), "-o", str(out)]) == 2
    assert capsys.readouterr().err == (f"tinydsm scale: error: --template = '{template}': {problem}: "
                                       "rename the template\n")
    assert not out.exists()


def test_copies_skip_a_name_whose_c_identifier_the_robot_has(tmp_path, capsys):
    """ML-1 and ML_1 are one C identifier, which generate refuses: the copies start at ML_2."""
    config = tmp_path / "robot.toml"
    config.write_text(BASE_TEXT.replace('"AMA"', '"ML-1"'))
    out = tmp_path / "scaled.toml"
    assert main(["scale", "--skills", "3", "--config", str(config), "-o", str(out)]) == 0
    assert [s.name for s in load_robot(out).skills][5:] == ["ML_2", "ML_3"]
    assert main(["generate", "--config", str(out), "-o", str(tmp_path / "fw")]) == 0


def test_a_config_whose_skills_are_one_inline_array_is_scaled(tmp_path, capsys):
    """TOML lets a config give its skills as `skills = [{ ... }, ...]`, which appended [[skills]]
    tables cannot extend: the config is written again with its skills as tables, the same robot."""
    doc = tomllib.loads(BASE_TEXT)
    skills = doc.pop("skills")
    config = tmp_path / "inline.toml"
    config.write_text("skills = [\n" + "".join(f"  {toml_value(s)},\n" for s in skills) + "]\n"
                      + "".join(f"{k} = {toml_value(v)}\n" for k, v in doc.items()))
    robot = load_robot(config)
    assert robot == dataclasses.replace(load_robot(), name=robot.name)
    out = tmp_path / "scaled.toml"
    assert main(["scale", "--skills", "3", "--config", str(config), "-o", str(out)]) == 0
    assert load_robot(out) == with_copies(robot, "ML", 2)


def test_scale_writes_a_store_for_two_snapshots_so_budget_and_generate_take_it(tmp_path, capsys):
    """The default four sectors hold two snapshots up to a 8,168 B image: a larger robot gets
    the [persist] sectors two of its snapshots need (the fewest), and budget takes it; a base
    with a [persist] table of its own keeps it, and budget names what it needs."""
    from tinydsm.model import persist
    from tinydsm.model.agent import memory_map
    from tinydsm.plan.report import budget_report
    from tinydsm.model.persist import min_sectors

    config = tmp_path / "s100.toml"
    assert main(["scale", "--skills", "100", "-o", str(config)]) == 0
    robot = load_robot(config)
    image = budget_report(memory_map(robot)).total_bytes
    need = min_sectors(image)
    assert robot.persist.sectors == need > 4 and config.read_text().endswith(f"sectors = {need}\n")
    persist.geometry(0, need * persist.SECTOR, image)  # two snapshots fit
    with pytest.raises(ValueError, match="needs two"):
        persist.geometry(0, (need - 1) * persist.SECTOR, image)  # and one sector less does not
    assert main(["budget", "--config", str(config)]) == 0
    small = tmp_path / "s10.toml"
    assert main(["scale", "--skills", "10", "-o", str(small)]) == 0 and "[persist]" not in small.read_text()
    own = tmp_path / "own.toml"
    own.write_text(config.read_text().replace(f"sectors = {need}", "sectors = 4"))
    assert main(["scale", "--config", str(own), "--skills", "1", "-o", str(tmp_path / "s.toml")]) == 0
    assert load_robot(tmp_path / "s.toml").persist.sectors == 4
    capsys.readouterr()
    assert main(["budget", "--config", str(tmp_path / "s.toml")]) == 2
    assert f"set [persist] sectors = {need} or more" in capsys.readouterr().err
