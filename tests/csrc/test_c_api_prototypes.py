"""tinydsm.toolchain.c_api reads every prototype of csrc/include/tinydsm.h and tinydsm_test.h with its ABI
types; a struct passed by value is refused, since nothing marshals it; the headers' preprocessor
lines and C++ blocks are left out of what cffi and pycparser read."""

from __future__ import annotations

import re

import pytest

from tinydsm.toolchain.c_api import HEADER, HEADERS, declarations, function, functions, unit_hooks


def test_every_declared_function_is_parsed_in_order():
    declared = [n for h in HEADERS for n in re.findall(r"^\w[\w\s*]*?\b(dsm_\w+)\(", h.read_text(), re.M)]
    assert [f.name for f in functions()] == declared
    assert set(unit_hooks()) == {n for n in declared if n not in HEADER.read_text()}


def test_the_types_are_the_abis():
    seed = function("dsm_rng_seed")
    assert [(p.kind, p.bits, p.signed) for p in seed.params] == [("ptr", 32, False), ("int", 64, False),
                                                                  ("int", 32, False)]
    assert seed.ret.kind == "void"
    assert function("dsm_rng_q16_range").ret.to_int(0xFFFF_FFFF) == -1
    assert function("dsm_arena_alloc").ret.to_int(0x1FF) == 0xFF  # uint8_t: the low byte
    assert function("dsm_arena_alloc").params[2].spelling == "const dsm_arena_spec *"
    with pytest.raises(KeyError):
        function("dsm_nothing")


def test_a_struct_by_value_is_refused(tmp_path):
    header = tmp_path / "h.h"
    header.write_text("/* x */\ntypedef struct s { uint32_t a; } s;\nuint32_t f(s v);\n")
    with pytest.raises(ValueError, match="by value"):
        functions(header)


def test_the_declarations_leave_out_the_preprocessor_and_the_cplusplus_block(tmp_path):
    header = tmp_path / "h.h"
    header.write_text('#ifndef H\n#define H\n#include <stdint.h>\n#ifdef __cplusplus\nextern "C" {\n#endif\n'
                      "uint32_t f(void);\n#ifdef __cplusplus\n}\n#endif\n#endif\n")
    assert declarations(header) == "uint32_t f(void);\n"
    assert [f.name for f in functions(header)] == ["f"]
    header.write_text("#ifdef __cplusplus\nextern \"C\" {\n")
    with pytest.raises(ValueError, match="no #endif"):
        declarations(header)
