"""The generator (tinydsm/codegen/): deterministic output, a strict environment, every layout of the
plan derived (never listed), the one naming rule, and one ABI number on both sides."""

from __future__ import annotations

import dataclasses
import re

import jinja2
import pytest

from tinydsm.codegen import GENERATED_FILES, RUNTIME_ABI, render_all, write_all
from tinydsm.codegen.layouts import learner_layouts, robot_layouts
from tinydsm.codegen.render import environment, layouts_context, render
from tinydsm.model.agent import plan_allocations
from tinydsm.config.robot import load_robot
from tinydsm.model.errors import ConfigError
from tinydsm.model.layout import Layout


def robot(policy: str = "compact", **changes):
    r = load_robot()
    return dataclasses.replace(r, memory=dataclasses.replace(r.memory, policy=policy), **changes)


def struct_names(header: str) -> list[str]:
    return re.findall(r"^struct (\w+) \{", header, flags=re.M)


@pytest.mark.parametrize("policy", ["paper", "compact"])
def test_rendering_twice_gives_the_same_bytes(policy):
    assert render_all(robot(policy)) == render_all(robot(policy))
    assert list(render_all(robot(policy))) == list(GENERATED_FILES)


def test_writing_leaves_an_unchanged_file_untouched(tmp_path):
    paths = write_all(robot(), tmp_path)
    assert [p.name for p in paths] == list(GENERATED_FILES)
    stamps = [p.stat().st_mtime_ns for p in paths]
    write_all(robot(), tmp_path)
    assert [p.stat().st_mtime_ns for p in paths] == stamps
    rendered = render_all(robot())
    assert all(p.read_text() == rendered[p.name] for p in paths)


def test_the_environment_is_strict_and_whitespace_exact():
    env = environment()
    assert env.undefined is jinja2.StrictUndefined
    assert env.trim_blocks and env.lstrip_blocks and env.keep_trailing_newline
    context = layouts_context(robot())
    del context["structs"]
    with pytest.raises(jinja2.UndefinedError):
        render("dsm_layouts.hpp", context)


def test_the_banner_names_generator_and_config_and_has_no_timestamp():
    header = render_all(robot("paper"))["dsm_layouts.hpp"]
    first = header.splitlines()[:4]
    assert "millirobot" in first[0] and "paper" in first[0] and "codegen" in "".join(first)
    assert not re.search(r"\d{4}-\d\d-\d\d|\d\d:\d\d", header)
    assert f"#if TDSM_RUNTIME_ABI != {RUNTIME_ABI}\n#error regenerate" in header


@pytest.mark.parametrize("policy, meta", [
    ("paper", {"ArenaAllocator", "BuddyAllocator", "BuddyFreeLink", "MemoryStats"}),
    ("compact", {"ArenaAllocator", "LearnerSlots", "MemoryStats"})])
def test_every_layout_of_the_plan_and_of_mm_is_declared_once(policy, meta):
    r = robot(policy)
    names = struct_names(render_all(r)["dsm_layouts.hpp"])
    assert len(names) == len(set(names))
    planned = {q.layout.name for q in plan_allocations(r)}
    nested = {f.type.name for q in plan_allocations(r) for f in q.layout if isinstance(f.type, Layout)}
    assert nested == {"SkillHandle"}
    # the runtime's learners compile against every learner record, whatever the robot uses
    learners = {f"{kind}State{k}" for kind in ("Sa", "Q", "Random") for k in (1, 2)}
    assert set(names) == planned | nested | meta | learners | {"SnapshotHeader"}  # the flash snapshot's


def test_the_layouts_follow_the_plan_when_the_robot_changes():
    # Drop the sequence skills and their step lists: the header follows, nothing to edit.
    r = robot()
    atomic = tuple(s for s in r.skills if s.kind != "sequence")
    fewer = dataclasses.replace(r, skills=atomic)
    names = set(struct_names(render_all(fewer)["dsm_layouts.hpp"]))
    assert not any(n.startswith("SequenceSteps") for n in names)
    edges = sum(len(s.requires) for s in atomic)
    assert f"KgTable{len(atomic)}x{edges}" in names and f"SkillTable{len(atomic)}" in names


def test_the_learner_records_come_from_the_learners_layout_functions():
    from tinydsm.model.learners import annealing, qlearning

    r = robot()
    by_name = {layout.name: layout for layout in learner_layouts(r)}
    assert by_name["QState2"] is qlearning.layout(2, r.learner.q)
    assert by_name["SaState1"] is annealing.layout(1, r.learner.sa)
    assert by_name["QState2"].field("q").count == qlearning.n_actions(2)


def test_nested_layouts_come_before_their_users(monkeypatch):
    from tinydsm.model.layout import UINT8, UINT32, Layout
    from tinydsm.model.memory import Module, Request

    inner = Layout("Inner", [("a", UINT8)])
    outer = Layout("Outer", [("x", UINT32), ("inner", inner, 2)])
    monkeypatch.setattr("tinydsm.codegen.layouts.plan_allocations",
                        lambda r: [Request(Module.AGENT, outer, "agent/outer", "startup")])
    layouts, _ = robot_layouts(robot())
    assert [layout.name for layout in layouts][:2] == ["Inner", "Outer"]


def test_two_different_layouts_with_one_name_are_refused(monkeypatch):
    from tinydsm.model.layout import UINT8, UINT16, Layout
    from tinydsm.model.memory import Module, Request

    plan = [Request(Module.AGENT, Layout("Twin", [("a", UINT8)]), "agent/a", "startup"),
            Request(Module.AGENT, Layout("Twin", [("a", UINT16)]), "agent/b", "startup")]
    monkeypatch.setattr("tinydsm.codegen.layouts.plan_allocations", lambda r: plan)
    with pytest.raises(ValueError, match="Twin"):
        robot_layouts(robot())


@pytest.mark.parametrize("name", ["class", "2fast", "dsm_robot", "_Hidden", "a__b"])
def test_a_robot_name_that_is_no_c_identifier_is_refused_naming_the_key(name):
    with pytest.raises(ConfigError) as info:
        render_all(robot(name=name))
    assert info.value.key == "name"

