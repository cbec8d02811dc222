"""What an ELF of the target says about itself: section sizes, symbols, heap references.

Read with pyelftools, from a linked image or a relocatable object alike. ``elf_sizes``
gives flash and static RAM as the linker placed them; ``elf_symbol_size`` is the one call
that checks a static array (the DSM image) against the memory model's report;
``heap_references`` finds any allocator function, defined or called.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from elftools.elf.elffile import ELFFile
from elftools.elf.sections import SymbolTableSection

__all__ = ["HEAP_FUNCTIONS", "ElfSizes", "Symbol", "HeapError", "elf_sizes", "elf_symbols", "elf_symbol_size",
           "elf_symbol_address", "heap_references", "check_no_heap"]

#: Every way into a heap on arm-none-eabi: newlib's C and reentrant entry points, its
#: sbrk, and the C++ operators new and delete (Itanium names, size_t = unsigned int).
HEAP_FUNCTIONS = (
    "malloc", "free", "calloc", "realloc", "reallocarray", "memalign", "aligned_alloc", "posix_memalign",
    "valloc", "pvalloc", "_malloc_r", "_free_r", "_calloc_r", "_realloc_r", "_memalign_r", "_sbrk", "_sbrk_r",
    "sbrk", "_Znwj", "_Znaj", "_ZnwjRKSt9nothrow_t", "_ZnajRKSt9nothrow_t", "_ZnwjSt11align_val_t",
    "_ZnajSt11align_val_t", "_ZdlPv", "_ZdaPv", "_ZdlPvj", "_ZdaPvj", "_ZdlPvRKSt9nothrow_t",
    "_ZdaPvRKSt9nothrow_t", "_ZdlPvSt11align_val_t", "_ZdaPvSt11align_val_t", "_ZdlPvjSt11align_val_t",
    "_ZdaPvjSt11align_val_t",
)


class HeapError(Exception):
    """A heap function is reachable from the image (or referenced by an object)."""

    def __init__(self, where: str, names: list[str]) -> None:
        self.names = names
        super().__init__(f"{where}: heap functions reachable: {', '.join(names)} (the runtime must not allocate)")


@dataclass(frozen=True, kw_only=True)
class ElfSizes:
    """Bytes of each output section class, and what they cost on the device."""

    text: int  #: code, the vector table and .ARM.exidx
    rodata: int
    data: int  #: initialised RAM; its image also sits in flash
    bss: int

    @property
    def flash(self) -> int:
        """Flash: text + rodata + the load image of .data."""
        return self.text + self.rodata + self.data

    @property
    def static_ram(self) -> int:
        """Static RAM: .data + .bss (the stack and any heap are reservations, not counted)."""
        return self.data + self.bss


def _open(path: str | Path):
    fh = open(path, "rb")
    return fh, ELFFile(fh)


def elf_sizes(path: str | Path) -> ElfSizes:
    """The allocated sections of ``path`` summed by class. O(sections).

    A section counts by its name's class (.text*, .vectors, .ARM.exidx*, .init_array → text;
    .rodata* → rodata; .data* → data; .bss*, COMMON → bss); only SHF_ALLOC sections count.
    """
    fh, elf = _open(path)
    with fh:
        sums = dict(text=0, rodata=0, data=0, bss=0)
        for sec in elf.iter_sections():
            if not sec["sh_flags"] & 0x2:  # SHF_ALLOC
                continue
            name = sec.name
            if name.startswith((".text", ".vectors", ".ARM.exidx", ".init_array")):
                sums["text"] += sec["sh_size"]
            elif name.startswith(".rodata"):
                sums["rodata"] += sec["sh_size"]
            elif name.startswith(".data"):
                sums["data"] += sec["sh_size"]
            elif name.startswith((".bss", "COMMON")):
                sums["bss"] += sec["sh_size"]
        return ElfSizes(**sums)


@dataclass(frozen=True, kw_only=True)
class Symbol:
    """One entry of an ELF symbol table."""

    name: str
    address: int  #: st_value; a Thumb function's has bit 0 set
    size: int
    kind: str  #: STT_FUNC, STT_OBJECT, STT_NOTYPE, ...
    defined: bool


def elf_symbols(path: str | Path) -> dict[str, Symbol]:
    """Every named symbol of ``path`` (the first of a name wins). O(symbols)."""
    fh, elf = _open(path)
    with fh:
        out: dict[str, Symbol] = {}
        for sec in elf.iter_sections():
            if not isinstance(sec, SymbolTableSection):
                continue
            for sym in sec.iter_symbols():
                if not sym.name or sym.name in out or sym.name.startswith("$"):
                    continue
                out[sym.name] = Symbol(name=sym.name, address=sym["st_value"], size=sym["st_size"],
                                        kind=sym["st_info"]["type"], defined=sym["st_shndx"] != "SHN_UNDEF")
        return out


def elf_symbol_size(path: str | Path, name: str) -> int:
    """The size in bytes of symbol ``name`` (e.g. a static array). KeyError when absent."""
    return elf_symbols(path)[name].size


def elf_symbol_address(path: str | Path, name: str) -> int:
    """The address of ``name``, the Thumb bit cleared. KeyError when absent."""
    sym = elf_symbols(path)[name]
    return sym.address & ~1 if sym.kind == "STT_FUNC" else sym.address


def heap_references(path: str | Path) -> list[str]:
    """The heap functions ``path`` defines or references (an object's undefined symbols
    count), sorted. The ``__wrap_`` names of a link trap count as their functions."""
    names = {n.removeprefix("__wrap_") for n in elf_symbols(path)}
    return sorted(names & set(HEAP_FUNCTIONS))


def check_no_heap(path: str | Path) -> None:
    """Raise HeapError naming every heap function of ``path``; return None if there is none."""
    found = heap_references(path)
    if found:
        raise HeapError(str(path), found)
