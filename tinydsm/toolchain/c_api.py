"""The C API's functions as data: every prototype of ``csrc/include/tinydsm.h`` and
``tinydsm_test.h``, parsed.

The target build keeps each of them in the image (``-Wl,--undefined=``) and the emulator
marshals a call from its signature (AAPCS), so a function added to a header is linked,
callable and benchmarkable with no other change. Only scalar and pointer parameters and
returns are supported (the headers' contract: structs pass by pointer).

The headers are real C headers (an include guard, ``<stdint.h>``, ``extern "C"`` under
``__cplusplus``); ``declarations`` gives what cffi and pycparser read: the text without its
preprocessor lines and without the C++-only blocks.
"""

from __future__ import annotations

from dataclasses import dataclass
import re
from functools import cache
from pathlib import Path

from pycparser import c_ast, c_parser

__all__ = ["HEADER", "TEST_HEADER", "HEADERS", "SCALARS", "CType", "Function", "declarations", "parse", "functions",
           "function", "codes", "unit_hooks"]

_INCLUDE = Path(__file__).resolve().parents[2] / "csrc" / "include"
#: The firmware's C API.
HEADER = _INCLUDE / "tinydsm.h"
#: The units the equality tests call (host and bare test image only).
TEST_HEADER = _INCLUDE / "tinydsm_test.h"
#: Both, in the order they are read (the test header uses the API's types).
HEADERS = (HEADER, TEST_HEADER)

#: <stdint.h> and <stddef.h> as the parser needs them: (bits, signed) of each name, as the
#: target (AAPCS) has them.
SCALARS = {
    "uint8_t": (8, False), "int8_t": (8, True), "uint16_t": (16, False), "int16_t": (16, True),
    "uint32_t": (32, False), "int32_t": (32, True), "uint64_t": (64, False), "int64_t": (64, True),
    "bool": (8, False), "char": (8, True), "int": (32, True), "unsigned": (32, False), "size_t": (32, False),
}
_PRELUDE = "".join(f"typedef int {name};\n" for name in SCALARS if name not in ("char", "int", "unsigned"))


def declarations(header: Path) -> str:
    """The header's C declarations: its text less the preprocessor lines and the lines of each
    ``#ifdef __cplusplus`` block (the ``extern "C"`` braces). O(size of the header).

    Raises ValueError on an ``#ifdef __cplusplus`` without its ``#endif``.
    """
    out, in_cplusplus = [], False
    for line in Path(header).read_text().splitlines(keepends=True):
        directive = line.strip()
        if in_cplusplus:
            in_cplusplus = not directive.startswith("#endif")
            continue
        if directive.startswith("#"):
            in_cplusplus = directive.split() == ["#ifdef", "__cplusplus"]
            continue
        out.append(line)
    if in_cplusplus:
        raise ValueError(f"{header}: an #ifdef __cplusplus has no #endif")
    return "".join(out)


def parse(headers: tuple[Path, ...] = HEADERS) -> c_ast.FileAST:
    """The headers' declarations, in order, as one pycparser AST (the <stdint.h> names as
    typedefs). Raises pycparser's ParseError when they are not plain C."""
    # pycparser takes no comments; the headers have no string literals, so a regex suffices
    text = "".join(re.sub(r"/\*.*?\*/|//[^\n]*", " ", declarations(h), flags=re.S) for h in headers)
    return c_parser.CParser().parse(_PRELUDE + text, filename=str(headers[-1]))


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
    raise ValueError(f"tinydsm.h: unsupported type {node!r}")


@cache
def functions(headers: tuple[Path, ...] | Path = HEADERS) -> tuple[Function, ...]:
    """Every function the headers declare, in their order. O(size of the headers).

    Raises ValueError on a by-value struct parameter or return (not marshalled), and
    pycparser's ParseError when a header is not plain C.
    """
    headers = (headers,) if isinstance(headers, Path) else tuple(headers)
    out = []
    for decl in parse(headers).ext:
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
            raise ValueError(f"{headers[-1].name}: {decl.name} passes a struct by value")
        out.append(Function(name=decl.name, ret=ret, params=tuple(params)))
    return tuple(out)


def unit_hooks() -> tuple[str, ...]:
    """The names of tinydsm_test.h's functions: what the firmware must not link. O(headers)."""
    api = {f.name for f in functions((HEADER,))}
    return tuple(f.name for f in functions() if f.name not in api)


@cache
def codes(header: Path = HEADER) -> dict[str, int]:
    """The header's codes (``enum dsm_code``) by name, in their order. O(size of the header)."""
    out: dict[str, int] = {}
    for node in parse((header,)).ext:
        enum = getattr(node, "type", None)
        if isinstance(enum, c_ast.Enum) and enum.name == "dsm_code":
            for e in enum.values.enumerators:
                out[e.name] = int(e.value.value)
    return out


def function(name: str) -> Function:
    """The prototype of ``name``; KeyError when the header has none."""
    for f in functions():
        if f.name == name:
            return f
    raise KeyError(name)
