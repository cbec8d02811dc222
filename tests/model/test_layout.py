"""C struct layouts (tinydsm.model.layout): AAPCS offsets/sizes as GCC gives them on Cortex-M0+."""

from __future__ import annotations

import doctest

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tinydsm.model import layout as layout_module
from tinydsm.model.layout import (
    INT8,
    INT16,
    INT32,
    INT64,
    PTR,
    UINT8,
    UINT16,
    UINT32,
    UINT64,
    Layout,
    Record,
    align_up,
)

SCALARS = [INT8, UINT8, INT16, UINT16, INT32, UINT32, INT64, UINT64, PTR]


def test_the_layout_doctest_runs():
    result = doctest.testmod(layout_module)
    assert result.attempted > 0 and result.failed == 0


@pytest.mark.parametrize("fields, offsets, size, align", [
    # char + int64: the int64 goes to offset 8, the struct is 16 aligned to 8
    ([("c", UINT8), ("q", INT64)], [0, 8], 16, 8),
    # char + short + char: 0, 2, 4, size rounded to 6 (align 2)
    ([("a", INT8), ("s", INT16), ("b", INT8)], [0, 2, 4], 6, 2),
    # a pointer is 4 bytes, 4-aligned on the M0+
    ([("c", UINT8), ("p", PTR)], [0, 4], 8, 4),
    ([("p", PTR)], [0], 4, 4),
    # arrays: element alignment, size = count * element
    ([("c", UINT8), ("h", UINT16, 3), ("d", UINT8)], [0, 2, 8], 10, 2),
    ([("b", UINT8, 5), ("i", INT32)], [0, 8], 12, 4),
    # tail padding: int32 + char -> 8
    ([("i", INT32), ("c", UINT8)], [0, 4], 8, 4),
    ([("q", UINT64), ("c", UINT8)], [0, 8], 16, 8),
])
def test_aapcs_known_cases(fields, offsets, size, align):
    L = Layout("T", fields)
    assert [f.offset for f in L.fields] == offsets
    assert (L.size, L.align) == (size, align)


def test_nested_struct_takes_its_own_alignment_and_size():
    inner = Layout("Inner", [("c", UINT8), ("q", INT64)])  # size 16, align 8
    outer = Layout("Outer", [("a", UINT8), ("in", inner), ("b", UINT16)])
    assert outer.offset("in") == 8
    assert outer.offset("b") == 24
    assert (outer.size, outer.align) == (32, 8)
    arr = Layout("Arr", [("a", UINT8), ("ins", inner, 2)])
    assert arr.offset("ins") == 8 and arr.size == 40


def test_c_declaration_names_every_field_and_the_size():
    L = Layout("Pair", [("a", UINT8), ("b", INT64)])
    text = L.c_declaration()
    assert "uint8_t a;" in text and "int64_t b;  /* offset 8 */" in text and "sizeof 16" in text


def test_empty_duplicate_and_zero_length_layouts_are_refused():
    with pytest.raises(ValueError):
        Layout("E", [])
    with pytest.raises(ValueError):
        Layout("D", [("a", UINT8), ("a", UINT8)])
    with pytest.raises(ValueError):
        Layout("Z", [("a", UINT8, 0)])


@st.composite
def layouts(draw):
    n = draw(st.integers(1, 6))
    fields = [(f"f{i}", draw(st.sampled_from(SCALARS)), draw(st.integers(1, 3))) for i in range(n)]
    return Layout("H", fields)


@given(layouts())
def test_every_field_is_aligned_inside_the_struct_and_none_overlap(L):
    end = 0
    for f in L.fields:
        assert f.offset % f.type.align == 0 and f.offset >= end
        end = f.offset + f.size
    assert L.size == align_up(end, L.align) and L.size % L.align == 0


@given(layouts(), st.data())
def test_record_get_set_round_trip(L, data):
    buf = bytearray(L.size + 16)
    rec = Record(buf, 8, L)
    values = {}
    for f in L.fields:
        for i in range(f.count):
            v = data.draw(st.integers(f.type.min, f.type.max))
            rec.set(f.name, v, i)
            values[f.name, i] = v
    for (name, i), v in values.items():
        assert rec.get(name, i) == v
    assert buf[:8] == bytes(8) and buf[8 + L.size:] == bytes(16 - 8)


def test_record_writes_little_endian_at_the_field_offset():
    L = Layout("T", [("c", UINT8), ("i", UINT32)])
    buf = bytearray(8)
    Record(buf, 0, L).set("i", 0x11223344)
    assert buf == bytes([0, 0, 0, 0, 0x44, 0x33, 0x22, 0x11])


@pytest.mark.parametrize("ctype", SCALARS)
def test_out_of_range_values_are_refused_not_wrapped(ctype):
    L = Layout("T", [("v", ctype)])
    rec = Record(bytearray(L.size), 0, L)
    for bad in (ctype.min - 1, ctype.max + 1):
        with pytest.raises(ValueError):
            rec.set("v", bad)
    assert rec.bytes() == bytes(L.size)


def test_misaligned_base_and_out_of_buffer_records_are_refused():
    L = Layout("T", [("i", INT32)])
    with pytest.raises(ValueError, match="misaligned"):
        Record(bytearray(16), 2, L)
    with pytest.raises(ValueError, match="outside"):
        Record(bytearray(16), 16, L)


def test_index_out_of_range_is_refused():
    L = Layout("T", [("h", UINT16, 2)])
    rec = Record(bytearray(4), 0, L)
    with pytest.raises(IndexError):
        rec.get("h", 2)


def test_sub_record_and_zero():
    inner = Layout("Inner", [("x", INT32)])
    outer = Layout("Outer", [("c", UINT8), ("in", inner, 2)])
    buf = bytearray(outer.size)
    rec = Record(buf, 0, outer)
    rec.sub("in", 1).set("x", -5)
    assert rec.sub("in", 1).base == 8 and rec.sub("in", 1).get("x") == -5
    rec.zero()
    assert rec.bytes() == bytes(outer.size)


def test_the_record_sizes_docs_memory_md_quotes_are_the_built_in_robots():
    """docs/memory.md's table of layouts gives the built-in robot's startup records and its
    SchedulerEntry in bytes; each is the size the plan allocates."""
    import re
    from pathlib import Path

    from tinydsm.config.robot import load_robot
    from tinydsm.model.agent import plan_allocations
    from tinydsm.model.motivation import SCHEDULER_ENTRY

    text = (Path(__file__).resolve().parents[2] / "docs" / "memory.md").read_text()
    row = {m.group(1): m.group(2) for m in re.finditer(r"^\| `([^`]+)`.*: ([\d +]+) B \|$", text, re.M)}
    size = {r.tag: r.layout.size for r in plan_allocations(load_robot())}
    assert row["AgentState{w}"] == str(size["agent/state"])
    assert row["KgTable{n}x{E}"] == str(size["agent/kg"])
    assert row["KgWork{n}"] == str(size["agent/kg_work"])
    assert row["SkillTable{n}"] == str(size["agent/skills"])
    assert row["PoseBuffer"] == f"{size['sas/pose']} + {size['sas/command']}"
    assert row["SchedulerEntry"] == str(SCHEDULER_ENTRY.size)
