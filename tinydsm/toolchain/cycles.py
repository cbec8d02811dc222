"""A Cortex-M0+ cycle table for the RP2040, applied to the Thumb code of a basic block.

The emulator (unicorn) has no cycle model; it reports each basic block it enters with its
address and size. ``block_cost`` decodes the block's halfwords once and weighs each
instruction with the table below; a conditional branch ends a block, and whether it was
taken is read from the address of the next block (``BlockCost.branch_target``): taken
costs one cycle more.

The table (Cortex-M0+ Technical Reference Manual, ARM DDI 0484C, §3.3 "Instruction set
summary", with the RP2040's options: the single-cycle multiplier, zero-wait-state SRAM,
flash code served by the XIP cache; RP2040 datasheet §2.4.1), in cycles:

=====================================  ======
ALU, shifts, extends, REV, ADR, MOVS    1
MULS (fast multiplier)                  1
ADD/MOV with PC as destination          2
LDR*/STR* (any addressing mode)         2
LDM/STM, PUSH, POP (N registers)        1 + N
POP with PC (N registers besides PC)    3 + N
B<cond> not taken / taken               1 / 2
B                                       2
BX, BLX (register)                      2
BL (32-bit)                             3
DMB, DSB, ISB, MRS, MSR (32-bit)        3
WFI, WFE                                2
NOP, SEV, YIELD, CPS, SVC, BKPT, UDF    1
=====================================  ======

A 32-bit division is a call to libgcc's ``__aeabi_uidiv`` & co. in the bare image; with the
SDK those calls reach the SIO hardware divider instead. The emulator can charge them as the
SDK does (``Target(elf, divider="sdk")``: SDK_DIVIDE_CYCLES per call, libgcc's instructions
still run for the result). 64-bit divisions are counted as executed.

Not modelled: accesses to the single-cycle IO port (SIO, 1 cycle instead of 2) and to APB
peripherals (wait states), XIP cache misses, interrupts. The runtime touches no peripheral,
so for it only the cache misses make the device slower than the estimate.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["PUSH_LR_CYCLES", "DIVIDE_FUNCTIONS", "SDK_DIVIDE_CYCLES", "BlockCost", "instruction_cycles",
           "block_cost"]

#: The cycle LR adds to a PUSH. The TRM counts every register of the list; rp2040js 1.4.1
#: counts only r0-r7 (0 here reproduces it exactly: bench/crosscheck_rp2040js.py).
PUSH_LR_CYCLES = 1

#: libgcc's 32-bit division entry points, which the Pico SDK replaces (pico_divider) with
#: code driving the SIO hardware divider.
DIVIDE_FUNCTIONS = ("__aeabi_uidiv", "__aeabi_uidivmod", "__aeabi_idiv", "__aeabi_idivmod", "__udivsi3",
                    "__divsi3")
#: What one such call costs with the SDK's divider, from the BL to the return (its 3 cycles
#: included): 8 cycles of the divider itself, the operand writes, the result reads and the
#: call, about 24 in all as measured in rp2040js on an SDK build.
SDK_DIVIDE_CYCLES = 24


@dataclass(frozen=True, kw_only=True)
class BlockCost:
    """A block's instruction count and its cycles with every conditional branch not taken."""

    size: int  #: bytes decoded
    instructions: int
    cycles: int
    branch_target: int | None  #: the target of a conditional branch ending the block


def _wide_cycles(hw1: int, hw2: int) -> int:
    if hw1 >> 11 == 0b11110 and hw2 >> 14 == 0b11 and hw2 & 0x1000:
        return 3  # BL
    if hw1 & 0xFFF0 == 0xF3B0 and hw2 >> 14 == 0b10:  # DMB, DSB, ISB (and other hints)
        return 3
    if hw1 & 0xFFE0 == 0xF3E0 or hw1 & 0xFFE0 == 0xF380:  # MRS, MSR
        return 3
    return 1  # outside ARMv6-M: tinydsm.toolchain.armv6m rejects the image; count it as one cycle


def instruction_cycles(hw: int) -> int:
    """Cycles of the 16-bit Thumb instruction ``hw``; a conditional branch as not taken."""
    top5 = hw >> 11
    if top5 == 0b11100:
        return 2  # B
    if hw >> 12 == 0b1101:
        return 1  # B<cond> not taken, SVC, UDF
    if hw >> 8 == 0b01000111:
        return 2  # BX, BLX
    if hw >> 8 in (0b01000100, 0b01000110):  # ADD / MOV with high registers
        return 2 if ((hw >> 4) & 8 | hw & 7) == 15 else 1
    if top5 == 0b01001 or hw >> 12 in (0b0101, 0b1000, 0b1001) or hw >> 13 == 0b011:
        return 2  # loads and stores
    if hw >> 12 == 0b1100:
        return 1 + (hw & 0xFF).bit_count()  # LDM, STM
    if hw >> 9 == 0b1011010:
        return 1 + (hw & 0xFF).bit_count() + (PUSH_LR_CYCLES if hw & 0x100 else 0)  # PUSH, LR in bit 8
    if hw >> 9 == 0b1011110:
        return (3 if hw & 0x100 else 1) + (hw & 0xFF).bit_count()  # POP, PC in bit 8
    if hw in (0xBF20, 0xBF30):
        return 2  # WFE, WFI
    return 1


def _is_wide(hw: int) -> bool:
    return hw >> 11 in (0b11101, 0b11110, 0b11111)


def block_cost(code: bytes, address: int) -> BlockCost:
    """The cost of the Thumb block ``code`` at ``address``. O(len(code))."""
    n = cycles = 0
    target = None
    i = 0
    while i + 1 < len(code):
        hw = code[i] | code[i + 1] << 8
        target = None
        if _is_wide(hw) and i + 3 < len(code):
            cycles += _wide_cycles(hw, code[i + 2] | code[i + 3] << 8)
            i += 4
        else:
            cycles += instruction_cycles(hw)
            if hw >> 12 == 0b1101 and (hw >> 8) & 0xF < 0xE:  # B<cond>
                imm = hw & 0xFF
                target = address + i + 4 + ((imm - 0x100 if imm & 0x80 else imm) << 1)
            i += 2
        n += 1
    return BlockCost(size=len(code), instructions=n, cycles=cycles, branch_target=target)
