"""The suite's own shape: a test module that defines a name twice runs only the second, so the
first could never fail."""

from __future__ import annotations

import ast
import collections
from pathlib import Path

TESTS = Path(__file__).resolve().parent


def _defined_twice(body: list[ast.stmt]) -> list[str]:
    names = collections.Counter(n.name for n in body
                                if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)))
    return [k for k, v in names.items() if v > 1]


def test_no_module_or_class_of_the_suite_defines_a_name_twice():
    twice = []
    for path in sorted(TESTS.rglob("*.py")):
        tree = ast.parse(path.read_text(), filename=str(path))
        twice += [f"{path.relative_to(TESTS)}: {name}" for name in _defined_twice(tree.body)]
        for cls in (n for n in tree.body if isinstance(n, ast.ClassDef)):
            twice += [f"{path.relative_to(TESTS)}: {cls.name}.{name}" for name in _defined_twice(cls.body)]
    assert twice == []


def test_the_check_sees_a_shadowed_test():
    tree = ast.parse("def test_a():\n    assert False\n\n\ndef test_a():\n    pass\n")
    assert _defined_twice(tree.body) == ["test_a"]
