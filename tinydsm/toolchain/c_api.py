"""The C API's functions as data: every prototype of ``csrc/dsm_api.h``, parsed.

The target build keeps each of them in the image (``-Wl,--undefined=``) and the emulator
marshals a call from its signature (AAPCS), so a function added to the header is linked,
callable and benchmarkable with no other change. Only scalar and pointer parameters and
returns are supported (the header's contract: structs pass by pointer).
"""

from __future__ import annotations

from dataclasses import dataclass
import re
from functools import cache
from pathlib import Path

from pycparser import c_ast, c_parser

__all__ = ["HEADER", "CType", "Function", "functions", "function"]

HEADER = Path(__file__).resolve().parents[2] / "csrc" / "dsm_api.h"

#: <stdint.h> as the parser needs it: (bits, signed) of each name.
SCALARS = {
    "uint8_t": (8, False), "int8_t": (8, True), "uint16_t": (16, False), "int16_t": (16, True),
    "uint32_t": (32, False), "int32_t": (32, True), "uint64_t": (64, False), "int64_t": (64, True),
    "bool": (8, False), "char": (8, True), "int": (32, True), "unsigned": (32, False), "size_t": (32, False),
}
PRELUDE = "".join(f"typedef int {name};\n" for name in SCALARS if name not in ("char", "int", "unsigned"))


@dataclass(frozen=True, kw_only=True)
class CType:
    """A parameter's or return's type as the ABI sees it."""

    kind: str  #: "void", "int" or "ptr"
    bits: int  #: 0 for void, 32 for a pointer
    signed: bool
    spelling: str  #: as written, e.g. "const dsm_arena_spec *"

    def to_int(self, word: int) -> int:
        """The value of an integer of this type held in the low bits of ``word``."""
        mask = (1 << self.bits) - 1
        v = word & mask
        return v - (1 << self.bits) if self.signed and v >> (self.bits - 1) else v


@dataclass(frozen=True, kw_only=True)
class Function:
    name: str
    ret: CType
    params: tuple[CType, ...]


def _ctype(node: c_ast.Node) -> CType:
    if isinstance(node, c_ast.PtrDecl):
        inner = _ctype(node.type)
        return CType(kind="ptr", bits=32, signed=False, spelling=f"{inner.spelling} *")
    if isinstance(node, c_ast.TypeDecl) and isinstance(node.type, c_ast.IdentifierType):
        name = " ".join(node.type.names)
        spelling = " ".join([*node.quals, name])
        if name == "void":
            return CType(kind="void", bits=0, signed=False, spelling=spelling)
        if name in SCALARS:
            bits, signed = SCALARS[name]
            return CType(kind="int", bits=bits, signed=signed, spelling=spelling)
        return CType(kind="struct", bits=0, signed=False, spelling=spelling)  # a typedef'd struct
    if isinstance(node, c_ast.TypeDecl) and isinstance(node.type, c_ast.Struct):
        return CType(kind="struct", bits=0, signed=False, spelling=f"struct {node.type.name}")
    raise ValueError(f"dsm_api.h: unsupported type {node!r}")


@cache
def functions(header: Path = HEADER) -> tuple[Function, ...]:
    """Every function the header declares, in its order. O(size of the header).

    Raises ValueError on a by-value struct parameter or return (not marshalled), and
    pycparser's ParseError when the header is not plain C.
    """
    # pycparser takes no comments; the header has no string literals, so a regex suffices
    text = re.sub(r"/\*.*?\*/|//[^\n]*", " ", Path(header).read_text(), flags=re.S)
    ast = c_parser.CParser().parse(PRELUDE + text, filename=str(header))
    out = []
    for decl in ast.ext:
        if not (isinstance(decl, c_ast.Decl) and isinstance(decl.type, c_ast.FuncDecl)):
            continue
        fn = decl.type
        params = []
        for p in (fn.args.params if fn.args else ()):
            t = _ctype(p.type)
            if t.kind == "void":
                continue  # f(void)
            params.append(t)
        ret = _ctype(fn.type)
        if ret.kind == "struct" or any(t.kind == "struct" for t in params):
            raise ValueError(f"dsm_api.h: {decl.name} passes a struct by value")
        out.append(Function(name=decl.name, ret=ret, params=tuple(params)))
    return tuple(out)


def function(name: str) -> Function:
    """The prototype of ``name``; KeyError when the header has none."""
    for f in functions():
        if f.name == name:
            return f
    raise KeyError(name)
