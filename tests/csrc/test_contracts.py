"""Every function a runtime header declares at namespace level carries its contract: a ``///``
comment in the declaration's paragraph (what, complexity, failure mode), as the model's
docstrings do. Functions declared together share one comment."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tinydsm.toolchain.native_build import CSRC

HEADERS = sorted((CSRC / "src").rglob("*.hpp"))
#: A free function's declaration or inline definition at column 0.
DECL = re.compile(r"^(?:inline\s+|constexpr\s+)?(?:const\s+)?[A-Za-z_][\w:]*(?:<[^>]*>)?[\s*&]+\**([a-z_]\w*)\(")


def undocumented(text: str) -> list[str]:
    """The functions of ``text`` whose paragraph has no ``///`` line above the declaration."""
    lines = text.splitlines()
    missing = []
    for i, line in enumerate(lines):
        m = DECL.match(line)
        if not m:
            continue
        j = i - 1
        while j >= 0 and lines[j].strip() and not lines[j].lstrip().startswith("///"):
            j -= 1
        if j < 0 or not lines[j].strip():
            missing.append(m.group(1))
    return missing


@pytest.mark.parametrize("path", HEADERS, ids=lambda p: p.relative_to(CSRC).as_posix())
def test_every_public_function_has_a_contract_comment(path: Path):
    assert undocumented(path.read_text()) == []


def test_the_check_finds_an_undocumented_function():
    text = "/// documented\nint32_t a(int32_t x);\n\nint32_t b(int32_t x);\ninline bool c() { return true; }\n"
    assert undocumented(text) == ["b", "c"]
    fixed = (CSRC / "src" / "fixed.hpp").read_text().splitlines()
    assert sum(bool(DECL.match(line)) for line in fixed) >= 17  # every q16_* is seen
