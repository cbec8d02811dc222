"""tinydsm.toolchain.c_api reads every prototype of csrc/dsm_api.h with its ABI types; a struct passed
by value is refused, since nothing marshals it."""

from __future__ import annotations

import re

import pytest

from tinydsm.toolchain.c_api import HEADER, function, functions


def test_every_declared_function_is_parsed_in_order():
    declared = re.findall(r"^\w[\w\s]*?\b(dsm_\w+)\(", HEADER.read_text(), re.M)
    assert [f.name for f in functions()] == declared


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
