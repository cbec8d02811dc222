"""Per-module regions (tinydsm.model.memory.regions) and the budget report (tinydsm.plan.report):
exact-fit compact arenas, the paper's 64 B inflation, resource balancing, capacity, overflow."""

from __future__ import annotations

import json

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tinydsm.model.errors import BudgetError
from tinydsm.model.layout import INT32, INT64, UINT8, UINT16, UINT32, Layout, Record
from tinydsm.plan.report import Capacity, budget_report, format_table, to_json
from tinydsm.model.memory import BuddyAllocator, MemoryConfig, MemoryMap, Module, PlanError, Request

AGENT = Layout("AgentState", [("step", UINT32), ("words", INT32, 69)])  # 280 B
SAS = Layout("SasState", [("words", INT32, 210)])  # 840 B
SCHED = Layout("SchedulerState", [("words", INT32, 182)])  # 728 B
SKILL = Layout("SkillState", [("id", UINT8), ("fitness", INT32, 23)])  # 96 B
#: A small learner record, as the paper's learners are made of (16 B).
LEARNER = Layout("SaLearnerState", [("t", INT32), ("best", INT32), ("cur", INT32),
                                    ("step", UINT16), ("n", UINT8)])
WIDE = Layout("Wide", [("q", INT64), ("c", UINT8)])  # 16 B, 8-aligned
SKILLS = ("ML", "MA", "MS", "MLB", "MAB")

#: A capacity line as tinydsm.plan.capacity would give it (the report only renders it).
ML_CAPACITY = Capacity(skill="ML", count=12, instance_bytes=96)


def millirobot_plan(learners_per_skill: int = 4) -> list[Request]:
    plan = [Request(Module.AGENT, AGENT, "agent", "startup"),
            Request(Module.SAS, SAS, "sas", "startup"),
            Request(Module.SCHEDULER, SCHED, "scheduler", "startup")]
    for s in SKILLS:
        plan.append(Request(Module.SKILLS, SKILL, f"skill:{s}", f"skill:{s}"))
        if s != "MS":  # MS has no learner
            plan += [Request(Module.LEARNERS, LEARNER, f"skill:{s}/learner{i}", f"skill:{s}",
                             releasable=True) for i in range(learners_per_skill)]
    return plan


def allocate_all(mm: MemoryMap) -> dict[str, Record]:
    records = mm.alloc_phase("startup")
    for s in SKILLS:
        records.update(mm.alloc_phase(f"skill:{s}"))
    return records


def planned(mm: MemoryMap, tag: str) -> Request:
    return next(r for r in mm.planned() if r.tag == tag)


def copies(instance: list[Request], k: int) -> list[Request]:
    return [Request(r.module, r.layout, f"{r.tag}#{i}", f"{r.phase}#{i}", r.releasable)
            for i in range(k) for r in instance]


def test_the_test_layouts_have_the_sizes_they_claim():
    assert (AGENT.size, SAS.size, SCHED.size, SKILL.size, LEARNER.size) == (280, 840, 728, 96, 16)


# --- compact -----------------------------------------------------------------------------


def test_compact_arenas_are_exact_fit():
    mm = MemoryMap(millirobot_plan(), MemoryConfig())
    allocate_all(mm)
    mm.check_invariants()
    for module, arena in mm.arenas.items():
        assert arena.top == arena.size, module
    report = budget_report(mm)
    assert report.unallocated_bytes == 0
    assert mm.in_use_bytes() == report.total_bytes == len(mm.sram)
    rows = {r.name: r for r in report.rows}
    assert rows["Learners"].requested_bytes == rows["Learners"].used_bytes == 16 * 16
    assert rows["Agent"].count == 1 and rows["Skills"].count == 5 and rows["Learners"].count == 16


def test_compact_rounds_only_to_the_alignment():
    odd = Layout("Odd", [("a", UINT32), ("b", UINT8)])  # 8 B
    tiny = Layout("Tiny", [("a", UINT8, 3)])  # 3 B -> 8 B at alignment 8, 4 B at alignment 4
    plan = [Request(Module.SAS, odd, "odd", "startup"), Request(Module.SAS, tiny, "tiny", "startup")]
    assert {r.name: r.used_bytes for r in budget_report(MemoryMap(plan, MemoryConfig())).rows}["SAS"] == 16
    mm4 = MemoryMap(plan, MemoryConfig(alignment=4))
    assert {r.name: r.used_bytes for r in budget_report(mm4).rows}["SAS"] == 12


def test_an_8_aligned_record_stays_aligned_when_the_alignment_is_4():
    plan = [Request(Module.AGENT, Layout("T", [("c", UINT8, 3)]), "a", "startup"),
            Request(Module.AGENT, WIDE, "b", "startup")]
    mm = MemoryMap(plan, MemoryConfig(alignment=4))
    records = mm.alloc_phase("startup")
    assert records["b"].base % 8 == 0


@pytest.mark.parametrize("policy", ["compact", "paper"])
def test_records_are_zeroed_disjoint_views_inside_their_module_region(policy):
    mm = MemoryMap(millirobot_plan(), MemoryConfig(policy=policy))
    for span in mm.regions:  # stale bytes where arena records will go (not the heap's links)
        if span.allocator == "arena":
            mm.sram[span.base:span.end] = b"\xAA" * span.size
    records = allocate_all(mm)
    spans = sorted((r.base, r.base + r.layout.size) for r in records.values())
    assert all(a[1] <= b[0] for a, b in zip(spans, spans[1:]))
    regions = {s.name: s for s in mm.regions}
    for tag, rec in records.items():
        assert rec.buf is mm.sram and rec.base % rec.layout.align == 0
        assert rec.bytes() == bytes(rec.layout.size)
        module = planned(mm, tag).module.value
        region = next(s for s in regions.values() if module in s.modules)
        assert region.base <= rec.base and rec.base + rec.layout.size <= region.end
    records["agent"].set("words", -7, 3)
    assert Record(mm.sram, records["agent"].base, AGENT).get("words", 3) == -7
    mm.check_invariants()


def test_regions_are_laid_out_in_order_from_address_zero():
    mm = MemoryMap(millirobot_plan(), MemoryConfig())
    names = [s.name for s in mm.regions]
    assert names == ["Agent", "Skills", "Learners", "SAS", "Scheduler", "MM"]
    assert mm.regions[0].base == 0
    for a, b in zip(mm.regions, mm.regions[1:]):
        assert b.base == a.end and b.base % 8 == 0


# --- paper -------------------------------------------------------------------------------


def test_paper_policy_rounds_small_learner_records_up_to_64_bytes():
    report = budget_report(MemoryMap(millirobot_plan(), MemoryConfig(policy="paper")))
    learners = {r.name: r for r in report.rows}["Learners"]
    assert learners.requested_bytes == 16 * 16
    assert learners.used_bytes == 16 * 64
    assert learners.used_bytes / learners.requested_bytes == 4.0  # the paper's ~4x
    compact = {r.name: r for r in budget_report(MemoryMap(millirobot_plan(), MemoryConfig())).rows}
    assert compact["Learners"].used_bytes == 16 * 16


def test_paper_policy_keeps_skills_in_an_arena_and_the_rest_in_one_buddy_heap():
    mm = MemoryMap(millirobot_plan(), MemoryConfig(policy="paper"))
    assert [(s.name, s.allocator) for s in mm.regions] == [
        ("Heap", "buddy"), ("Skills", "arena"), ("MM", "metadata")]
    rows = {r.name: r for r in budget_report(mm).rows}
    assert rows["Skills"].used_bytes == 5 * 96  # the arena: no rounding beyond 8 B
    assert rows["Agent"].used_bytes == 512 and rows["SAS"].used_bytes == 1024
    heap = mm.buddy
    assert heap is not None
    # MM: the buddy's metadata, the Skills arena's 16 B header and the 8 B MemoryStats
    assert rows["MM"].requested_bytes == heap.metadata_bytes() + 16 + 8


def brute_force_heap(sizes: list[int], min_block: int = 64) -> int:
    heap = min_block
    while True:
        a = BuddyAllocator(heap, min_block)
        if all(a.alloc(n).ok for n in sizes):
            return heap
        heap *= 2


@given(st.lists(st.integers(1, 3000), min_size=1, max_size=30))
def test_the_paper_heap_is_the_smallest_power_of_two_that_holds_the_plan(sizes):
    plan = [Request(Module.SAS, Layout(f"R{i}", [("b", UINT8, n)]), f"r{i}", "startup")
            for i, n in enumerate(sizes)]
    mm = MemoryMap(plan, MemoryConfig(policy="paper"))
    assert mm.buddy is not None and mm.buddy.heap_bytes == brute_force_heap(sizes)
    mm.alloc_phase("startup")  # and the real heap does hold it
    mm.check_invariants()


def test_an_explicit_heap_too_small_for_the_plan_is_a_budget_error():
    with pytest.raises(BudgetError) as info:
        MemoryMap(millirobot_plan(), MemoryConfig(policy="paper", buddy_heap_bytes=1024))
    assert info.value.key == "memory.buddy_heap_bytes" and info.value.value == 1024


# --- resource balancing ------------------------------------------------------------------


@pytest.mark.parametrize("policy", ["compact", "paper"])
def test_release_lowers_in_use_and_reacquire_restores_it_under_the_peak(policy):
    mm = MemoryMap(millirobot_plan(), MemoryConfig(policy=policy))
    records = allocate_all(mm)
    full = mm.in_use_bytes()
    assert mm.peak_bytes() == full
    learners = [t for t in records if "/learner" in t]
    block = 16 if policy == "compact" else 64
    for i, tag in enumerate(learners, 1):
        mm.release(records[tag])
        assert mm.in_use_bytes() == full - i * block
        mm.check_invariants()
    assert mm.peak_bytes() == full
    for r in mm.planned():
        if r.releasable:
            rec = mm.reacquire(r)
            assert rec.bytes() == bytes(r.layout.size)  # fresh, zeroed
            assert mm.in_use_bytes() <= mm.peak_bytes() == full
    assert mm.in_use_bytes() == full
    mm.check_invariants()


def test_compact_reacquire_gives_back_the_same_slot_zeroed():
    mm = MemoryMap(millirobot_plan(), MemoryConfig())
    records = allocate_all(mm)
    rec = records["skill:ML/learner0"]
    rec.set("best", 1234)
    mm.release(rec)
    again = mm.reacquire(planned(mm, "skill:ML/learner0"))
    assert again.base == rec.base and again.get("best") == 0


@given(st.lists(st.tuples(st.booleans(), st.integers(0, 15)), max_size=60),
       st.sampled_from(["compact", "paper"]))
def test_any_release_reacquire_sequence_stays_within_the_worst_case(ops, policy):
    mm = MemoryMap(millirobot_plan(), MemoryConfig(policy=policy))
    records = allocate_all(mm)
    learners = [r for r in mm.planned() if r.releasable]
    total = budget_report(mm).total_bytes
    peak = mm.peak_bytes()
    for release, i in ops:
        r = learners[i]
        if release and r.tag in records:
            mm.release(records.pop(r.tag))
        elif not release and r.tag not in records:
            records[r.tag] = mm.reacquire(r)
        mm.check_invariants()
        assert mm.in_use_bytes() <= mm.peak_bytes() == peak <= total


def test_release_refusals_are_plan_errors():
    mm = MemoryMap(millirobot_plan(), MemoryConfig())
    records = allocate_all(mm)
    with pytest.raises(PlanError, match="not releasable"):
        mm.release(records["agent"])
    mm.release(records["skill:ML/learner0"])
    with pytest.raises(PlanError, match="not live"):
        mm.release(records["skill:ML/learner0"])
    with pytest.raises(PlanError, match="not released"):
        mm.reacquire(planned(mm, "skill:ML/learner1"))
    off = MemoryMap(millirobot_plan(), MemoryConfig(resource_balancing=False))
    recs = allocate_all(off)
    with pytest.raises(PlanError, match="balancing is off"):
        off.release(recs["skill:ML/learner0"])


def test_off_plan_requests_are_plan_errors():
    plan = millirobot_plan()
    mm = MemoryMap(plan, MemoryConfig())
    with pytest.raises(PlanError, match="unplanned"):
        mm.alloc(Request(Module.AGENT, AGENT, "extra", "startup"))
    with pytest.raises(PlanError, match="differs"):
        mm.alloc(Request(Module.AGENT, SAS, "agent", "startup"))
    mm.alloc(plan[0])
    with pytest.raises(PlanError, match="already"):
        mm.alloc(plan[0])
    with pytest.raises(PlanError, match="duplicate"):
        MemoryMap(plan + plan[:1], MemoryConfig())
    with pytest.raises(PlanError, match="MM"):
        MemoryMap([Request(Module.MM, AGENT, "mm", "startup")], MemoryConfig())


def test_requests_are_validated():
    with pytest.raises(ValueError, match="phase"):
        Request(Module.AGENT, AGENT, "a", "later")
    with pytest.raises(ValueError, match="releasable"):
        Request(Module.AGENT, AGENT, "a", "startup", releasable=True)
    assert Request(Module.SKILLS, SKILL, "s", "skill:ML").skill == "ML"


# --- capacity and budget -------------------------------------------------------------------


def test_the_default_budget_is_264_kib_minus_16_kib():
    report = budget_report(MemoryMap(millirobot_plan(), MemoryConfig()))
    assert report.budget_bytes == 253_952
    assert report.headroom_bytes == 253_952 - report.total_bytes and report.fits
    assert report.overflow is None and report.overflow_line() is None


@pytest.mark.parametrize("policy, region", [("compact", "Learners"), ("paper", "Heap")])
def test_an_over_budget_report_names_the_region_that_does_not_fit(policy, region):
    mm = MemoryMap(millirobot_plan(learners_per_skill=40), MemoryConfig(policy=policy))
    regions = {s.name: s for s in mm.regions}
    budget = regions[region].end - 1  # everything before it fits, it does not
    report = budget_report(mm, budget_bytes=budget)
    assert not report.fits and report.headroom_bytes < 0
    assert report.overflow is not None and report.overflow.name == region
    table = format_table(report)
    assert table.splitlines()[-1].startswith(f"Does not fit: region {region} ")
    assert to_json(report)["overflow_region"] == region


def test_a_budget_below_the_startup_is_an_over_budget_report_and_a_non_positive_one_an_error():
    mm = MemoryMap(millirobot_plan(), MemoryConfig())
    report = budget_report(mm, budget_bytes=1000)
    assert not report.fits and report.startup_bytes > 1000
    assert f"the startup allocations alone need {report.startup_bytes:,} B" in report.overflow_line()
    with pytest.raises(BudgetError) as info:
        budget_report(mm, budget_bytes=0)
    assert info.value.key == "budget_bytes"


@pytest.mark.parametrize("kwargs, key", [
    ({"policy": "buddy"}, "memory.policy"),
    ({"alignment": 3}, "memory.alignment"),
    ({"policy": "paper", "alignment": 128}, "memory.buddy_min_block"),  # 64 < alignment
    ({"policy": "paper", "buddy_heap_bytes": 32}, "memory.buddy_heap_bytes"),  # < min block
    ({"buddy_min_block": 48}, "memory.buddy_min_block"),
    ({"buddy_min_block": 0}, "memory.buddy_min_block"),
    ({"buddy_heap_bytes": 1000}, "memory.buddy_heap_bytes"),
    # a heap the SRAM cannot hold is refused before sizing allocates its bytes (2 GiB: a MemoryError)
    ({"policy": "paper", "buddy_heap_bytes": 1 << 31, "buddy_min_block": 1 << 20}, "memory.buddy_heap_bytes"),
    ({"policy": "paper", "buddy_heap_bytes": 1 << 19}, "memory.buddy_heap_bytes"),  # 512 KiB > 264 KiB
    ({"sram_bytes": 0}, "memory.sram_bytes"),
    ({"sdk_reserved_bytes": 270_336}, "memory.sdk_reserved_bytes"),
    ({"sdk_reserved_bytes": -1}, "memory.sdk_reserved_bytes"),
    ({"resource_balancing": 1}, "memory.resource_balancing"),
])
def test_bad_memory_settings_are_budget_errors_naming_the_key(kwargs, key):
    with pytest.raises(BudgetError) as info:
        MemoryConfig(**kwargs)
    assert info.value.key == key


def test_buddy_settings_only_constrain_the_paper_policy():
    cfg = MemoryConfig(alignment=128)  # compact: the 64 B min block is not used
    mm = MemoryMap(millirobot_plan(), cfg)
    assert all(s.base % 128 == 0 for s in mm.regions)


# --- the report's two forms --------------------------------------------------------------


def test_format_table_has_a_header_aligned_rows_a_total_and_the_summary_lines():
    plan = millirobot_plan()
    report = budget_report(MemoryMap(plan, MemoryConfig(policy="paper")), ML_CAPACITY)
    lines = format_table(report).splitlines()
    assert lines[1].split() == ["Module", "Requested", "Used", "Count", "Share"]
    table = lines[1:lines.index(next(x for x in lines if x.startswith("Total"))) + 1]
    assert len({len(x) for x in table}) == 1  # every row as wide as the header
    names = [x.split()[0] for x in table[2:] if not x.startswith("-")]
    assert names == ["Agent", "Skills", "Learners", "SAS", "Scheduler", "MM", "(unallocated)",
                     "Total"]
    assert any(x.startswith("Budget") and "253,952" in x for x in lines)
    assert any(x.startswith("Headroom") for x in lines)
    assert any(x.startswith("Capacity") and "ML" in x for x in lines)
    total = next(x for x in lines if x.startswith("Total"))
    assert f"{report.total_bytes:,}" in total


def test_to_json_carries_the_same_numbers_and_serialises():
    plan = millirobot_plan()
    report = budget_report(MemoryMap(plan, MemoryConfig()), ML_CAPACITY)
    data = json.loads(json.dumps(to_json(report)))
    assert [m["name"] for m in data["modules"]] == ["Agent", "Skills", "Learners", "SAS",
                                                    "Scheduler", "MM"]
    assert sum(m["used_bytes"] for m in data["modules"]) + data["unallocated_bytes"] == \
        data["total_bytes"] == report.total_bytes
    assert data["headroom_bytes"] == report.headroom_bytes and data["fits"] is True
    assert data["capacity"]["count"] == report.capacity.count
    assert sum(m["share"] for m in data["modules"]) == pytest.approx(100.0)
