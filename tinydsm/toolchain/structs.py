"""The C API's structs as bytes: every ``typedef struct`` of ``csrc/include/tinydsm.h`` and
``tinydsm_test.h``, parsed.

The emulator passes a struct to target code as bytes in target SRAM, and reads one back
the same way, so its layout must be the C compiler's. It is computed here from the header
(natural alignment, as both AAPCS and the host's x86-64 ABI lay out these fixed-width
fields); tests/toolchain/test_structs.py checks every struct against the host compiler's
``sizeof`` and ``offsetof`` through cffi, so a field added to the header cannot go wrong
silently.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from pycparser import c_ast

from tinydsm.toolchain.c_api import HEADERS, SCALARS, parse

__all__ = ["CField", "CStruct", "c_struct", "c_structs", "pack", "unpack"]

_FORMAT = {(8, False): "B", (8, True): "b", (16, False): "H", (16, True): "h", (32, False): "I",
           (32, True): "i", (64, False): "Q", (64, True): "q"}


class _Nested:
    def __contains__(self, fmt: str) -> bool:
        return fmt in c_structs()


_NESTED = _Nested()


@dataclass(frozen=True, kw_only=True)
class CField:
    name: str
    format: str  #: struct-module code of one element ("I" for a pointer), or a struct's name
    count: int  #: 1, or the array's length
    offset: int
    size: int  #: of one element


@dataclass(frozen=True, kw_only=True)
class CStruct:
    name: str
    fields: tuple[CField, ...]
    size: int
    align: int

    def field(self, name: str) -> CField:
        return next(f for f in self.fields if f.name == name)


def _element(node: c_ast.Node, known: dict[str, CStruct]) -> tuple[str, int, int]:
    """The code, size and alignment of a field's element type (target sizes): a scalar's
    struct-module code, "I" for a pointer, the typedef name of an earlier struct."""
    if isinstance(node, c_ast.PtrDecl):
        return "I", 4, 4  # a target pointer: an address word
    name = " ".join(node.type.names)
    if name in known:
        return name, known[name].size, known[name].align
    bits, signed = SCALARS[name]
    return _FORMAT[bits, signed], bits // 8, bits // 8


def _layout(name: str, decls: list, known: dict[str, CStruct]) -> CStruct:
    fields, offset, align = [], 0, 1
    for d in decls:
        t, count = d.type, 1
        if isinstance(t, c_ast.ArrayDecl):
            count, t = int(t.dim.value), t.type
        fmt, size, a = _element(t, known)
        offset = (offset + a - 1) // a * a
        fields.append(CField(name=d.name, format=fmt, count=count, offset=offset, size=size))
        offset += size * count
        align = max(align, a)
    return CStruct(name=name, fields=tuple(fields), size=(offset + align - 1) // align * align, align=align)


@cache
def c_structs(headers: tuple[Path, ...] = HEADERS) -> dict[str, CStruct]:
    """Every struct typedef of the headers by its typedef name. O(size of the headers).

    Raises KeyError on a field type that is neither a <stdint.h> scalar, a pointer, a
    struct declared before it, nor an array of one of these."""
    out = {}
    for decl in parse(headers).ext:
        if isinstance(decl, c_ast.Typedef) and isinstance(decl.type.type, c_ast.Struct) and decl.type.type.decls:
            out[decl.name] = _layout(decl.name, decl.type.type.decls, out)
    return out


def c_struct(name: str) -> CStruct:
    return c_structs()[name]


def pack(name: str, values: dict | None = None, /, **kw) -> bytearray:
    """The bytes of struct ``name`` with the given fields (the rest, and padding, zero).
    An array field takes a sequence (shorter ones are zero-filled). Raises struct.error on a
    value out of its field's range, KeyError on an unknown field."""
    s = c_struct(name)
    values = {**(values or {}), **kw}
    out = bytearray(s.size)
    known = {f.name for f in s.fields}
    for k in values:
        if k not in known:
            raise KeyError(f"{name}.{k}")
    for f in s.fields:
        v = values.get(f.name, 0)
        items = list(v) if f.count > 1 else [v]
        for i, x in enumerate(items[:f.count]):
            at = f.offset + i * f.size
            if f.format in _NESTED:
                out[at:at + f.size] = pack(f.format, x)
            else:
                struct.pack_into("<" + f.format, out, at, x)
    return out


def unpack(name: str, data: bytes | bytearray | memoryview) -> dict:
    """The fields of struct ``name`` in ``data`` (arrays as lists). O(size)."""
    s = c_struct(name)
    out = {}
    for f in s.fields:
        at = [f.offset + i * f.size for i in range(f.count)]
        vals = ([unpack(f.format, bytes(data[a:a + f.size])) for a in at] if f.format in _NESTED
                else [struct.unpack_from("<" + f.format, data, a)[0] for a in at])
        out[f.name] = vals if f.count > 1 else vals[0]
    return out
