"""The difference of two saved budget reports (tinydsm.plan.diff)."""

from __future__ import annotations

import json
from functools import lru_cache

import pytest

from tinydsm.model.agent import plan_allocations
from tinydsm.plan.capacity import skill_capacity
from tinydsm.config.robot import load_robot
from tinydsm.model.memory import MemoryConfig, MemoryMap
from tinydsm.plan.report import budget_report, to_json
from tinydsm.plan.diff import NotAReport, check_report, diff_reports, format_diff


@lru_cache(maxsize=None)
def _saved_text(policy: str, skill: str | None) -> str:
    robot, memory = load_robot(), MemoryConfig(policy=policy)
    cap = None if skill is None else skill_capacity(robot, skill, memory, memory.budget_bytes)
    return json.dumps(to_json(budget_report(MemoryMap(plan_allocations(robot), memory), cap)))


def saved(policy: str, skill: str | None = "ML") -> dict:
    """A report as `tinydsm budget --json` saves it (a fresh copy each call)."""
    return json.loads(_saved_text(policy, skill))


def test_a_saved_report_passes_the_check():
    check_report(saved("compact"))
    check_report(saved("paper", skill=None))


@pytest.mark.parametrize("change, words", [
    (lambda d: [d], "a JSON list, not an object"),
    (lambda d: dict(d, kind="other"), "not a budget report"),
    (lambda d: dict(d, kind="tinydsm.budget-diff"), "a budget diff"),
    (lambda d: dict(d, schema_version=2), "schema_version 2; this tinydsm reads 1"),
    (lambda d: dict(d, schema_version=True), "schema_version true"),
    (lambda d: dict(d, schema_version="1"), "schema_version '1'"),
    (lambda d: dict(d, headroom_bytes=None), "'headroom_bytes'"),
    (lambda d: dict(d, policy=3), "'policy'"),
    (lambda d: dict(d, modules={}), "'modules'"),
    (lambda d: dict(d, capacity={"skill": "ML"}), "'capacity'"),
])
def test_anything_else_is_refused_with_a_reason(change, words):
    with pytest.raises(NotAReport, match=words.replace("(", r"\(")):
        check_report(change(saved("compact")))


def test_deltas_are_b_minus_a_and_a_module_one_report_lacks_counts_zero():
    a, b = saved("compact"), saved("paper")
    b["modules"].append({"name": "Extra", "requested_bytes": 5, "used_bytes": 8})
    d = diff_reports(a, b, a_name="a.json", b_name="b.json")
    assert d["modules"][-1] == {"name": "Extra", "requested": {"a": 0, "b": 5, "delta": 5},
                                "used": {"a": 0, "b": 8, "delta": 8}}
    assert d["requested_bytes"]["delta"] == (sum(m["requested_bytes"] for m in b["modules"])
                                             - sum(m["requested_bytes"] for m in a["modules"]))
    assert d["headroom_bytes"]["delta"] == b["headroom_bytes"] - a["headroom_bytes"]
    assert d["capacity"] == {"skill_a": "ML", "skill_b": "ML", "a": a["capacity"]["count"],
                             "b": b["capacity"]["count"],
                             "delta": b["capacity"]["count"] - a["capacity"]["count"]}
    assert (d["a"]["file"], d["b"]["policy"]) == ("a.json", "paper")


def test_capacities_of_different_kinds_have_no_delta():
    a, b = saved("compact"), saved("compact", skill="MA")
    d = diff_reports(a, b)
    assert d["capacity"]["delta"] is None and d["capacity"]["skill_b"] == "MA"
    assert "different kinds: no delta" in format_diff(d)
    none = diff_reports(saved("compact", skill=None), saved("compact", skill=None))
    assert "not counted in either report" in format_diff(none)


def test_the_diff_table_is_aligned_and_signs_the_deltas():
    d = diff_reports(saved("compact"), saved("paper"))
    lines = format_diff(d).splitlines()
    table = lines[1:lines.index(next(x for x in lines if x.startswith("Total"))) + 1]
    assert len({len(x) for x in table}) == 1
    assert [x.split()[0] for x in table[2:] if not x.startswith("-")] == [
        "Agent", "Skills", "Learners", "SAS", "Scheduler", "MM", "Total"]
    headroom = next(x.split() for x in lines if x.startswith("Headroom"))
    assert headroom[-1] == f"{d['headroom_bytes']['delta']:+,}" and headroom[-1].startswith("-")



def test_the_used_column_adds_up_to_the_total_with_the_unallocated_heap():
    """Under paper the buddy heap's free part is a share of the total (millirobot-led: 448 B):
    the diff shows it as the report does, so each side's used bytes add up to its total."""
    from tinydsm.plan.report import budget_report as placed

    led = load_robot("examples/millirobot-led.toml")
    a = saved("compact")
    b = to_json(placed(MemoryMap(plan_allocations(led), MemoryConfig(policy="paper"))))
    assert b["unallocated_bytes"] > 0
    d = diff_reports(a, b)
    for side, report in (("a", a), ("b", b)):
        assert d["unallocated_bytes"][side] == report["unallocated_bytes"]
        assert (sum(m["used"][side] for m in d["modules"]) + d["unallocated_bytes"][side]
                == d["total_bytes"][side])
    row = next(x.split() for x in format_diff(d).splitlines() if x.startswith("(unallocated)"))
    assert row == ["(unallocated)", "-", "-", "-", "0", f"{b['unallocated_bytes']:,}",
                   f"{b['unallocated_bytes']:+,}"]
    del b["unallocated_bytes"]  # a report without the field: the total less the modules'
    assert diff_reports(a, b)["unallocated_bytes"]["b"] == d["unallocated_bytes"]["b"]


def test_the_diff_has_no_unallocated_row_when_neither_report_has_any():
    d = diff_reports(saved("compact"), saved("compact"))
    assert d["unallocated_bytes"] == {"a": 0, "b": 0, "delta": 0}
    assert "(unallocated)" not in format_diff(d)
