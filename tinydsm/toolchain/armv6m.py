"""The ARMv6-M check: every instruction of a target ELF is one the Cortex-M0+ has.

unicorn executes ARMv7-M instructions on its Cortex-M0 model without a complaint, so an
image that passes the emulator could still fault on the RP2040; this check is what
catches it. It disassembles with ``arm-none-eabi-objdump -d`` and keeps two rules (ARMv6-M
Architecture Reference Manual, §A5): a 32-bit encoding must be one of BL, MSR, MRS, DMB,
DSB, ISB; and every mnemonic must be one of ARMv6-M's (so IT, CBZ/CBNZ and anything
objdump names from v7-M fail even as 16-bit encodings). objdump decodes by encoding, not by
the file's build attributes, so v7-M code in a file tagged v6-M is still found. Literal
pools (``.word`` and the like) are data; any other directive (``.inst``) is not.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

__all__ = ["OBJDUMP", "CONDITIONS", "WIDE_OK", "MNEMONICS", "Instruction", "ArchError", "disassemble",
           "foreign_instructions", "check_armv6m"]

OBJDUMP = "arm-none-eabi-objdump"
#: The only 32-bit Thumb encodings of ARMv6-M.
WIDE_OK = frozenset({"bl", "msr", "mrs", "dmb", "dsb", "isb"})
CONDITIONS = ("eq", "ne", "cs", "cc", "hs", "lo", "mi", "pl", "vs", "vc", "hi", "ls", "ge", "lt", "gt", "le", "al")
#: ARMv6-M's mnemonics as objdump spells them (unified syntax), condition codes expanded for B.
MNEMONICS = frozenset({
    "adc", "adcs", "add", "adds", "adr", "and", "ands", "asr", "asrs", "b", "bic", "bics", "bkpt", "bl", "blx",
    "bx", "cmn", "cmp", "cpsid", "cpsie", "dmb", "dsb", "eor", "eors", "isb", "ldm", "ldmia", "ldr", "ldrb",
    "ldrh", "ldrsb", "ldrsh", "lsl", "lsls", "lsr", "lsrs", "mov", "movs", "mrs", "msr", "mul", "muls", "mvn",
    "mvns", "neg", "negs", "nop", "orr", "orrs", "pop", "push", "rev", "rev16", "revsh", "ror", "rors", "rsb",
    "rsbs", "sbc", "sbcs", "sev", "stm", "stmia", "str", "strb", "strh", "sub", "subs", "svc", "sxtb", "sxth",
    "tst", "udf", "uxtb", "uxth", "wfe", "wfi", "yield", *(f"b{c}" for c in CONDITIONS),
})
# "  10000040:\tf000 f804 \tbl\t1000004c <f>" / "   4:\t4770      \tbx\tlr"
_LINE = re.compile(r"^\s*([0-9a-f]+):\s+([0-9a-f]{4})(?: ([0-9a-f]{4}))?\s+(\S+)\s*(.*)$")
_SYMBOL = re.compile(r"^[0-9a-f]+ <(.+)>:$")
_DATA = (".word", ".short", ".hword", ".byte")


@dataclass(frozen=True, kw_only=True)
class Instruction:
    """One disassembled instruction and where it is."""

    address: int
    function: str  #: the symbol objdump puts it under
    encoding: str  #: the halfwords, hex
    text: str  #: mnemonic and operands

    @property
    def mnemonic(self) -> str:
        return self.text.split()[0]

    @property
    def operands(self) -> str:
        return self.text.partition(" ")[2]

    @property
    def wide(self) -> bool:
        return " " in self.encoding

    def __str__(self) -> str:
        return f"{self.address:#x} <{self.function}>: {self.encoding}  {self.text}"


class ArchError(Exception):
    """An ELF holds instructions outside ARMv6-M."""

    def __init__(self, path: str, found: list[Instruction]) -> None:
        self.found = found
        shown = "; ".join(map(str, found[:5])) + (f"; ... ({len(found)} in all)" if len(found) > 5 else "")
        super().__init__(f"{path}: instructions outside ARMv6-M: {shown}")


def disassemble(path: str | Path) -> list[Instruction]:
    """Every instruction of ``path``'s code sections (literal pools left out), in address
    order, under its (mangled) symbol. O(instructions). Raises FileNotFoundError when
    objdump is missing and CalledProcessError when it cannot read the file."""
    tool = shutil.which(OBJDUMP)
    if tool is None:
        raise FileNotFoundError(f"{OBJDUMP} is not installed (scripts/toolchain installs it)")
    out = subprocess.run([tool, "-d", str(path)], capture_output=True, text=True, check=True).stdout
    found = []
    function = "?"
    for line in out.splitlines():
        sym = _SYMBOL.match(line)
        if sym:
            function = sym.group(1)
            continue
        m = _LINE.match(line)
        if not m:
            continue
        addr, hw1, hw2, mnemonic, operands = m.groups()
        if mnemonic in _DATA:  # a literal pool
            continue
        found.append(Instruction(address=int(addr, 16), function=function,
                                 encoding=hw1 + (" " + hw2 if hw2 else ""), text=f"{mnemonic} {operands}".strip()))
    return found


def foreign_instructions(path: str | Path) -> list[Instruction]:
    """Every instruction of ``path`` outside ARMv6-M, in address order (see disassemble)."""
    found = []
    for ins in disassemble(path):
        base = ins.mnemonic.lower().removesuffix(".n").removesuffix(".w")
        if base not in MNEMONICS or (ins.wide and base not in WIDE_OK):
            found.append(ins)
    return found


def check_armv6m(path: str | Path) -> None:
    """Raise ArchError listing the instructions of ``path`` outside ARMv6-M; else None."""
    found = foreign_instructions(path)
    if found:
        raise ArchError(str(path), found)
