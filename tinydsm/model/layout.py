"""C struct layouts: the one source of truth for every runtime record.

Each record of the model is declared once as named fields with C types. Its
size, alignment and field offsets follow the ARM AAPCS as GCC applies it on
Cortex-M0+: natural alignment for every scalar (8 bytes for 64-bit fields, 4 for
pointers), each field placed at the next multiple of its alignment, the struct
aligned to its most-aligned member and its size rounded up to that alignment.

The model reads and writes records only through ``Record`` views on the
simulated SRAM, so the bytes it holds are the bytes the firmware holds; the C++
side pins ``sizeof``/``offsetof`` to these numbers with generated static_asserts.
"""

from __future__ import annotations

import struct
import sys
from dataclasses import dataclass
from typing import Iterator, Sequence, Union

# Record.view exposes image bytes in the host's order: that must be the target's.
assert sys.byteorder == "little", "tinydsm's SRAM image is little-endian, as the RP2040 is"

__all__ = [
    "CType", "INT8", "UINT8", "INT16", "UINT16", "INT32", "UINT32", "INT64", "UINT64",
    "PTR", "NO_RECORD", "Field", "Layout", "Record", "align_up",
]


@dataclass(frozen=True, slots=True)
class CType:
    """A C scalar type on the Cortex-M0+ (little-endian, AAPCS)."""

    name: str  #: the C spelling, e.g. "int32_t"
    size: int  #: sizeof, bytes
    align: int  #: alignof, bytes
    fmt: str  #: struct module code (little-endian is applied by Layout)
    signed: bool

    @property
    def min(self) -> int:
        return -(1 << (8 * self.size - 1)) if self.signed else 0

    @property
    def max(self) -> int:
        return (1 << (8 * self.size - 1)) - 1 if self.signed else (1 << (8 * self.size)) - 1


INT8 = CType("int8_t", 1, 1, "b", True)
UINT8 = CType("uint8_t", 1, 1, "B", False)
INT16 = CType("int16_t", 2, 2, "h", True)
UINT16 = CType("uint16_t", 2, 2, "H", False)
INT32 = CType("int32_t", 4, 4, "i", True)
UINT32 = CType("uint32_t", 4, 4, "I", False)
INT64 = CType("int64_t", 8, 8, "q", True)
UINT64 = CType("uint64_t", 8, 8, "Q", False)
#: A pointer on the target: 4 bytes. The model stores SRAM addresses in it.
PTR = CType("uint32_t", 4, 4, "I", False)
#: A PTR to no record (a skill table entry for a record the skill does not hold): no record
#: starts at 2^32 - 1.
NO_RECORD = 0xFFFF_FFFF


def align_up(n: int, align: int) -> int:
    """Round n up to a multiple of align (a power of two)."""
    return (n + align - 1) & ~(align - 1)


@dataclass(frozen=True, slots=True)
class Field:
    """One member: a scalar or nested struct, optionally an array of ``count``."""

    name: str
    type: Union[CType, "Layout"]
    count: int = 1  #: array length; 1 means a plain member
    offset: int = 0  #: filled in by Layout

    @property
    def size(self) -> int:
        return self.type.size * self.count


FieldSpec = Union[tuple[str, Union[CType, "Layout"]], tuple[str, Union[CType, "Layout"], int]]


class Layout:
    """A C struct: fields in declaration order with AAPCS offsets.

    >>> L = Layout("Pair", [("a", UINT8), ("b", INT64), ("c", UINT16, 3)])
    >>> L.offset("b"), L.offset("c"), L.size, L.align
    (8, 16, 24, 8)
    """

    def __init__(self, name: str, fields: Sequence[FieldSpec]) -> None:
        if not fields:
            raise ValueError(f"layout {name} has no fields")  # C forbids empty structs
        self.name = name
        placed: list[Field] = []
        offset = 0
        align = 1
        for spec in fields:
            fname, ftype, count = (spec + (1,))[:3]  # type: ignore[operator]
            if count < 1:
                raise ValueError(f"layout {name}.{fname}: array length {count} < 1")
            offset = align_up(offset, ftype.align)
            placed.append(Field(fname, ftype, count, offset))
            offset += ftype.size * count
            align = max(align, ftype.align)
        self.fields: tuple[Field, ...] = tuple(placed)
        self.align = align
        self.size = align_up(offset, align)
        self._by_name = {f.name: f for f in placed}
        if len(self._by_name) != len(placed):
            raise ValueError(f"layout {name} has duplicate field names")
        self._codecs = {
            f.name: struct.Struct("<" + f.type.fmt) for f in placed if isinstance(f.type, CType)
        }

    def field(self, name: str) -> Field:
        return self._by_name[name]

    def offset(self, name: str) -> int:
        return self._by_name[name].offset

    def __iter__(self) -> Iterator[Field]:
        return iter(self.fields)

    def __repr__(self) -> str:
        return f"Layout({self.name}, size={self.size}, align={self.align})"

    def c_declaration(self) -> str:
        """The struct as C source, for generated headers and documentation."""
        lines = [f"struct {self.name} {{"]
        for f in self.fields:
            tname = f.type.name
            suffix = f"[{f.count}]" if f.count > 1 else ""
            lines.append(f"    {tname} {f.name}{suffix};  /* offset {f.offset} */")
        lines.append(f"}};  /* sizeof {self.size}, alignof {self.align} */")
        return "\n".join(lines)


class Record:
    """A view of one record of ``layout`` at byte address ``base`` in ``buf``.

    Reads and writes go through the layout's codecs, so a value that does not
    fit its C type is refused (ValueError) rather than silently wrapped.
    """

    __slots__ = ("buf", "base", "layout")

    def __init__(self, buf: bytearray, base: int, layout: Layout) -> None:
        if base % layout.align:
            raise ValueError(f"{layout.name} at {base:#x} is misaligned (align {layout.align})")
        if base < 0 or base + layout.size > len(buf):
            raise ValueError(f"{layout.name} at {base:#x} lies outside the buffer")
        self.buf = buf
        self.base = base
        self.layout = layout

    def _addr(self, name: str, index: int) -> tuple[Field, int]:
        f = self.layout._by_name[name]
        if not 0 <= index < f.count:
            raise IndexError(f"{self.layout.name}.{name}[{index}] out of range {f.count}")
        return f, self.base + f.offset + index * f.type.size

    def get(self, name: str, index: int = 0) -> int:
        f, addr = self._addr(name, index)
        return self.layout._codecs[name].unpack_from(self.buf, addr)[0]

    def set(self, name: str, value: int, index: int = 0) -> None:
        f, addr = self._addr(name, index)
        t = f.type
        assert isinstance(t, CType)
        if not t.min <= value <= t.max:
            raise ValueError(f"{self.layout.name}.{name} = {value} does not fit {t.name}")
        self.layout._codecs[name].pack_into(self.buf, addr, value)

    def view(self, name: str) -> memoryview:
        """The scalar array field ``name`` as a live memoryview of its C type.

        Reads and writes go straight to the image (the host is little-endian,
        as the target is); a value that does not fit the type raises.
        """
        f = self.layout._by_name[name]
        assert isinstance(f.type, CType)
        start = self.base + f.offset
        return memoryview(self.buf)[start:start + f.size].cast(f.type.fmt)

    def sub(self, name: str, index: int = 0) -> "Record":
        """The nested struct member ``name[index]`` as a Record."""
        f, addr = self._addr(name, index)
        assert isinstance(f.type, Layout)
        return Record(self.buf, addr, f.type)

    def bytes(self) -> bytes:
        return bytes(self.buf[self.base:self.base + self.layout.size])

    def zero(self) -> None:
        self.buf[self.base:self.base + self.layout.size] = bytes(self.layout.size)
