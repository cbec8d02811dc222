"""dsm_config.hpp/.cpp: the config's tables are the model's own integers and places, the
names pass the one naming rule, and a changed parameter changes the tables."""

from __future__ import annotations

import dataclasses
import re

import pytest

from tinydsm.codegen import render_all
from tinydsm.model.agent import Agent, plan_hash
from tinydsm.config.robot import load_robot
from tinydsm.model.errors import ConfigError
from tinydsm.model.kg import KnowledgeGraph


def robot(policy: str = "compact"):
    r = load_robot()
    return dataclasses.replace(r, memory=dataclasses.replace(r.memory, policy=policy))


def constant(text: str, name: str) -> int:
    return int(re.search(rf"constexpr uint32_t {name} = (\w+?)u;", text).group(1), 0)


@pytest.mark.parametrize("policy", ["paper", "compact"])
def test_the_image_constants_are_the_models(policy):
    r = robot(policy)
    agent = Agent(r, 0)
    header = render_all(r)["dsm_config.hpp"]
    assert constant(header, "IMAGE_BYTES") == len(agent.memory.sram)
    assert constant(header, "PLAN_HASH") == plan_hash(r, list(agent.memory.requests))
    assert constant(header, "N_RECORDS") == len(agent.memory.requests)
    assert f"using AgentState = layout::{agent.state.layout.name};" in header


def test_the_tables_hold_the_graph_and_the_plan():
    r = robot("paper")
    kg = KnowledgeGraph.from_robot(r)
    source = render_all(r)["dsm_config.cpp"]
    order = re.search(r"KG_ORDER\[\d+\] = \{ ([\d, ]+) \}", source).group(1)
    assert [int(v) for v in order.split(", ")] == list(kg.order)
    tags = re.findall(r"\},  // \d+: (\S+)", source)
    assert tags == [q.tag for q in Agent(r, 0).memory.requests]
    assert "c.regions.has_buddy = 1u;" in source


@pytest.mark.parametrize("policy", ["paper", "compact"])
def test_the_tables_write_the_runtimes_names_and_name_every_row_field(policy):
    source = render_all(robot(policy))["dsm_config.cpp"]
    for raw in ("4294967295", "65535u", "0xFFFFu", "255u", "2147483647", "2147483648"):
        assert raw not in source
    assert "s.base = NO_SKILL;" in source and "/*skill=*/NO_SKILL" in source and "/*slot=*/NO_SLOT" in source
    assert ("c.regions.arena_of[0] = NO_ARENA;" in source) == (policy == "paper")
    assert ("c.regions.slots = NO_PLAN;" in source) == (policy == "paper")
    assert "c.im.progress_min = Q16_MIN;" in source  # the default: no lower bound
    rows = re.findall(r"^    \{(/\*.*)\},  // ", source, re.M)
    assert rows and all(re.fullmatch(r"/\*\w+=\*/\S+(, /\*\w+=\*/\S+)*", row) for row in rows)
    assert all(row.startswith("/*size=*/") or row.startswith("/*meta=*/") for row in rows)


def test_a_changed_parameter_changes_only_its_table_entry():
    base = robot()
    changed = dataclasses.replace(base, im=dataclasses.replace(base.im, beta=base.im.beta + 1))
    a, b = render_all(base)["dsm_config.cpp"].splitlines(), render_all(changed)["dsm_config.cpp"].splitlines()
    diff = [(x, y) for x, y in zip(a, b) if x != y]
    assert diff == [(f"    c.im.beta = {base.im.beta};", f"    c.im.beta = {base.im.beta + 1};")]
    assert render_all(base)["dsm_config.hpp"] != render_all(changed)["dsm_config.hpp"]  # the plan hash


@pytest.mark.parametrize("name", ["2fast", "class", "dsm_skill", "a__b"])
def test_a_skill_name_that_is_no_identifier_is_refused_naming_its_key(name):
    base = robot()
    last = len(base.skills) - 1  # a skill no other requires, so only its name is wrong
    bad = dataclasses.replace(base, skills=(*base.skills[:last], dataclasses.replace(base.skills[last], name=name)))
    with pytest.raises(ConfigError) as err:
        render_all(bad)
    assert str(err.value).startswith(f"skills[{last}].name = ")


def test_the_store_s_constants_are_the_config_s_and_the_model_s():
    """dsm_config.hpp's flash store: [persist] offset, sectors and every_steps as the config gives
    them (the firmware's store.cpp reads nothing else), the snapshot's magic and version the model's."""
    from tinydsm.model import persist

    base = load_robot()
    for p in (base.persist, dataclasses.replace(base.persist, offset=base.persist.offset + 3 * 4096,
                                                sectors=base.persist.sectors + 2, every_steps=base.persist.every_steps + 7)):
        header = render_all(dataclasses.replace(base, persist=p))["dsm_config.hpp"]
        assert [constant(header, k) for k in ("PERSIST_OFFSET", "PERSIST_SECTORS", "PERSIST_EVERY_STEPS",
                                              "SNAPSHOT_MAGIC", "SNAPSHOT_VERSION")] == [
            p.offset, p.sectors, p.every_steps, persist.SNAPSHOT_MAGIC, persist.SNAPSHOT_VERSION]


def test_copies_of_a_skill_share_its_ranges_row():
    """RANGES holds each distinct set of learned ranges once: 995 copies of ML point at ML's
    rows, so the table is as long as the built-in robot's (flash the copies do not take)."""
    from tinydsm.plan.scale import with_copies

    def ranges(r):
        source = render_all(r)["dsm_config.cpp"]
        at = re.findall(r"s\.ranges = RANGES \+ (\d+);", source)
        return int(re.search(r"constexpr Range RANGES\[(\d+)\]", source).group(1)), [int(a) for a in at]

    base = load_robot()
    many = with_copies(base, "ML", 995)
    (n_base, at_base), (n_many, at_many) = ranges(base), ranges(many)
    ml = [s.name for s in base.skills].index("ML")
    assert n_many == n_base and len(at_many) == len(many.skills)
    copies = [i for i, s in enumerate(many.skills) if s.program.params == base.skills[ml].program.params]
    assert len(copies) >= 996 and {at_many[i] for i in copies} == {at_base[ml]}
