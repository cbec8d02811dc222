"""The C API's codes (csrc/include/tinydsm.h, enum dsm_code) are one space: each value one name,
the model's AllocError and Invariant by name and value, the runtime's own (csrc/api/codes.cpp
asserts the C++ enums at compile time), and dsm_strerror names each."""

from __future__ import annotations

import re
from pathlib import Path

from tinydsm.model.memory import AllocError, Invariant
from tinydsm.toolchain.native import STEP_CODES

from .codes import CODE

#: The model's invariants that the C++ checkers do not check (result.hpp): no code of theirs.
PYTHON_ONLY = {Invariant.TILING, Invariant.LEDGER}


def test_each_value_has_one_name():
    assert CODE["DSM_OK"] == 0
    assert len(set(CODE.values())) == len(CODE)
    assert all(name == "DSM_OK" or name.startswith("DSM_E_") for name in CODE)
    assert all(0 <= v <= 0xFF for v in CODE.values())  # they cross as uint8_t


def test_the_models_codes_are_the_headers():
    for e in AllocError:
        assert CODE[f"DSM_E_{e.name}"] == e.value
    for i in Invariant:
        if i not in PYTHON_ONLY:
            assert CODE[f"DSM_E_INV_{i.name}"] == i.value
    assert not {i.value for i in PYTHON_ONLY} & set(CODE.values())
    by_value = {v: n for n, v in CODE.items()}
    for value, name in STEP_CODES.items():  # the names the native agent's messages use
        assert value in {i.value for i in PYTHON_ONLY} or by_value[value].endswith(name)


def test_strerror_names_every_code_and_only_those(native):
    ffi, lib = native.ffi, native.lib
    text = {v: ffi.string(lib.dsm_strerror(v)).decode() for v in range(-1, 257)}
    for name, value in CODE.items():
        assert text[value].startswith(f"{name}: ") and len(text[value]) > len(name) + 2
        assert getattr(lib, name) == value  # cffi checked the cdef's enum against the compiled header
    for e in AllocError:
        assert text[e.value] == f"DSM_E_{e.name}: {e.meaning}"
    unknown = {v for v in text if v not in CODE.values()}
    assert unknown and all(text[v] == "unknown code" for v in unknown)


#: Pointers a code-returning function may be given null, by its header's comment.
MAY_BE_NULL = {("dsm_step", 3), ("dsm_replay_step", 8)}  # the step's info: a step whose info is discarded


def _null_cases():
    from tinydsm.toolchain.c_api import functions

    for f in functions():
        if f.ret.kind == "int" and f.ret.bits == 8 and not f.ret.signed:  # a code (uint8_t)
            for i, p in enumerate(f.params):
                if p.kind == "ptr" and (f.name, i) not in MAY_BE_NULL:
                    yield f, i


def test_every_code_returning_function_refuses_each_null_pointer(native):
    """The header's contract: a function returning a code returns DSM_E_ARGUMENT for a null
    pointer it needs, whatever its other arguments (here: 1 for each scalar, a zeroed
    aligned buffer for each other pointer)."""
    ffi, lib = native.ffi, native.lib
    cases = list(_null_cases())
    assert len(cases) > 30
    for f, null_at in cases:
        args, buffers = [], []  # buffers: the owners, alive for the call (a cast keeps none)
        for i, p in enumerate(f.params):
            if p.kind != "ptr":
                args.append(1)
            elif i == null_at:
                args.append(ffi.NULL)
            else:
                buffers.append(ffi.new("uint64_t[1024]"))
                args.append(ffi.cast(p.spelling, buffers[-1]))
        assert getattr(lib, f.name)(*args) == CODE["DSM_E_ARGUMENT"], (f.name, null_at)


def test_docs_architecture_md_names_every_code_space_and_step_error():
    """The code spaces and the agent's codes as docs/architecture.md lists them: every code of the
    header lies in a listed space, each space holds a code, and the StepError names are the
    runtime's (csrc/src/result.hpp), in its order."""
    root = Path(__file__).resolve().parents[2]
    text = " ".join((root / "docs" / "architecture.md").read_text().split())
    spaces = [(int(a), int(b)) for a, b in re.findall(r"(\d+)–(\d+)", text.split("one-byte codes", 1)[1].split(";")[0])]
    assert len(spaces) >= 5, spaces
    codes = [v for v in CODE.values() if v]
    assert [v for v in codes if not any(a <= v <= b for a, b in spaces)] == []
    assert [s for s in spaces if not any(s[0] <= v <= s[1] for v in codes)] == []
    listed = re.search(r"`StepError` 64–95 \(([^)]*)\)", text).group(1)
    enum = (root / "csrc" / "src" / "result.hpp").read_text().split("enum class [[nodiscard]] StepError", 1)[1]
    runtime = re.findall(r"^\s+([A-Z_]+) = \d+,", enum.split("};", 1)[0], re.M)
    assert re.findall(r"`(\w+)`", listed) == [n for n in runtime if n != "OK"]
