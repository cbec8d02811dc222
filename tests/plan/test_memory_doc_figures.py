"""The figures docs/memory.md quotes of the allocators, the budget and the firmware beside it,
each read from the one definition it quotes. (The record sizes: tests/model/test_layout.py; the
buddy metadata at 8 and 256 KiB: tests/model/memory/test_buddy.py; the capacity line:
tests/plan/test_scale.py; the firmware's RAM: tests/cli/test_budget.py; the file sizes:
tests/test_cli_errors.py.)"""

from __future__ import annotations

import math
import re
from pathlib import Path

from tinydsm.config import rp2040
from tinydsm.model.memory.requests import MemoryConfig

ROOT = Path(__file__).resolve().parents[2]
TEXT = " ".join((ROOT / "docs" / "memory.md").read_text().split())


def test_the_buddy_metadata_formula_is_the_allocators():
    from tinydsm.model.memory.buddy import BuddyAllocator

    assert "`align4(10 + 2(L+1) + ceil((2N−1)/4))` bytes for N = heap/min_block leaves and L = log2 N" in TEXT
    for heap in (64, 1 << 10, 8 << 10, 1 << 16, 256 << 10):
        for block in (16, 64, 256):
            if block <= heap:
                n = heap // block
                formula = 10 + 2 * (n.bit_length() - 1 + 1) + math.ceil((2 * n - 1) / 4)
                assert BuddyAllocator(heap, block).metadata_bytes() == -(-formula // 4) * 4, (heap, block)


def test_the_minimum_block_and_the_arena_header_are_the_allocators():
    from tinydsm.model.memory.arena import ARENA_HEADER

    block = MemoryConfig().buddy_min_block
    assert f"a minimum block ({block} B, as in the paper)" in TEXT
    assert f"one buddy heap with a {block} B minimum block" in TEXT
    fields = re.search(r"A (\d+) B header `\{([\w, ]+)\}` is its whole state", TEXT)
    assert fields and int(fields.group(1)) == ARENA_HEADER.size
    names = fields.group(2).split(", ")
    assert [ARENA_HEADER.offset(n) for n in names] == [4 * i for i in range(len(names))]
    assert 4 * len(names) == ARENA_HEADER.size  # every field named, in order


def test_the_budget_and_the_main_sram_are_the_definitions():
    """(The firmware's own RAM beside them, and the bytes an image may come within: test_budget.py.)"""
    kib, memory = 1024, MemoryConfig()
    assert (f"`Budget` ({memory.sram_bytes // kib} KiB SRAM minus the SDK reservation, "
            f"{memory.sdk_reserved_bytes // kib} KiB by default, or `--budget`)") in TEXT
    assert f"leaves of the RP2040's {rp2040.RAM_BYTES // kib} KiB main SRAM beside the image" in TEXT
    # what the default budget counts beyond the firmware's main SRAM: the two scratch banks
    assert memory.sram_bytes - rp2040.RAM_BYTES == 2 * rp2040.SCRATCH_BYTES
    assert f"the two {rp2040.SCRATCH_BYTES // kib} KiB scratch banks that hold the stacks" in TEXT


def test_the_capacity_s_representation_limits_are_the_models():
    from tinydsm.model.kg import MAX_SKILLS
    from tinydsm.model.memory.buddy import MAX_LEAVES

    assert f"{MAX_SKILLS:,} skills in all (uint16 skill indices)" in TEXT and MAX_SKILLS == (1 << 16) - 1
    assert f"a buddy heap of at most 2^{MAX_LEAVES.bit_length() - 1} minimum blocks" in TEXT
    assert f"a `capacity.count` in [0, {MAX_SKILLS}]" in TEXT


def test_the_target_run_and_its_clock_are_budget_s():
    from tinydsm.cli.commands.budget import TARGET_MINUTES, TARGET_SEED

    mhz = rp2040.SDK_CLOCK_HZ // 1_000_000
    assert f"from a {TARGET_MINUTES:g}-sim-minute replayed run (seed {TARGET_SEED}," in TEXT
    assert f"the time of the median step at the firmware's {mhz} MHz" in TEXT
    assert f"| `clock_hz` | integer | the clock the times are at: the firmware's clk_sys, {mhz} MHz |" in TEXT


def test_the_report_file_limits_are_the_readers():
    from tinydsm.cli.commands.budget import MAX_TRACE_BYTES
    from tinydsm.config.files import MAX_DEPTH
    from tinydsm.plan.diff import MAX_REPORT_BYTES

    assert (f"of at most {MAX_REPORT_BYTES >> 20} MiB (a `--detail` report is about 1.2 KiB per skill), "
            f"nested at most {MAX_DEPTH} levels; `--trace` reads a regular file of at most "
            f"{MAX_TRACE_BYTES >> 20} MiB") in TEXT


def test_the_json_schema_version_is_the_reports():
    from tinydsm.plan.report import SCHEMA_VERSION

    assert f"### JSON report (`--json`), schema_version {SCHEMA_VERSION}" in (ROOT / "docs" / "memory.md").read_text()
    assert f"| `schema_version` | integer | {SCHEMA_VERSION} |" in TEXT
    assert re.search(rf"### JSON diff \(`--diff A B --json`\), schema_version {SCHEMA_VERSION}\b",
                     (ROOT / "docs" / "memory.md").read_text())


def test_the_built_in_robot_s_flash_store_is_the_report_s(capsys):
    import json

    from tinydsm.cli import main

    assert main(["budget", "--json"]) == 0
    store = json.loads(capsys.readouterr().out)["store"]
    assert f"the built-in robot's {store['slots']} of {store['slot_bytes']:,} B)" in TEXT
