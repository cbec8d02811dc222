"""The target: Cortex-M0+ code of the RP2040 run in unicorn, called function by function.

``Target(elf)`` maps the RP2040's memory (tinydsm/config/rp2040.py: bootrom, XIP flash, SRAM with
SCRATCH_X/Y), loads the image's segments at their load addresses, fills SRAM with a non-zero
pattern (SRAM powers up random) and runs the image's ``tdsm_crt_init``, which copies .data
from flash and zeroes .bss. ``target.lib.<name>(...)`` then calls any C API function by its
prototype in ``csrc/include/tinydsm.h`` or ``tinydsm_test.h`` (AAPCS: r0-r3, 64-bit values
in even register pairs, the rest on the stack; Thumb entry with the low bit set; LR at a
sentinel in the bootrom, where the run stops). A ``bytearray`` argument is an in/out buffer:
copied to scratch SRAM, passed by address, copied back; an ``int`` for a pointer is a target
address.

Each call is measured (``target.last``): instructions and cycles from a block hook and the
table of tinydsm/toolchain/cycles.py (and, with ``target.profile`` set to a dict, both per function
of the image, each block charged to the function holding it: a self-cost profile) (``divider="sdk"`` charges a 32-bit division as the Pico SDK's
hardware divider costs it, not as libgcc's loop), and the stack high-water mark, from
painting the stack before the call and finding the lowest word that changed.

unicorn checks no ISA: it runs v7-M code on its M0 model. tinydsm.toolchain.armv6m is the check.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from elftools.elf.elffile import ELFFile
from unicorn import UC_ARCH_ARM, UC_HOOK_BLOCK, UC_HOOK_CODE, UC_MODE_MCLASS, UC_MODE_THUMB, Uc, UcError
from unicorn.arm_const import (UC_ARM_REG_LR, UC_ARM_REG_PC, UC_ARM_REG_R0, UC_ARM_REG_R1, UC_ARM_REG_R2,
                               UC_ARM_REG_R3, UC_ARM_REG_SP, UC_CPU_ARM_CORTEX_M0)

from tinydsm.config import rp2040
from tinydsm.toolchain.c_api import Function, functions
from tinydsm.toolchain.elf import elf_symbols

from .cycles import DIVIDE_FUNCTIONS, SDK_DIVIDE_CYCLES, BlockCost, block_cost

__all__ = ["SENTINEL", "STACK_PAINT", "FLASH_ERASE", "FLASH_PROGRAM", "CallStats", "TargetFault", "Target"]

#: Where a call returns to: a BKPT in the (otherwise empty) bootrom.
SENTINEL = rp2040.ROM_BASE + 0x100
#: The flash callbacks a dsm_flash on the target points at (``Target.flash``): a BX LR each in
#: the bootrom, where the flash chip's model runs as the stub is reached.
FLASH_ERASE = rp2040.ROM_BASE + 0x200
FLASH_PROGRAM = rp2040.ROM_BASE + 0x204
#: The word the stack is painted with before each call.
STACK_PAINT = 0x5AC3_A53C
#: The fill of SRAM before the startup runs.
_SRAM_FILL = 0xCD
#: Painted stack: both scratch banks, so a frame beyond the SDK's 2 KiB still measures.
_PAINT_BASE = rp2040.SCRATCH_X_BASE
_ARG_REGS = (UC_ARM_REG_R0, UC_ARM_REG_R1, UC_ARM_REG_R2, UC_ARM_REG_R3)
_M32 = (1 << 32) - 1


def _function_ranges(syms) -> list[tuple[int, int, str]]:
    """(start, end, name) of each function symbol, by address; a sizeless one (libgcc's
    assembly routines, such as the division's) ends where the next function starts; of
    aliases at one address the sized one (then the first by name) names it."""
    funcs = sorted({s.address & ~1: n for n, s in sorted(syms.items(), key=lambda kv: (kv[1].size, kv[0]))
                    if s.defined and s.kind == "STT_FUNC"}.items())
    sizes = {n: s.size for n, s in syms.items()}
    out = []
    for k, (start, name) in enumerate(funcs):
        nxt = funcs[k + 1][0] if k + 1 < len(funcs) else start + max(sizes[name], 2)
        out.append((start, start + sizes[name] if sizes[name] else nxt, name))
    return out


class _XipMemory:
    """The mapped flash by byte offset, as ``tinydsm.model.persist.Flash`` stores its bytes."""

    def __init__(self, uc: Uc) -> None:
        self.uc = uc

    def __getitem__(self, s: slice) -> bytes:
        return bytes(self.uc.mem_read(rp2040.FLASH_BASE + s.start, s.stop - s.start))

    def __setitem__(self, s: slice, data: bytes) -> None:
        self.uc.mem_write(rp2040.FLASH_BASE + s.start, bytes(data))


class TargetFault(Exception):
    """The target code faulted, ran away or did not return."""


@dataclass(frozen=True, kw_only=True)
class CallStats:
    """What one call cost on the target."""

    function: str
    instructions: int
    cycles: int  #: estimated, tinydsm/toolchain/cycles.py
    stack_bytes: int  #: high-water mark below the SP at entry (stack arguments excluded)


class _Lib:
    """The C API by name: ``lib.dsm_rng_below(state, n)``; hasattr tells what the image has."""

    def __init__(self, target: "Target") -> None:
        self._target = target

    def __getattr__(self, name: str) -> Callable:
        fn = self._target.prototypes.get(name)
        if fn is None or name not in self._target.symbols:
            raise AttributeError(name)
        return lambda *args: self._target.invoke(fn, *args)

    def __dir__(self):
        return sorted(n for n in self._target.prototypes if n in self._target.symbols)


class Target:
    """One loaded image. Not thread-safe; each call costs about 30 µs plus 0.1 µs per
    instruction (the block hook)."""

    def __init__(self, elf: str | Path, *, max_instructions: int = 20_000_000, divider: str = "libgcc") -> None:
        if divider not in ("libgcc", "sdk"):
            raise ValueError(f"divider = {divider!r}: 'libgcc' or 'sdk'")
        self.elf = Path(elf)
        self.max_instructions = max_instructions
        self.divider = divider
        syms = elf_symbols(self.elf)
        #: function and object addresses by name (Thumb bit cleared for functions)
        self.symbols = {n: (s.address & ~1 if s.kind == "STT_FUNC" else s.address)
                        for n, s in syms.items() if s.defined}
        self.sizes = {n: s.size for n, s in syms.items() if s.defined}
        self.prototypes: dict[str, Function] = {f.name: f for f in functions()}
        self.lib = _Lib(self)
        #: entries whose calls are charged SDK_DIVIDE_CYCLES (divider="sdk")
        self._divide_entries = ({self.symbols[n] for n in DIVIDE_FUNCTIONS if n in self.symbols}
                                if divider == "sdk" else set())
        self._resume: int | None = None
        self.last: CallStats | None = None
        #: None, or {function: [instructions, cycles]} accumulated over calls (self cost)
        self.profile: dict[str, list[int]] | None = None
        self._ranges = _function_ranges(syms)
        self._owner: dict[int, str] = {}
        self._divider_owner = "?"
        self._costs: dict[int, BlockCost] = {}
        uc = Uc(UC_ARCH_ARM, UC_MODE_THUMB | UC_MODE_MCLASS)
        uc.ctl_set_cpu_model(UC_CPU_ARM_CORTEX_M0)
        uc.mem_map(rp2040.ROM_BASE, rp2040.ROM_BYTES)
        uc.mem_map(rp2040.FLASH_BASE, rp2040.FLASH_BYTES)
        uc.mem_map(rp2040.SRAM_BASE, rp2040.SRAM_END - rp2040.SRAM_BASE)
        uc.mem_write(SENTINEL, b"\x00\xbe")  # BKPT #0: a stray jump here stops too
        uc.mem_write(rp2040.SRAM_BASE, bytes([_SRAM_FILL]) * (rp2040.SRAM_END - rp2040.SRAM_BASE))
        self.uc = uc
        data_vma = self._load()
        uc.hook_add(UC_HOOK_BLOCK, self._on_block)
        if "tdsm_crt_init" in self.symbols:  # its loops are O(static RAM): not held to the call limit
            self.max_instructions = max(max_instructions, 64 * (rp2040.SRAM_END - rp2040.SRAM_BASE))
            self.call("tdsm_crt_init")
            self.max_instructions = max_instructions
        else:  # an image without the rendered startup: initialise .data/.bss here
            for vaddr, data, memsz in data_vma:
                uc.mem_write(vaddr, data + bytes(memsz - len(data)))
        end = max(self.symbols.get("__bss_end__", rp2040.SRAM_BASE), rp2040.SRAM_BASE)
        #: scratch SRAM for buffers: after the image's static RAM, below SCRATCH_X
        self.scratch_base = (end + 255) & ~255
        self._scratch_top = self.scratch_base
        if self.scratch_base >= rp2040.SCRATCH_X_BASE:
            raise TargetFault(f"{self.elf}: static RAM leaves no scratch SRAM")
        self._flash = None

    # -- the flash chip --------------------------------------------------------------------

    def flash(self):
        """The XIP flash as a ``tinydsm.model.persist.Flash`` (erase to 0xFF by sector, program by page,
        power cuts), on the mapped flash itself, so target code reads what it programmed. Its
        operations are reached from target code through the callbacks at FLASH_ERASE (r0 ctx,
        r1 offset) and FLASH_PROGRAM (r2 the page's address), which return 0, or 1 when the
        power was cut. The first call installs the stubs; later calls give the same chip."""
        if self._flash is None:
            from tinydsm.model.persist import Flash, PowerLost

            end = (self._flash_end + 4095) & ~4095  # past the image the chip is erased
            self.uc.mem_write(rp2040.FLASH_BASE + end, b"\xff" * (rp2040.FLASH_BYTES - end))
            chip = Flash(rp2040.FLASH_BYTES, _XipMemory(self.uc))
            self.uc.mem_write(FLASH_ERASE, b"\x70\x47\x70\x47")  # BX LR, BX LR
            self.uc.mem_write(FLASH_PROGRAM, b"\x70\x47")

            def on_stub(uc: Uc, address: int, _size: int, _user) -> None:
                offset = uc.reg_read(UC_ARM_REG_R1)
                try:
                    if address == FLASH_ERASE:
                        chip.erase(offset)
                    else:
                        chip.program(offset, bytes(uc.mem_read(uc.reg_read(UC_ARM_REG_R2), 256)))
                    rc = 0
                except PowerLost:
                    rc = 1
                except ValueError:  # an erase or program the chip refuses: a failed operation
                    rc = 2
                uc.reg_write(UC_ARM_REG_R0, rc)

            self.uc.hook_add(UC_HOOK_CODE, on_stub, begin=FLASH_ERASE, end=FLASH_ERASE)
            self.uc.hook_add(UC_HOOK_CODE, on_stub, begin=FLASH_PROGRAM, end=FLASH_PROGRAM)
            self._flash = chip
        return self._flash

    # -- loading ---------------------------------------------------------------------------

    def _load(self) -> list[tuple[int, bytes, int]]:
        """Write every PT_LOAD segment at its load address; return the RAM ones by VMA."""
        ram = []
        self._flash_end = 0  #: the flash bytes the image occupies
        with open(self.elf, "rb") as fh:
            for seg in ELFFile(fh).iter_segments():
                if seg["p_type"] != "PT_LOAD":
                    continue
                data = seg.data()
                if data:
                    self.uc.mem_write(seg["p_paddr"], data)
                    if rp2040.FLASH_BASE <= seg["p_paddr"] < rp2040.FLASH_BASE + rp2040.FLASH_BYTES:
                        self._flash_end = max(self._flash_end, seg["p_paddr"] + len(data) - rp2040.FLASH_BASE)
                if seg["p_vaddr"] != seg["p_paddr"] or rp2040.SRAM_BASE <= seg["p_vaddr"] < rp2040.SRAM_END:
                    ram.append((seg["p_vaddr"], data, seg["p_memsz"]))
        return ram

    # -- memory ----------------------------------------------------------------------------

    def read(self, address: int, nbytes: int) -> bytes:
        return bytes(self.uc.mem_read(address, nbytes))

    def write(self, address: int, data: bytes) -> None:
        self.uc.mem_write(address, bytes(data))

    def read_u32(self, address: int) -> int:
        return int.from_bytes(self.read(address, 4), "little")

    def alloc(self, nbytes: int, align: int = 8) -> int:
        """A zeroed block of scratch SRAM that lives until ``release_all``. O(nbytes).

        Raises MemoryError when scratch SRAM (below SCRATCH_X) runs out.
        """
        addr = (self._scratch_top + align - 1) & -align
        if addr + nbytes > rp2040.SCRATCH_X_BASE:
            raise MemoryError(f"target scratch SRAM: {nbytes} bytes do not fit")
        self.write(addr, bytes(nbytes))
        self._scratch_top = addr + nbytes
        return addr

    def release_all(self) -> None:
        """Forget every scratch block."""
        self._scratch_top = self.scratch_base

    # -- calling ---------------------------------------------------------------------------

    def _on_block(self, uc: Uc, address: int, size: int, _user) -> None:
        if address == SENTINEL:
            return
        cost = self._costs.get(address)
        if cost is None or cost.size != size:
            cost = block_cost(bytes(uc.mem_read(address, size)), address)
            self._costs[address] = cost
        prof = self.profile
        if self._resume is not None:  # inside a modelled division: instructions only
            if address != self._resume:
                self._instructions += cost.instructions
                if prof is not None:
                    self._charge(self._divider_owner, cost.instructions, 0)
                return
            self._resume = self._pending_branch = None  # back in the caller
        elif address in self._divide_entries:
            self._resume = uc.reg_read(UC_ARM_REG_LR) & ~1
            self._cycles += SDK_DIVIDE_CYCLES - 3  # the caller's BL is counted already
            self._instructions += cost.instructions
            if prof is not None:
                self._divider_owner = self._function_at(address)
                self._charge(self._divider_owner, cost.instructions, SDK_DIVIDE_CYCLES - 3)
            return
        taken = self._pending_branch == address
        if taken:
            self._cycles += 1  # the previous block's conditional branch was taken
        self._pending_branch = cost.branch_target
        self._instructions += cost.instructions
        self._cycles += cost.cycles
        if prof is not None:
            self._charge(self._function_at(address), cost.instructions, cost.cycles + taken)
        if self._instructions > self.max_instructions:
            uc.emu_stop()

    def _function_at(self, address: int) -> str:
        """The function of the image holding ``address`` ("?" outside every sized one)."""
        name = self._owner.get(address)
        if name is None:
            i = bisect.bisect_right(self._ranges, (address, 1 << 40, "")) - 1
            name = self._ranges[i][2] if i >= 0 and self._ranges[i][0] <= address < self._ranges[i][1] else "?"
            self._owner[address] = name
        return name

    def _charge(self, function: str, instructions: int, cycles: int) -> None:
        row = self.profile.setdefault(function, [0, 0])  # type: ignore[union-attr]
        row[0] += instructions
        row[1] += cycles

    def call(self, name: str, *words: int) -> tuple[int, int]:
        """Call ``name`` with 32-bit argument words as AAPCS places them (the first four in
        r0-r3, the rest on the stack); return (r0, r1). Measures into ``self.last``.

        Raises KeyError for an unknown symbol, TargetFault when the code faults, runs more
        than ``max_instructions`` or does not return.
        """
        entry = self.symbols[name]
        uc = self.uc
        sp = rp2040.STACK_TOP
        stacked = [w & _M32 for w in words[4:]]
        sp -= 4 * len(stacked)
        sp &= ~7  # AAPCS: 8-byte aligned at a public interface
        for i, w in enumerate(stacked):
            uc.mem_write(sp + 4 * i, w.to_bytes(4, "little"))
        painted = sp - _PAINT_BASE
        uc.mem_write(_PAINT_BASE, STACK_PAINT.to_bytes(4, "little") * (painted // 4))
        for reg, w in zip(_ARG_REGS, words[:4]):
            uc.reg_write(reg, w & _M32)
        uc.reg_write(UC_ARM_REG_SP, sp)
        uc.reg_write(UC_ARM_REG_LR, SENTINEL | 1)
        self._instructions = self._cycles = 0
        self._pending_branch = self._resume = None
        try:
            uc.emu_start(entry | 1, SENTINEL)
        except UcError as exc:
            pc = uc.reg_read(UC_ARM_REG_PC)
            raise TargetFault(f"{name}: {exc} at pc={pc:#010x}") from None
        pc = uc.reg_read(UC_ARM_REG_PC)
        if self._instructions > self.max_instructions:
            raise TargetFault(f"{name}: more than {self.max_instructions} instructions (pc={pc:#010x})")
        if pc & ~1 != SENTINEL:
            raise TargetFault(f"{name}: stopped at pc={pc:#010x} without returning")
        # the lowest word the call changed: the lowest set bit of the painted area XOR the paint
        # (one pass in C; a Python loop over the ~2,000 words cost 0.25 ms a call)
        changed = (int.from_bytes(self.read(_PAINT_BASE, painted), "little")
                   ^ int.from_bytes(STACK_PAINT.to_bytes(4, "little") * (painted // 4), "little"))
        low = ((changed & -changed).bit_length() - 1) // 32 * 4 if changed else painted
        if low == 0:
            raise TargetFault(f"{name}: the stack overflowed the painted {painted} bytes")
        self.last = CallStats(function=name, instructions=self._instructions, cycles=self._cycles,
                              stack_bytes=painted - low)
        return uc.reg_read(UC_ARM_REG_R0), uc.reg_read(UC_ARM_REG_R1)

    def invoke(self, fn: Function, *args):
        """Call ``fn`` by its prototype: ints range-checked against their C types, bytearrays
        as in/out buffers, None as NULL; the return as its C type (None for void).

        Raises TypeError on a wrong argument count or kind, OverflowError on an int out of
        its type's range (as cffi does), and what ``call`` raises.
        """
        if len(args) != len(fn.params):
            raise TypeError(f"{fn.name}() takes {len(fn.params)} arguments ({len(args)} given)")
        mark = self._scratch_top
        buffers = []
        words: list[int] = []
        try:
            for i, (t, a) in enumerate(zip(fn.params, args)):
                if t.kind == "ptr":
                    if isinstance(a, (bytearray, memoryview)):
                        addr = self.alloc(len(a))
                        self.write(addr, a)
                        buffers.append((addr, a))
                        a = addr
                    elif a is None:
                        a = 0
                    elif not isinstance(a, int):
                        raise TypeError(f"{fn.name}: argument {i + 1} ({t.spelling}) wants a bytearray, an address "
                                        f"or None, not {type(a).__name__}")
                elif not isinstance(a, int):
                    raise TypeError(f"{fn.name}: argument {i + 1} ({t.spelling}) wants an int")
                lo, hi = (-(1 << (t.bits - 1)), (1 << (t.bits - 1)) - 1) if t.signed else (0, (1 << t.bits) - 1)
                if not lo <= a <= hi:
                    raise OverflowError(f"{fn.name}: argument {i + 1} = {a} does not fit {t.spelling}")
                if t.bits == 64:
                    if len(words) % 2 and len(words) < 4:
                        words.append(0)  # a 64-bit value takes an even register pair ...
                    if len(words) == 3:
                        words.append(0)  # ... or goes wholly to the stack
                    if len(words) >= 4 and len(words) % 2:
                        words.append(0)  # 8-byte aligned there
                    words += [a & _M32, (a >> 32) & _M32]
                else:
                    words.append(a & _M32)
            r0, r1 = self.call(fn.name, *words)
            for addr, buf in buffers:
                buf[:] = self.read(addr, len(buf))
        finally:
            self._scratch_top = mark
        if fn.ret.kind == "void":
            return None
        return fn.ret.to_int(r1 << 32 | r0 if fn.ret.bits == 64 else r0)
