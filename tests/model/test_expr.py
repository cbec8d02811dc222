"""The fitness language (tinydsm/model/expr.py): its syntax, each operation's one fixed-point
meaning, and the load-time bound: an admitted expression never leaves its interval, which
lies in int32, anywhere on the observation's domain."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tinydsm.model import expr
from tinydsm.model.errors import ConfigError
from tinydsm.model.fixed import Q16_MAX, Q16_MIN, Q16_ONE, q16_from_float
from tinydsm.model.sas_types import MOTION_XY_MAX

NAMES = {"dx": ("obs", 0), "dy": ("obs", 1), "dpsi": ("obs", 2), "t0": ("t", 0), "k": ("const", 3 * Q16_ONE)}
DOMAIN = [(-MOTION_XY_MAX, MOTION_XY_MAX), (-MOTION_XY_MAX, MOTION_XY_MAX), (-180 * Q16_ONE, 180 * Q16_ONE - 1)]


def p(text: str) -> tuple:
    return expr.parse(text, NAMES, "f")


def test_the_paper_kinds_terms_parse_to_their_trees():
    assert p("max(dx, 20)") == ("max", ("obs", 0), ("const", 20 * Q16_ONE))
    assert p("t0 >> 2") == ("shr", ("t", 0), 2)
    assert p("abs(dy)") == ("abs", ("obs", 1))


def test_shifts_bind_loosest_as_in_c_and_products_tightest():
    assert p("dx + 1 >> 1") == ("shr", ("add", ("obs", 0), ("const", Q16_ONE)), 1)
    assert p("dx - dy * 0.5") == ("sub", ("obs", 0), ("mul", ("obs", 1), Q16_ONE // 2))
    assert p("-dx") == ("neg", ("obs", 0)) and p("-2") == ("const", -2 * Q16_ONE)
    assert p("dx / k") == ("div", ("obs", 0), 3 * Q16_ONE)


@pytest.mark.parametrize("text, problem", [
    ("dx * dy", "constant on its right"), ("dx / 0", "division by zero"), ("dx >> 32", "0..31"),
    ("dx >> 1.5", "0..31"), ("dz", "unknown name 'dz'"), ("max(dx)", "takes 2 arguments"),
    ("dx +", "expected more"), ("(dx", "expected )"), ("dx $ 1", "cannot read"), ("40000", "beyond Q16.16"),
    ("+".join(["dx"] * 20), "more than 32 operations"),
    # a config of 1 MiB can hold a term far deeper than Python's recursion: refused, never a traceback
    ("+".join(["dx"] * 5000), "more than 32 operations"), ("(" * 5000 + "dx" + ")" * 5000, "nested more than 32"),
    ("abs(" * 5000 + "dx" + ")" * 5000, "nested more than 32"), ("-" * 5000 + "dx", "nested more than 32"),
    ("(" * 33 + "dx" + ")" * 33, "nested more than 32 levels deep"),
])
def test_a_malformed_term_is_refused_naming_its_key(text, problem):
    with pytest.raises(ConfigError) as info:
        p(text)
    assert info.value.key == "f" and problem in info.value.problem


def test_a_term_nested_32_levels_deep_is_read():
    assert p("(" * 32 + "dx" + ")" * 32) == ("obs", 0)
    e = p("abs(" * 31 + "dx" + ")" * 31)  # 32 nodes, 31 levels
    for _ in range(31):
        assert e[0] == "abs"
        e = e[1]
    assert e == ("obs", 0)


def ev(text: str, *obs: int, t: tuple[int, ...] = ()) -> int:
    return expr.evaluate(p(text), obs, t)


def test_each_operation_has_its_one_fixed_point_meaning():
    # product by a constant: Q16.16, rounded half up (as fixed.q16_mul)
    assert ev("dx * 0.5", 3) == 2 and ev("dx * 0.5", -3) == -1
    # quotient by a constant: Q16.16, rounded half away from zero
    assert ev("dx / 2", 1) == 1 and ev("dx / 2", -1) == -1 and ev("dx / 3", 4 * Q16_ONE) == 87381
    # shifts: >> floors (arithmetic), << multiplies
    assert ev("dx >> 1", -3) == -2 and ev("dx << 3", -3) == -24
    assert ev("abs(dx)", -5) == 5 and ev("min(dx, dy)", 2, -1) == -1 and ev("max(dx, 1)", 0) == Q16_ONE
    assert ev("t0 >> 2", t=(20 * Q16_ONE,)) == 5 * Q16_ONE


@pytest.mark.parametrize("text, reach", [("dx << 1", "dx << 1"), ("dx + dy", "dx + dy"), ("dx * 2", "dx * 2"),
                                         ("dx / 0.5", "dx / 0.5"), ("abs(dx) + abs(dy)", "+")])
def test_a_term_that_can_leave_int32_is_refused_naming_it(text, reach):
    with pytest.raises(ConfigError) as info:
        expr.check(p(text), DOMAIN, [], "skills[0].fitness.r[0]", text)
    assert info.value.key == "skills[0].fitness.r[0]" and "outside int32" in info.value.problem


def test_the_paper_kinds_terms_are_admitted():
    for text in ("max(dx, 20)", "abs(dx)", "abs(dy)", "dpsi", "max(dpsi, 20)", "dx >> 2", "dpsi << 7"):
        expr.check(p(text), DOMAIN, [], "f", text)


_LEAF = st.one_of(st.sampled_from([("obs", 0), ("obs", 1), ("obs", 2)]),
                  st.integers(-1000 * Q16_ONE, 1000 * Q16_ONE).map(lambda v: ("const", v)))


def _node(children):
    k = st.integers(-4 * Q16_ONE, 4 * Q16_ONE)
    return st.one_of(
        st.tuples(st.sampled_from(["add", "sub", "min", "max"]), children, children),
        st.tuples(st.sampled_from(["neg", "abs"]), children),
        st.tuples(st.just("mul"), children, k), st.tuples(st.just("div"), children, k.filter(bool)),
        st.tuples(st.sampled_from(["shr", "shl"]), children, st.integers(0, 31)),
    )


EXPRS = st.recursive(_LEAF, _node, max_leaves=8)


@settings(max_examples=300, deadline=None)
@given(EXPRS, st.lists(st.floats(0, 1), min_size=3, max_size=3), st.lists(st.integers(0, 3), min_size=3, max_size=3))
def test_an_admitted_expression_stays_in_its_bounds_everywhere_on_the_domain(e, where, corner):
    # small domains too, so that deep trees are admitted as often as refused
    dom = [(lo >> c * 8, hi >> c * 8) for (lo, hi), c in zip(DOMAIN, corner)]
    try:
        lo, hi = expr.check(e, dom, [], "f", "e")
    except ConfigError:
        return
    assert Q16_MIN <= lo <= hi <= Q16_MAX
    for pick in (where, [0.0] * 3, [1.0] * 3):  # a point inside, and two corners
        obs = [round(a + (b - a) * w) for (a, b), w in zip(dom, pick)]
        assert lo <= expr.evaluate(e, obs) <= hi


@given(EXPRS)
def test_postfix_runs_on_a_stack_to_the_same_value(e):
    obs = (5 * Q16_ONE, -7 * Q16_ONE, 3)
    stack: list[int] = []
    for op, arg in expr.postfix(e):
        name = expr.OPS[op]
        if name in ("obs", "const"):
            stack.append(obs[arg] if name == "obs" else arg)
        elif name in ("mul", "div", "shr", "shl", "neg", "abs"):
            a = stack.pop()
            stack.append(expr.evaluate((name, ("const", a), arg) if name not in ("neg", "abs")
                                       else (name, ("const", a)), ()))
        else:
            b, a = stack.pop(), stack.pop()
            stack.append(expr.evaluate((name, ("const", a), ("const", b)), ()))
    assert stack == [expr.evaluate(e, obs)]


@given(EXPRS, st.lists(st.integers(-1000, 1000), min_size=3, max_size=3))
def test_folding_constants_keeps_the_value_and_never_adds_operations(e, obs):
    folded = expr.fold(e)
    assert expr.evaluate(folded, obs) == expr.evaluate(e, obs)
    assert len(expr.postfix(folded)) <= len(expr.postfix(e))
    assert expr.fold(("shr", ("const", 50 * Q16_ONE), 1)) == ("const", 25 * Q16_ONE)


@pytest.mark.parametrize("x", [20, 20.0, 0.5, -0.25, 1e-3, 1e-05, 7.62939453125e-06, 2.5e-300, 32767.5])
def test_a_toml_number_for_a_term_is_its_q16_value_exponent_or_not(x):
    """A TOML float such as 1e-05 was read as the text '1e-05', which the language has no
    exponent for ("unexpected 'e'")."""
    assert p(x) == ("const", q16_from_float(float(x)))


@pytest.mark.parametrize("x, problem", [(True, "a string or a finite number"), (float("inf"), "finite number"),
                                        (float("nan"), "finite number"), (1e40, "beyond Q16.16"),
                                        (-32768.0, "beyond Q16.16"), ([1], "a string or a finite number")])
def test_a_term_that_is_no_string_nor_finite_number_is_refused_as_written(x, problem):
    with pytest.raises(ConfigError) as info:
        p(x)
    assert info.value.key == "f" and info.value.value is x and problem in info.value.problem
