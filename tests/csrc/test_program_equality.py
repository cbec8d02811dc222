"""The C++ fitness language is tinydsm/model/expr.py bit for bit, both ways C++ runs it:

- the interpreter (csrc/src/program.cpp, the C API's units): hypothesis draws expressions
  within the language that the load-time bound admits, and points of the observation's domain,
  and the postfix program run in C++ gives the model's value; the five kinds' templates run
  through it give the C++ kinds' own (t, r, o);
- the straight-line code the firmware runs (tinydsm/codegen/skill_code.py, dsm_skills.cpp):
  drawn skill fitnesses and the templates' fitness and A, emitted and compiled in one build,
  give the model's vectors and actions."""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tinydsm.config.robot import load_robot
from tinydsm.model import expr
from tinydsm.model.errors import ConfigError
from tinydsm.model.program import RUNTIME_LIMITS
from tinydsm.model.reasoner import Motion
from tinydsm.model.skills import fitness_vectors

from tests.csrc.test_skills_equality import motions, specs
from tests.csrc.units import skill_spec
from tests.model.test_expr import DOMAIN, EXPRS

ROBOT = load_robot()
#: the millirobot with an LED: motion skills' commands beside a resting LED, LB's beside resting motors
LED_MILLI = load_robot(Path(__file__).resolve().parents[2] / "examples" / "millirobot-led.toml")
#: every skill with commands of both, with its robot: the built-in robot's ActionsFns as built
ACTING = [(r, s) for r in (ROBOT, LED_MILLI) for s in r.skills if s.program.commands]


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
    cases = {128: [], 129: [(2, 1), (7, 0)], 130: [(4, 0)], 131: [(0, 3)], 132: [(2, 0)] * 33}
    cases[130] = [(2, 1), (2, 1)]  # two values left
    for code, prog in cases.items():
        ops = native.ffi.new("dsm_program_op[]", [{"op": a, "arg": b} for a, b in prog] or [{"op": 0, "arg": 0}])
        out = native.ffi.new("int32_t *", 7)
        obs = native.ffi.new("int32_t[3]")
        assert native.lib.dsm_program_eval(ops, len(prog), obs, 3, obs, 0, out) == code, prog
        assert out[0] == 7


def run_fitness(native, p, obs):
    code, lens = p.fitness_table()
    n = len(p.t)
    ops = native.ffi.new("dsm_program_op[]", [{"op": a, "arg": b} for a, b in code])
    t, r, o = (native.ffi.new("int32_t[]", n) for _ in range(3))
    got = native.lib.dsm_program_fitness(ops, native.ffi.new("uint8_t[]", lens), n, native.ffi.new("int32_t[]", obs),
                                         len(obs), t, r, o)
    return got, (list(t), list(r), list(o))


@functools.cache  # one strategy per n: built afresh on every draw, hypothesis re-validated it each time
def _with_targets(n):
    leaf = st.one_of(st.sampled_from([("obs", 0), ("obs", 1), ("obs", 2)] + [("t", i) for i in range(n)]),
                     st.integers(-1000 << 16, 1000 << 16).map(lambda v: ("const", v)))
    return st.recursive(leaf, lambda c: st.one_of(
        st.tuples(st.sampled_from(["add", "sub", "min", "max"]), c, c), st.tuples(st.just("abs"), c),
        st.tuples(st.just("shr"), c, st.integers(0, 31)), st.tuples(st.just("mul"), c, st.integers(-4 << 16, 4 << 16))),
        max_leaves=5)


@st.composite
def programs(draw):
    """A written skill's fitness within the language: n terms each, admitted by check_program."""
    from tinydsm.model.program import MOTION_OBSERVATION, SkillProgram, check_program

    n = draw(st.integers(1, 4))
    t = tuple(draw(EXPRS) for _ in range(n))
    r = tuple(("abs", draw(_with_targets(n))) for _ in range(n))  # r >= 0, as check_program requires
    o = tuple(draw(_with_targets(n)) for _ in range(n))
    p = SkillProgram(sensor="pose", observation=MOTION_OBSERVATION, t=t, r=r, o=o)
    shrink = draw(st.integers(0, 3))
    dom = [(lo >> shrink * 8, hi >> shrink * 8) for lo, hi in DOMAIN]
    try:
        check_program(p, dom, "s")
    except ConfigError:
        from hypothesis import assume
        assume(False)
    if any(len(expr.postfix(e)) > expr.MAX_NODES for e in (*t, *r, *o)):
        from hypothesis import assume
        assume(False)
    return p, dom


@settings(max_examples=200, deadline=None)
@given(programs(), st.lists(st.floats(0, 1), min_size=3, max_size=3))
def test_a_drawn_skill_fitness_has_the_models_vectors_in_cpp(native, pd, where):
    from tinydsm.model.fitness import fitness

    p, dom = pd
    obs = [round(a + (b - a) * w) for (a, b), w in zip(dom, where)]
    n, vectors = run_fitness(native, p, obs)
    assert n == len(p.t) and vectors == tuple(p.fitness_vectors(obs))
    t, r, o = vectors
    f = native.lib.dsm_fitness(native.ffi.new("int32_t[]", t), native.ffi.new("int32_t[]", r),
                               native.ffi.new("int32_t[]", o), n)
    assert f == fitness(t, r, o)


@given(st.sampled_from(ROBOT.skills), motions)
def test_each_template_table_gives_the_kinds_vectors(native, spec, m):
    obs = [m.dx, m.dy, m.dpsi]
    assert run_fitness(native, spec.program, obs) == (len(spec.program.t), tuple(fitness_vectors(spec, m)))


# -- the straight-line code the firmware runs (tinydsm/codegen/skill_code.py) ---------------------
# The firmware assesses and acts through each skill's generated functions, not the interpreter.
# One build holds the functions of DRAWN drawn programs and of the built-in skills; each is
# checked against the model at drawn points and at its domain's corners.
DRAWN = 150


def _drawn_programs(n):
    from hypothesis import HealthCheck, Phase

    out = []

    @settings(max_examples=n, deadline=None, database=None, derandomize=True, phases=[Phase.generate],
              suppress_health_check=list(HealthCheck))
    @given(programs(), st.lists(st.floats(0, 1), min_size=3, max_size=3))
    def collect(pd, where):
        out.append((*pd, where))

    collect()
    return out


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    """The drawn programs and the built-in skills, compiled as straight-line functions in one
    shared library: (lib, ffi, drawn, n_fitness)."""
    import subprocess

    from cffi import FFI

    from tinydsm.codegen.skill_code import actions_function, fitness_function
    from tinydsm.toolchain.native_build import CSRC, STRICT_FLAGS, include_flags

    drawn = _drawn_programs(DRAWN)
    fits = [fitness_function(f"drawn_{i}", p) for i, (p, _, _) in enumerate(drawn)]
    fits += [fitness_function(f"skill_{i}", s.program) for i, s in enumerate(ROBOT.skills)]
    acts = [actions_function(f"act_{i}", s.program, tuple(r.actuator_type(a) for a in s.program.actuators),
                             r.command_targets(s), len(r.sas_actuators)) for i, (r, s) in enumerate(ACTING)]
    lines = ['#include "program.hpp"', '#include "skills.hpp"', "namespace tinydsm {"]
    for f in (*fits, *acts):
        lines += [f"{f.signature} {{", *(f"    {b}" for b in f.body), "}"]
    lines += ["}", f'extern "C" const tinydsm::FitnessFn FITS[{len(fits)}] = {{{", ".join("&tinydsm::" + f.name for f in fits)}}};',
              f'extern "C" const tinydsm::ActionsFn ACTS[{len(acts)}] = {{{", ".join("&tinydsm::" + f.name for f in acts)}}};']
    d = tmp_path_factory.mktemp("straight")
    (d / "straight.cpp").write_text("\n".join(lines) + "\n")
    so = d / "straight.so"
    subprocess.run(["g++", *STRICT_FLAGS, "-fPIC", "-shared", *include_flags(CSRC), str(d / "straight.cpp"),
                    str(CSRC / "src" / "fixed.cpp"), "-o", str(so)], check=True, capture_output=True, text=True)
    ffi = FFI()
    ffi.cdef("typedef uint32_t (*fit)(const int32_t*, int32_t*, int32_t*, int32_t*);"
             "typedef struct { int32_t value; uint32_t tau_ms; } command;"
             f"typedef struct {{ command cmd[{RUNTIME_LIMITS['actuators']}]; }} action;"
             "typedef uint32_t (*act)(const int32_t*, const int32_t*, action*);"
             f"extern const fit FITS[{len(fits)}]; extern const act ACTS[{len(acts)}];")
    return _Straight(ffi.dlopen(str(so)), ffi, drawn)


class _Straight(tuple):
    """(lib, ffi, drawn), with a short repr for hypothesis's reports."""

    def __new__(cls, *items):
        return super().__new__(cls, items)

    def __repr__(self) -> str:
        return f"<straight-line build of {len(self[2])} drawn programs and the built-in skills>"


def _vectors(lib, ffi, i, obs):
    t, r, o = (ffi.new("int32_t[16]") for _ in range(3))
    n = lib.FITS[i](ffi.new("int32_t[]", list(obs)), t, r, o)
    return n, (list(t)[:n], list(r)[:n], list(o)[:n])


def test_drawn_fitnesses_as_straight_line_code_have_the_models_vectors(straight):
    lib, ffi, drawn = straight
    assert len(drawn) == DRAWN
    for i, (p, dom, where) in enumerate(drawn):
        for pick in (where, [0.0] * 3, [1.0] * 3):
            obs = [round(a + (b - a) * w) for (a, b), w in zip(dom, pick)]
            assert _vectors(lib, ffi, i, obs) == (len(p.t), tuple(p.fitness_vectors(obs))), (i, p, obs)


@given(st.integers(0, len(ROBOT.skills) - 1), motions)
def test_each_template_as_straight_line_code_gives_the_kinds_vectors(straight, i, m):
    lib, ffi, _ = straight
    assert _vectors(lib, ffi, DRAWN + i, [m.dx, m.dy, m.dpsi]) == (len(ROBOT.skills[i].program.t),
                                                                   tuple(fitness_vectors(ROBOT.skills[i], m)))


@given(st.lists(st.integers(0, 8000), min_size=2, max_size=2),  # a force or a tau, in the domain
       st.lists(st.integers(-(1 << 16), 1 << 16), min_size=2, max_size=2))
def test_each_templates_actions_as_straight_line_code_are_the_models(straight, params, base):
    lib, ffi, _ = straight
    for j, (robot, s) in enumerate(ACTING):
        out = ffi.new("action *")
        k, n = len(s.program.params), len(robot.sas_actuators)
        assert lib.ACTS[j](ffi.new("int32_t[]", params), ffi.new("int32_t[]", base), out) == 1
        (want,) = s.program.actions(params[:k], base, robot.command_targets(s), n)
        assert [(c.value, c.tau_ms) for c in out.cmd[0:n]] == [(c.value, c.tau_ms) for c in want], s.name
