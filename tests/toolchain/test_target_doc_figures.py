"""The figures docs/target.md quotes of the bare image's memory map, its mailbox, the emulator and
the cycle table, each read from the one definition it quotes (no build needed). (The benches'
tables: test_target_bench_docs.py, tests/test_results_target.py; the flash figures:
test_target.py.)"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tinydsm.config import rp2040
from tinydsm.toolchain.cycles import SDK_DIVIDE_CYCLES, block_cost, instruction_cycles

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "target.md").read_text()
TEXT = " ".join(DOC.split())


def test_the_clock_is_the_sdk_s():
    """(The rated 133 MHz beside it is the paper's: tests/test_docs_paper_figures.py.)"""
    assert f"at the Pico SDK's {rp2040.SDK_CLOCK_HZ // 1_000_000} MHz, the clock every time on this page is given at" in TEXT


def test_the_memory_map_is_rp2040_py_s():
    kib = 1024
    assert (f"Flash is at the XIP base 0x{rp2040.FLASH_BASE:08X}. RAM is {rp2040.RAM_BYTES // kib} KiB at "
            f"0x{rp2040.SRAM_BASE:08X}. SCRATCH_X and SCRATCH_Y are {rp2040.SCRATCH_BYTES // kib} KiB each") in TEXT
    assert rp2040.SCRATCH_X_BASE == rp2040.SRAM_BASE + rp2040.RAM_BYTES
    assert f"with the SDK's {rp2040.STACK_BYTES // kib} KiB reservation as `__StackLimit`" in TEXT
    assert (f"It maps the bootrom ({rp2040.ROM_BYTES // kib} KiB at {rp2040.ROM_BASE}), "
            f"{rp2040.FLASH_BYTES >> 20} MiB of XIP flash and SRAM from 0x{rp2040.SRAM_BASE:08X} to "
            f"0x{rp2040.SRAM_END:08X}, including the scratch banks") in TEXT


def test_the_firmware_s_calls_are_the_generator_s():
    from tinydsm.codegen.pico import RUNTIME_CALLS

    assert f"the C API functions the firmware calls ({', '.join(f'`{c}`' for c in RUNTIME_CALLS)})" in TEXT


def test_the_mailbox_is_the_renderer_s():
    from tinydsm.config.mailbox import TARGET_MAILBOX_ACTIONS, TARGET_MAILBOX_POSES
    from tinydsm.config.robot import load_robot

    actuators = len(load_robot().sas_actuators)
    assert (f"`tdsm_poses[{TARGET_MAILBOX_POSES}]`, `tdsm_n_poses`, `tdsm_actions[{actuators} * "
            f"{TARGET_MAILBOX_ACTIONS}]`") in TEXT


def test_the_emulator_s_sram_fill_and_stack_paint_are_its_own():
    from tinydsm.toolchain.target import STACK_PAINT

    fill = re.search(r"^_SRAM_FILL = (0x[0-9A-F]+)$", (ROOT / "tinydsm" / "toolchain" / "target.py").read_text(), re.M)
    assert fill and f"It fills SRAM with {fill.group(1)} (SRAM powers up random, not zeroed)" in TEXT
    assert f"painted with 0x{STACK_PAINT:08X}" in TEXT


def test_the_sdk_divider_s_charge_is_the_cycle_model_s():
    assert f"`SDK_DIVIDE_CYCLES` = {SDK_DIVIDE_CYCLES}, counted from the BL to the return" in TEXT
    assert f"and about {SDK_DIVIDE_CYCLES} for the whole call, as measured in rp2040js" in TEXT


def _wide(hw1: int, hw2: int) -> int:
    return block_cost(bytes([hw1 & 0xFF, hw1 >> 8, hw2 & 0xFF, hw2 >> 8]), 0).cycles


#: Instructions of each row of the table, each with its register count N (for the rows in N).
SAMPLES = {
    "ALU, shifts, extends, REV, ADR, MOVS, CMP": [(0x1840, 0), (0x0088, 0), (0xB2C8, 0), (0xBA08, 0), (0xA001, 0),
                                                   (0x2001, 0), (0x2801, 0)],
    "MULS (the RP2040's fast multiplier)": [(0x4348, 0)],
    "ADD / MOV with PC as destination": [(0x4487, 0), (0x4687, 0)],
    "LDR\\*, STR\\* (every addressing mode)": [(0x6808, 0), (0x9001, 0), (0x4A02, 0), (0x7808, 0), (0x8008, 0),
                                               (0x5888, 0)],
    "LDM / STM, PUSH (N registers, LR included)": [(0xC80E, 3), (0xC002, 1), (0xB510, 2), (0xB4F0, 4)],
    "B\\<cond\\> not taken / taken": [(0xD0FE, 0)],
    "B": [(0xE7FE, 0)],
    "BX, BLX (register)": [(0x4770, 0), (0x4798, 0)],
    "WFI, WFE": [(0xBF30, 0), (0xBF20, 0)],
    "NOP, SEV, YIELD, CPS, SVC, BKPT, UDF": [(0xBF00, 0), (0xBF40, 0), (0xBF10, 0), (0xB672, 0), (0xDF00, 0),
                                              (0xBE00, 0), (0xDE00, 0)],
}
WIDE = {"BL": [(0xF000, 0xF800)],
        "DMB, DSB, ISB, MRS, MSR": [(0xF3BF, 0x8F5F), (0xF3BF, 0x8F4F), (0xF3BF, 0x8F6F), (0xF3EF, 0x8008),
                                    (0xF380, 0x8808)]}


def _table() -> dict[str, str]:
    section = DOC.split("| instructions | cycles |", 1)[1].split("\n\n", 1)[0]
    return dict(tuple(c.strip() for c in ln.strip("|").split(" | ")) for ln in section.strip().splitlines()[1:])


def test_the_cycle_table_names_every_row_the_samples_cover():
    assert set(_table()) == set(SAMPLES) | set(WIDE) | {"POP (N registers) / POP with PC (N besides PC)"}


@pytest.mark.parametrize("row", sorted(SAMPLES))
def test_the_cycle_table_is_the_cycle_model_s(row):
    cycles = _table()[row]
    for hw, n in SAMPLES[row]:
        if "1 + N" in cycles:
            assert cycles == "1 + N" and instruction_cycles(hw) == 1 + n, hex(hw)
        elif "/" in cycles:  # a conditional branch: not taken here; a taken one costs one more (target.py)
            assert cycles == "1 / 2" and instruction_cycles(hw) == 1, hex(hw)
        else:
            assert instruction_cycles(hw) == int(cycles), (row, hex(hw))


def test_the_cycle_table_s_pops_and_wide_instructions_are_the_cycle_model_s():
    table = _table()
    assert table["POP (N registers) / POP with PC (N besides PC)"] == "1 + N / 3 + N"
    assert instruction_cycles(0xBCF0) == 1 + 4 and instruction_cycles(0xBD10) == 3 + 1  # pop {r4-r7}; pop {r4, pc}
    for row, encodings in WIDE.items():
        for hw1, hw2 in encodings:
            assert _wide(hw1, hw2) == int(table[row]), (row, hex(hw1), hex(hw2))


def test_the_step_info_s_event_array_is_the_header_s():
    from tinydsm.toolchain.structs import c_struct

    events = c_struct("dsm_step_info").field("events")
    assert f"not its {events.size * events.count}-byte event array (events past `n_events` are not part of the result)" in TEXT


def test_the_step_bench_s_defaults_are_the_ones_the_text_gives():
    source = (ROOT / "bench" / "bench_target_step.py").read_text()
    default = dict(re.findall(r'ap\.add_argument\("--(\w+)", (?:type=\w+, )?default="?([\w.,]+)"?\)', source))
    minutes, seeds = float(default["minutes"]), int(default["seeds"])
    assert (f"bench/bench_target_step.py [--minutes {minutes:g}] [--seeds {seeds}] [--learners {default['learners']}] "
            f"[--top {default['top']}] [--check]") in TEXT
    both = {"sa,q": "both learners"}[default["learners"]]
    assert f"The default run ({seeds} seeds × {minutes:g} min, {both};" in TEXT
