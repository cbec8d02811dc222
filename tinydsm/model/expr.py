"""The fitness language: small integer expressions over a skill's observation (Sec. III-A-2).

A skill's fitness vectors t, r, o (fitness.py) are each a list of expressions such as
``max(dx, 20)``, ``t0 >> 2`` or ``abs(dy)``. Every value is an int32; an observation field
and a literal are Q16.16 in the field's unit (``20`` next to ``dx`` is 20 mm). Each operation
has one fixed-point meaning (docs/paper-notes.md, "The fitness language"):

- ``a + b``, ``a - b``, ``-a``: the exact sum or difference;
- ``a * k``: the Q16.16 product by a constant, rounded half up: (a k + 2^15) >> 16 (fixed.q16_mul);
- ``a / k``: the Q16.16 quotient by a nonzero constant, rounded half away from zero:
  round(a 2^16 / k) (fixed.div_round_away);
- ``min(a, b)``, ``max(a, b)``, ``abs(a)``;
- ``a >> n``: the arithmetic shift, rounding toward minus infinity; ``a << n``: a times 2^n
  (n a whole number 0..31; a negative value is never shifted, fixed.py's rule).

Nothing saturates and nothing wraps: ``bounds`` gives each node's interval from the
observation's domain, and a spec whose interval leaves int32 anywhere is refused at load
(``check``). The product and quotient are formed in int64 (|a k| < 2^62, |a 2^16| < 2^47).

An expression is a tuple tree, ``(op, *operands)``; ``postfix`` flattens it for the runtime.
"""

from __future__ import annotations

import re
from decimal import Decimal
from typing import Mapping, Sequence

from .errors import ConfigError
from .fixed import Q16_MAX, Q16_MIN, Q16_ONE, div_round_away, q16_from_float

__all__ = ["Expr", "parse", "number_text", "evaluate", "bounds", "check", "fold", "postfix", "OPS", "unparse",
           "MAX_NODES"]

#: An expression node: ("obs", i) an observation field, ("t", i) the target t_i (in r and o),
#: ("const", q), ("neg", a), ("add", a, b), ("sub", a, b), ("mul", a, q), ("div", a, q),
#: ("min", a, b), ("max", a, b), ("abs", a), ("shr", a, n), ("shl", a, n).
Expr = tuple
#: Opcodes of the postfix form, in the order the runtime numbers them (csrc mirrors it).
OPS = ("obs", "t", "const", "neg", "add", "sub", "mul", "div", "min", "max", "abs", "shr", "shl")
#: The most nodes one expression may have: a fitness term is small, and the runtime's stack is bounded.
MAX_NODES = 32
_TOKEN = re.compile(r"\s*(?:(?P<num>\d+(?:\.\d*)?|\.\d+)|(?P<name>[A-Za-z_][A-Za-z0-9_]*)|(?P<op>>>|<<|[-+*/(),]))")
_FUNCS = {"min": 2, "max": 2, "abs": 1}


class _Parser:
    """Recursive descent over: shift := sum (('>>'|'<<') INT)*; sum := prod (('+'|'-') prod)*;
    prod := unary (('*'|'/') const)*; unary := '-' unary | atom; atom := NUMBER | NAME | f(args) | (shift).
    Shifts bind loosest, as in C."""

    def __init__(self, text: str, names: Mapping[str, Expr], where: str) -> None:
        self.where, self.names, self.text = where, names, text
        self.tokens: list[tuple[str, str]] = []
        pos = 0
        text = text.rstrip()
        while pos < len(text):
            m = _TOKEN.match(text, pos)
            if m is None or m.end() == pos:
                self.fail(f"cannot read {text[pos:].strip()[:10]!r}")
            kind = m.lastgroup or "op"
            self.tokens.append((kind, m.group(kind)))
            pos = m.end()
        self.i = 0
        self.depth = 0  #: the nesting of the parse: parentheses, calls and unary minuses

    def nest(self) -> None:
        """One level deeper; refused past MAX_NODES levels, so a parse's recursion stays bounded."""
        self.depth += 1
        if self.depth > MAX_NODES:
            self.fail(f"is nested more than {MAX_NODES} levels deep")

    def fail(self, problem: str) -> None:
        raise ConfigError(self.where, self.text, problem)

    def peek(self) -> tuple[str, str] | None:
        return self.tokens[self.i] if self.i < len(self.tokens) else None

    def take(self, value: str | None = None) -> tuple[str, str]:
        tok = self.peek()
        if tok is None or value is not None and tok[1] != value:
            self.fail(f"expected {value or 'more'} {'here' if tok is None else 'before ' + repr(tok[1])}")
        assert tok is not None
        self.i += 1
        return tok

    def whole(self) -> Expr:
        e = self.shift()
        if self.peek() is not None:
            self.fail(f"unexpected {self.peek()[1]!r}")  # type: ignore[index]
        return e

    def shift(self) -> Expr:
        e = self.sum()
        while (tok := self.peek()) is not None and tok[1] in (">>", "<<"):
            self.take()
            kind, n = self.take()
            if kind != "num" or not n.isdigit() or int(n) > 31:
                self.fail(f"a shift takes a whole number 0..31, not {n!r}")
            e = ("shr" if tok[1] == ">>" else "shl", e, int(n))
        return e

    def sum(self) -> Expr:
        e = self.prod()
        while (tok := self.peek()) is not None and tok[1] in "+-" and tok[0] == "op":
            self.take()
            e = ("add" if tok[1] == "+" else "sub", e, self.prod())
        return e

    def prod(self) -> Expr:
        e = self.unary()
        while (tok := self.peek()) is not None and tok[1] in ("*", "/"):
            self.take()
            k = self.unary()
            if k[0] != "const":
                self.fail(f"'{tok[1]}' takes a constant on its right (a number or a named constant)")
            if tok[1] == "/" and k[1] == 0:
                self.fail("division by zero")
            e = ("mul" if tok[1] == "*" else "div", e, k[1])
        return e

    def unary(self) -> Expr:
        tok = self.peek()
        if tok is not None and tok[1] == "-":
            self.take()
            self.nest()
            a = self.unary()
            self.depth -= 1
            return ("const", -a[1]) if a[0] == "const" else ("neg", a)
        return self.atom()

    def atom(self) -> Expr:
        kind, text = self.take()
        if kind == "num":
            if float(text) >= Q16_MAX / Q16_ONE:
                self.fail(f"the number {text} is beyond Q16.16")
            return ("const", q16_from_float(float(text)))
        if text == "(":
            self.nest()
            e = self.shift()
            self.take(")")
            self.depth -= 1
            return e
        if kind != "name":
            self.fail(f"unexpected {text!r}")
        if text in _FUNCS:
            self.take("(")
            self.nest()
            args = [self.shift()]
            while self.peek() is not None and self.peek()[1] == ",":  # type: ignore[index]
                self.take()
                args.append(self.shift())
            self.take(")")
            self.depth -= 1
            if len(args) != _FUNCS[text]:
                self.fail(f"{text}() takes {_FUNCS[text]} argument{'s' * (_FUNCS[text] > 1)}")
            return (text, *args)
        if text not in self.names:
            self.fail(f"unknown name {text!r}; known: {', '.join(sorted(self.names)) or 'none'}")
        return self.names[text]


def _count(e: Expr) -> int:
    """The nodes of ``e``, iteratively: a chain of sums parses into a tree as deep as it is long."""
    n, stack = 0, [e]
    while stack:
        node = stack.pop()
        n += 1
        stack.extend(a for a in node[1:] if isinstance(a, tuple))
    return n


def number_text(x: object, where: str) -> str:
    """A TOML number given where an expression goes, as the literal the parser reads: positional,
    never an exponent (1e-05 is the float's exact decimal, 0.0000100000000000000008180305...,
    so the literal is the float itself). Raises ConfigError for anything else."""
    if isinstance(x, bool) or not isinstance(x, (int, float)) or x != x or x in (float("inf"), float("-inf")):
        raise ConfigError(where, x, "must be an expression (a string or a finite number)")
    if abs(x) >= Q16_MAX / Q16_ONE:  # as the parser's literals, named as written
        raise ConfigError(where, x, "the number is beyond Q16.16")
    if isinstance(x, int) or "e" not in repr(x):
        return repr(x)
    return format(Decimal(x), "f")


def parse(text: str, names: Mapping[str, Expr], where: str) -> Expr:
    """The expression ``text``; ``names`` maps each name it may use to its node. O(len(text)).

    Raises ConfigError(where, text, ...) for a syntax error, an unknown name, a product or
    quotient by a non-constant, a shift by anything but 0..31, more than MAX_NODES nodes or
    nesting more than MAX_NODES levels deep.
    """
    if not isinstance(text, str):
        text = number_text(text, where)
    e = _Parser(text, names, where).whole()
    if _count(e) > MAX_NODES:
        raise ConfigError(where, text, f"has more than {MAX_NODES} operations")
    return e


def evaluate(e: Expr, obs: Sequence[int], t: Sequence[int] = ()) -> int:
    """The value of ``e`` for the observation ``obs`` (and targets ``t``). O(nodes).

    Exact integers: a spec ``check`` admitted never leaves int32 on its domain.
    """
    op = e[0]
    if op == "obs":
        return obs[e[1]]
    if op == "t":
        return t[e[1]]
    if op == "const":
        return e[1]
    a = evaluate(e[1], obs, t)
    if op == "neg":
        return -a
    if op == "abs":
        return abs(a)
    if op == "mul":
        return (a * e[2] + (Q16_ONE >> 1)) >> 16  # half up, as fixed.q16_mul
    if op == "div":
        return div_round_away(a * Q16_ONE, e[2])
    if op == "shr":
        return a >> e[2]
    if op == "shl":
        return a * (1 << e[2])
    b = evaluate(e[2], obs, t)
    if op == "add":
        return a + b
    if op == "sub":
        return a - b
    if op == "min":
        return min(a, b)
    return max(a, b)  # "max"


def bounds(e: Expr, obs: Sequence[tuple[int, int]], t: Sequence[tuple[int, int]] = ()) -> tuple[int, int]:
    """The interval [lo, hi] ``e`` takes when each observation field lies in its interval.

    Interval arithmetic: each operation is monotone in each operand (or, for abs, has its
    extremes at the ends or 0), so the bound is tight for one use of each field.
    """
    op = e[0]
    if op == "obs":
        return obs[e[1]]
    if op == "t":
        return t[e[1]]
    if op == "const":
        return e[1], e[1]
    lo, hi = bounds(e[1], obs, t)
    if op == "neg":
        return -hi, -lo
    if op == "abs":
        return (0 if lo <= 0 <= hi else min(abs(lo), abs(hi))), max(abs(lo), abs(hi))
    if op in ("mul", "div", "shr", "shl"):
        ends = sorted(evaluate((op, ("const", v), e[2]), ()) for v in (lo, hi))
        return ends[0], ends[1]
    blo, bhi = bounds(e[2], obs, t)
    if op == "add":
        return lo + blo, hi + bhi
    if op == "sub":
        return lo - bhi, hi - blo
    if op == "min":
        return min(lo, blo), min(hi, bhi)
    return max(lo, blo), max(hi, bhi)  # "max"


def _nodes(e: Expr):
    for a in e[1:]:
        if isinstance(a, tuple):
            yield from _nodes(a)
    yield e


def check(e: Expr, obs: Sequence[tuple[int, int]], t: Sequence[tuple[int, int]], where: str,
          text: str, obs_names: Sequence[str] = ()) -> tuple[int, int]:
    """``bounds`` of ``e``, refusing it (ConfigError naming ``where``) when any node, the whole
    included, can leave int32 on the observation's domain. O(nodes^2) (nodes <= MAX_NODES)."""
    for node in _nodes(e):
        lo, hi = bounds(node, obs, t)
        if lo < Q16_MIN or hi > Q16_MAX:
            raise ConfigError(where, text, f"the term {unparse(node, obs_names)} can reach "
                                           f"[{lo / Q16_ONE:g}, {hi / Q16_ONE:g}], outside int32 Q16.16 "
                                           f"[{Q16_MIN / Q16_ONE:g}, {Q16_MAX / Q16_ONE:g}]")
    return bounds(e, obs, t)


def unparse(e: Expr, obs_names: Sequence[str] = ()) -> str:
    """A readable form of ``e`` (constants in Q16.16 units), for error lines and the docs."""
    op = e[0]
    if op == "obs":
        return obs_names[e[1]] if e[1] < len(obs_names) else f"o[{e[1]}]"
    if op == "t":
        return f"t{e[1]}"
    if op == "const":
        return f"{e[1] / Q16_ONE:g}"
    a = unparse(e[1], obs_names)
    if op in ("neg",):
        return f"-({a})"
    if op in ("abs",):
        return f"abs({a})"
    if op in ("mul", "div"):
        return f"({a} {'*' if op == 'mul' else '/'} {e[2] / Q16_ONE:g})"
    if op in ("shr", "shl"):
        return f"({a} {'>>' if op == 'shr' else '<<'} {e[2]})"
    b = unparse(e[2], obs_names)
    if op in ("min", "max"):
        return f"{op}({a}, {b})"
    return f"({a} {'+' if op == 'add' else '-'} {b})"


def fold(e: Expr) -> Expr:
    """``e`` with every operation on constants alone replaced by its value (``d >> 1`` of a
    constant d becomes one constant): the same value everywhere, fewer operations to run."""
    if e[0] in ("obs", "t", "const"):
        return e
    args = tuple(fold(a) if isinstance(a, tuple) else a for a in e[1:])
    node = (e[0], *args)
    if all(a[0] == "const" for a in args if isinstance(a, tuple)):
        return ("const", evaluate(node, ()))
    return node


def postfix(e: Expr) -> list[tuple[int, int]]:
    """``e`` as (opcode, argument) pairs in evaluation order: operands before their operation.

    The argument is the field index (obs, t), the value (const), the constant (mul, div),
    the shift (shr, shl), 0 otherwise: the program a stack machine runs.
    """
    out: list[tuple[int, int]] = []
    op = e[0]
    if op in ("obs", "t", "const"):
        return [(OPS.index(op), e[1])]
    out.extend(postfix(e[1]))
    if op in ("mul", "div", "shr", "shl"):
        out.append((OPS.index(op), e[2]))
        return out
    if len(e) > 2:
        out.extend(postfix(e[2]))
    out.append((OPS.index(op), 0))
    return out
