"""The C++ fitness language (csrc/tinydsm/program.cpp) is tinydsm/model/expr.py bit for bit:
hypothesis draws expressions within the language that the load-time bound admits, and points
of the observation's domain, and the postfix program run in C++ gives the model's value. The
five kinds' templates run through it give the C++ kinds' own (t, r, o)."""

from __future__ import annotations

import dataclasses

from hypothesis import given, settings
from hypothesis import strategies as st

from tinydsm.config.robot import load_robot
from tinydsm.model import expr
from tinydsm.model.errors import ConfigError
from tinydsm.model.reasoner import Motion
from tinydsm.model.skills import fitness_vectors

from tests.csrc.test_skills_equality import motions, specs
from tests.csrc.units import skill_spec
from tests.model.test_expr import DOMAIN, EXPRS

ROBOT = load_robot()


def run(native, e, obs, t=()):
    code = expr.postfix(e)
    ops = native.ffi.new("dsm_program_op[]", [{"op": op, "arg": arg} for op, arg in code])
    out = native.ffi.new("int32_t *", 12345)
    o = native.ffi.new("int32_t[]", list(obs) or [0])
    tt = native.ffi.new("int32_t[]", list(t) or [0])
    rc = native.lib.dsm_program_eval(ops, len(code), o, len(obs), tt, len(t), out)
    return rc, out[0]


@settings(max_examples=400, deadline=None)
@given(EXPRS, st.lists(st.floats(0, 1), min_size=3, max_size=3), st.lists(st.integers(0, 3), min_size=3, max_size=3))
def test_an_admitted_expression_has_the_models_value_in_cpp(native, e, where, shrink):
    dom = [(lo >> s * 8, hi >> s * 8) for (lo, hi), s in zip(DOMAIN, shrink)]
    try:
        expr.check(e, dom, [], "f", "e")
    except ConfigError:
        return
    if len(expr.postfix(e)) > expr.MAX_NODES:
        return
    for pick in (where, [0.0] * 3, [1.0] * 3):
        obs = [round(a + (b - a) * w) for (a, b), w in zip(dom, pick)]
        assert run(native, e, obs) == (0, expr.evaluate(e, obs))


@given(specs() | st.sampled_from(ROBOT.skills), motions)
def test_the_templates_through_the_interpreter_are_the_cpp_kinds(native, spec, m):
    obs = (m.dx, m.dy, m.dpsi)
    p = spec.program
    t = [run(native, e, obs) for e in p.t]
    r = [run(native, e, obs, [v for _, v in t]) for e in p.r]
    o = [run(native, e, obs, [v for _, v in t]) for e in p.o]
    ct, cr, co = (native.ffi.new("int32_t[3]") for _ in range(3))
    n = native.lib.dsm_fitness_vectors(skill_spec(native, spec), native.ffi.new("dsm_motion *", dataclasses.asdict(m)),
                                       ct, cr, co)
    assert all(rc == 0 for rc, _ in t + r + o)
    assert ([v for _, v in t], [v for _, v in r], [v for _, v in o]) == (list(ct)[:n], list(cr)[:n], list(co)[:n])
    assert ([v for _, v in t], [v for _, v in r], [v for _, v in o]) == tuple(map(list, fitness_vectors(spec, m)))


def test_a_malformed_program_is_refused_with_its_code(native):
    cases = {96: [], 97: [(2, 1), (7, 0)], 98: [(4, 0)], 99: [(0, 3)], 100: [(2, 0)] * 33}
    cases[98] = [(2, 1), (2, 1)]  # two values left
    for code, prog in cases.items():
        ops = native.ffi.new("dsm_program_op[]", [{"op": a, "arg": b} for a, b in prog] or [{"op": 0, "arg": 0}])
        out = native.ffi.new("int32_t *", 7)
        obs = native.ffi.new("int32_t[3]")
        assert native.lib.dsm_program_eval(ops, len(prog), obs, 3, obs, 0, out) == code, prog
        assert out[0] == 7
