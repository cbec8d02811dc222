"""The budget report's records (tinydsm.plan.report.PlacedRecord via MemoryMap.report),
its persistent/releasable split, its versioned JSON and the field table of docs/memory.md."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tinydsm.model.agent import plan_allocations
from tinydsm.config.robot import load_robot
from tinydsm.model.layout import INT64, UINT8, Layout
from tinydsm.model.memory import PLAN_MODULES, MemoryConfig, MemoryMap, Module, Request
from tinydsm.plan.report import SCHEMA_VERSION, Capacity, RunUsage, budget_report, format_table, to_json

DOCS = Path(__file__).resolve().parents[2] / "docs" / "memory.md"
POLICIES = ("compact", "paper")

#: A capacity line as tinydsm.plan.capacity would give it (the report only renders it).
ML_CAPACITY = Capacity(skill="ML", count=12, instance_bytes=96)


def robot_plan() -> list[Request]:
    return plan_allocations(load_robot())


@pytest.mark.parametrize("policy", POLICIES)
def test_each_record_is_where_the_map_allocates_it(policy):
    plan = robot_plan()
    cfg = MemoryConfig(policy=policy)
    report = budget_report(MemoryMap(plan, cfg))
    mm = MemoryMap(plan, cfg)
    held = {r.tag: mm.alloc(r) for r in plan}
    placed = {p.tag: p for p in report.records}
    for r in plan:
        assert placed[r.tag].address == held[r.tag].base
        assert placed[r.tag].requested_bytes == r.layout.size
        assert placed[r.tag].releasable == r.releasable
    assert sum(p.allocated_bytes for p in report.records) == mm.in_use_bytes() == report.allocated_bytes


def _plans():
    """Small random plans: a few records per module, odd sizes, some 8-aligned."""
    layouts = st.sampled_from([Layout("B3", [("b", UINT8, 3)]), Layout("B17", [("b", UINT8, 17)]),
                               Layout("Q", [("q", INT64), ("c", UINT8)]),
                               Layout("B100", [("b", UINT8, 100)])])
    entry = st.tuples(st.sampled_from(PLAN_MODULES), layouts, st.sampled_from(["startup", "skill:X",
                                                                                 "skill:Y"]))
    return st.lists(entry, min_size=1, max_size=12)


@given(entries=_plans(), policy=st.sampled_from(POLICIES))
def test_records_tile_their_regions_without_overlap_in_address_order(entries, policy):
    plan = [Request(m, layout, f"r{i}", phase, releasable=m is Module.LEARNERS and phase != "startup")
            for i, (m, layout, phase) in enumerate(entries)]
    report = budget_report(MemoryMap(plan, MemoryConfig(policy=policy)))
    regions = {s.name: s for s in report.regions}
    records = report.records
    assert [p.address for p in records] == sorted(p.address for p in records)
    for p, nxt in zip(records, records[1:]):
        assert p.address + p.allocated_bytes <= nxt.address
    for p in records:
        span = regions[p.region]
        assert span.base <= p.address and p.address + p.allocated_bytes <= span.end
        assert p.module in span.modules and p.padding_bytes >= 0
    mm = [p for p in records if p.module == "MM"]
    assert sum(p.allocated_bytes for p in mm) == regions["MM"].size
    by_module = {r.name: r.used_bytes for r in report.rows}
    for name, used in by_module.items():
        assert sum(p.allocated_bytes for p in records if p.module == name) == used
    assert report.persistent_bytes + report.releasable_bytes == report.allocated_bytes
    assert report.allocated_bytes + report.unallocated_bytes == report.total_bytes


@pytest.mark.parametrize("balancing", [True, False])
def test_releasable_is_what_balancing_may_give_back(balancing):
    plan = robot_plan()
    report = budget_report(MemoryMap(plan, MemoryConfig(resource_balancing=balancing)))
    learners = {r.name: r.used_bytes for r in report.rows}["Learners"]  # compact: all releasable
    assert report.learner_record_bytes == learners
    assert report.releasable_bytes == (learners if balancing else 0)
    assert report.persistent_bytes == report.allocated_bytes - report.releasable_bytes


def test_the_detail_table_lists_the_records_and_ends_before_the_overflow_line():
    report = budget_report(MemoryMap(robot_plan(), MemoryConfig()), budget_bytes=500)
    lines = format_table(report, detail=True).splitlines()
    start = lines.index(f"Records in address order ({len(report.records)})")
    table = lines[start + 1:-1]
    assert table[0].split() == ["Address", "Region", "Module", "Tag", "Layout", "Phase", "Held",
                                "Requested", "Allocated", "Padding"]
    assert len({len(x) for x in table[:3]}) == 1  # head, rule and first row equally wide
    assert table[-1].split() == ["Total", f"{sum(p.requested_bytes for p in report.records):,}",
                                 f"{report.allocated_bytes:,}",
                                 f"{sum(p.padding_bytes for p in report.records):,}"]
    assert lines[-1].startswith("Does not fit: region ")
    assert "Records in address order" not in format_table(report)


def test_json_is_versioned_rounds_shares_and_carries_records_only_with_detail():
    plan = robot_plan()
    report = budget_report(MemoryMap(plan, MemoryConfig(policy="paper")), ML_CAPACITY)
    data = json.loads(json.dumps(to_json(report)))
    assert data["schema_version"] == SCHEMA_VERSION == 1 and "records" not in data
    assert all(m["share"] == round(m["share"], 1) for m in data["modules"])
    assert any(m["share"] != r.share for m, r in zip(data["modules"], report.rows))  # rounded
    detail = to_json(report, detail=True)["records"]
    assert [d["tag"] for d in detail] == [p.tag for p in report.records]
    assert all(d["padding_bytes"] == d["allocated_bytes"] - d["requested_bytes"] for d in detail)


def test_capacity_names_what_limits_it_in_table_and_json():
    plan = robot_plan()
    report = budget_report(MemoryMap(plan, MemoryConfig()), ML_CAPACITY)
    assert report.capacity is not None and report.capacity.limited_by == "memory"
    other = dataclasses.replace(report, capacity=Capacity(skill="ML", count=7, instance_bytes=72,
                                                          limited_by="representation"))
    assert "7 more ML skills (limited by representation; 72 B each" in format_table(other)
    assert to_json(other)["capacity"]["limited_by"] == "representation"


def documented_fields(heading: str) -> set[str]:
    """The fields of the JSON schema table under ``### <heading>`` in docs/memory.md.

    A field documented as "`{a, b, delta}` ..." also documents its a, b and delta.
    """
    section = DOCS.read_text().split(f"\n### {heading}", 1)[1].split("\n#", 1)[0]
    out = set()
    for line in section.splitlines():
        m = re.match(r"\| `([a-z_.\[\]]+)` \| [^|]+ \| ([^|]+) \|", line)
        if m:
            out.add(m.group(1))
            if m.group(2).startswith("`{a, b, delta}`"):
                out |= {f"{m.group(1)}.{k}" for k in ("a", "b", "delta")}
    return out


def paths(data: object, prefix: str = "") -> set[str]:
    """Every field path of a JSON value: a.b for objects, a[].b for arrays of objects."""
    out = set()
    if isinstance(data, dict):
        for k, v in data.items():
            path = f"{prefix}.{k}" if prefix else k
            out.add(path)
            out |= paths(v, path)
    elif isinstance(data, list):
        for v in data:
            out |= paths(v, f"{prefix}[]")
    return out


def test_every_json_field_is_documented_in_docs_memory_md():
    plan = robot_plan()
    report = budget_report(MemoryMap(plan, MemoryConfig()), ML_CAPACITY)
    report = dataclasses.replace(report, robot="millirobot", run=RunUsage(
        trace="t.jsonl", steps=1, policy="compact", peak_bytes=1, final_bytes=1,
        recorded_peak_bytes=1, recorded_final_bytes=1))
    fields = paths(to_json(report, detail=True))
    documented = documented_fields("JSON report")
    assert fields == documented, (sorted(fields - documented), sorted(documented - fields))


def test_every_diff_field_is_documented_in_docs_memory_md():
    from tinydsm.plan.diff import diff_reports

    plan = robot_plan()
    a, b = (json.loads(json.dumps(to_json(budget_report(MemoryMap(plan, MemoryConfig(policy=p)), ML_CAPACITY))))
            for p in POLICIES)
    fields = paths(diff_reports(a, b))
    documented = documented_fields("JSON diff")
    assert fields == documented, (sorted(fields - documented), sorted(documented - fields))


def layout_rows() -> list[tuple[list[str], str]]:
    """docs/memory.md's record table: each row's layout names (``{k}`` a number) and its C layout cell."""
    section = DOCS.read_text().split("\n## Layouts", 1)[1].split("\n## ", 1)[0]
    rows = [ln.strip("|").split("|") for ln in section.splitlines() if ln.startswith("| `")]
    return [(re.findall(r"`([^`]+)`", r[0]), r[3].strip()) for r in rows]


def test_the_record_table_names_every_layout_of_the_built_in_robot_with_its_fields_and_size():
    """Every record the built-in robot's plan holds is a row, every field of it is named in the row,
    and the row's size (`N B`, or `N + M B` for two names) is the layout's; a learner's record is
    the robot's under that learner."""
    plans = [plan_allocations(load_robot().with_learner(k)) for k in ("sa", "q", "random")]
    layouts = {r.layout.name: r.layout for plan in plans for r in plan}
    unnamed = {r.layout.name for r in plans[0]}
    for names, cell in layout_rows():
        size = re.search(r": ([\d +]+) B$", cell)
        sizes = [int(v) for v in size.group(1).split("+")] if size else [None] * len(names)
        assert len(sizes) == len(names), cell
        for name, want in zip(names, sizes):
            pattern = re.compile(re.sub(r"\\\{\w+\\\}", r"\\d+", re.escape(name)))
            named = [v for k, v in layouts.items() if pattern.fullmatch(k)]
            assert named, f"docs/memory.md names {name}, a record the robot does not hold"
            for lay in named:
                unnamed.discard(lay.name)
                assert [f.name for f in lay if not re.search(rf"\b{f.name}\b", cell)] == [], (lay.name, cell)
                assert want in (None, lay.size), (lay.name, lay.size, cell)
    assert unnamed == set(), f"records of the plan with no row in docs/memory.md: {sorted(unnamed)}"
