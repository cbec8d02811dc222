"""The package's layers: each imports only the layers below it (docs/architecture.md).

Every import of every module under tinydsm/ counts, at module level, inside a function or
under ``TYPE_CHECKING``. The rules:

- a module imports tinydsm modules of its own layer or of a layer below it, never above, and
  never of another package of its own rank (``link`` and ``hil`` are apart);
- ``tinydsm.model`` imports only the standard library and ``tinydsm.model``;
- no module imports a private name (``_x``) of another module, nor reads one as an attribute
  of what it imported from tinydsm (``agent_mod._x``, ``MemoryMap._x``); an attribute of a
  local value (``self.memory._x``) is not traced;
- the modules import each other without a cycle when they run (an annotation under
  ``TYPE_CHECKING`` may name a module of its own layer that imports it).

The checker runs on source text, so the tests below also show it catching planted imports.
"""

from __future__ import annotations

import ast
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "tinydsm"

#: The layers, lowest first; a tuple is several packages of one rank.
LAYERS: tuple[str | tuple[str, ...], ...] = (
    "model", "protocol", "config", "plan", "codegen", "sim", "toolchain", "experiments", ("link", "hil"), "cli",
)
RANK = {p: i for i, layer in enumerate(LAYERS) for p in ((layer,) if isinstance(layer, str) else layer)}
#: ``tinydsm`` itself holds only ``__version__``; ``tinydsm.__main__`` is ``python -m tinydsm``, above all.
TOP_RANK = len(LAYERS)


@dataclass(frozen=True)
class Import:
    line: int
    target: str  #: the tinydsm module (or the first part of another top-level module) imported
    name: str | None  #: the name taken from it, for ``from X import name``
    typing_only: bool  #: under ``if TYPE_CHECKING:``, for annotations only


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def all_modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _typing_blocks(tree: ast.AST) -> set[int]:
    """The ids of the import nodes under ``if TYPE_CHECKING:`` (or ``typing.TYPE_CHECKING``)."""
    out: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            out.update(id(n) for stmt in node.body for n in ast.walk(stmt))
    return out


def imports(module: str, source: str, *, is_package: bool, known: set[str]) -> list[Import]:
    """Every import of ``source`` (module ``module``), resolved to absolute module names."""
    package = module if is_package else module.rpartition(".")[0]
    tree = ast.parse(source)
    typing = _typing_blocks(tree)
    out = []
    for node in ast.walk(tree):
        only = id(node) in typing
        if isinstance(node, ast.Import):
            out.extend(Import(node.lineno, a.name, None, only) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - node.level + 1]
                base_name = ".".join(base + ([node.module] if node.module else []))
            else:
                base_name = node.module or ""
            for a in node.names:
                sub = f"{base_name}.{a.name}"
                out.append(Import(node.lineno, sub, None, only) if sub in known
                           else Import(node.lineno, base_name, a.name, only))
    return out


def layer_of(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[0] == "tinydsm" and parts[1] in RANK else None


def rank_of(module: str) -> int:
    if module == "tinydsm.__main__":
        return TOP_RANK
    layer = layer_of(module)
    return -1 if layer is None else RANK[layer]


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def private_reads(source: str, known: set[str]) -> list[tuple[int, str]]:
    """``(line, "x._y")`` for each private attribute read off a name bound by an import from
    tinydsm (``import tinydsm.a.b as x``, ``from tinydsm.a import b``) or off a dotted tinydsm
    module (``tinydsm.a.b._y``)."""
    tree = ast.parse(source)
    bound: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            bound.update(a.asname for a in node.names if a.asname and a.name.startswith("tinydsm"))
        elif isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith("tinydsm")):
            bound.update(a.asname or a.name for a in node.names)
    return [(node.lineno, ast.unparse(node)) for node in ast.walk(tree)
            if isinstance(node, ast.Attribute) and _private(node.attr)
            and (isinstance(node.value, ast.Name) and node.value.id in bound or ast.unparse(node.value) in known)]


def violations(module: str, source: str, *, is_package: bool = False, known: set[str] | None = None) -> list[str]:
    """What ``source``, as module ``module``, breaks of the rules (one line each)."""
    known = set(all_modules()) if known is None else known
    out = []
    here = layer_of(module)
    for imp in imports(module, source, is_package=is_package, known=known):
        top = imp.target.split(".")[0]
        where = f"{module}:{imp.line}"
        if imp.name is not None and imp.name.startswith("_") and not imp.name.startswith("__"):
            out.append(f"{where}: imports the private name {imp.name} of {imp.target}")
        if top == "tinydsm" and any(p.startswith("_") and not p.startswith("__") for p in imp.target.split(".")[1:]):
            out.append(f"{where}: imports the private module {imp.target}")
        if here == "model" and top != "tinydsm" and top not in sys.stdlib_module_names and top != "__future__":
            out.append(f"{where}: the model imports {imp.target}, not the standard library")
        if top != "tinydsm" or imp.target == "tinydsm":
            continue
        there = layer_of(imp.target)
        if there is None:
            out.append(f"{where}: imports {imp.target}, which is in no layer")
        elif here != there and rank_of(imp.target) >= rank_of(module):
            out.append(f"{where}: {here or module} imports {imp.target} of the layer {there}, "
                       f"{'beside' if rank_of(imp.target) == rank_of(module) else 'above'} it")
    out.extend(f"{module}:{line}: reads the private attribute {what} of an imported tinydsm object"
               for line, what in private_reads(source, known))
    return out


def graph() -> dict[str, set[str]]:
    """Module -> the tinydsm modules it imports when it runs (at module level or in a function)."""
    mods = all_modules()
    known = set(mods)
    return {m: {i.target for i in imports(m, p.read_text(), is_package=p.name == "__init__.py", known=known)
                if i.target in known and i.target != m and not i.typing_only}
            for m, p in mods.items()}


def cycle(edges: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of the graph, or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        stack.append(m)
        for n in sorted(edges.get(m, ())):
            if state.get(n) == 1:
                return stack[stack.index(n):] + [n]
            if n not in state and (found := visit(n)):
                return found
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(edges):
        if m not in state and (found := visit(m)):
            return found
    return None


# -- the tree as it is --------------------------------------------------------------------------


def test_every_module_is_in_a_layer():
    stray = [m for m in all_modules() if m not in ("tinydsm", "tinydsm.__main__") and layer_of(m) is None]
    assert stray == [], f"modules outside the layers {sorted(RANK)}: {stray}"


def test_every_module_imports_only_layers_below_it_and_no_private_name():
    mods = all_modules()
    known = set(mods)
    found = [v for m, p in mods.items()
             for v in violations(m, p.read_text(), is_package=p.name == "__init__.py", known=known)]
    assert found == [], "\n".join(found)


def test_the_modules_import_each_other_without_a_cycle():
    assert cycle(graph()) is None


def test_a_typing_only_import_is_told_apart():
    source = "from typing import TYPE_CHECKING\nfrom . import b\nif TYPE_CHECKING:\n    from .c import C\n"
    found = imports("tinydsm.model.a", source, is_package=False, known={"tinydsm.model.b", "tinydsm.model.c"})
    assert [(i.target, i.typing_only) for i in found if i.target.startswith("tinydsm")] == [
        ("tinydsm.model.b", False), ("tinydsm.model.c", True)]


# -- the checker catches what it should -----------------------------------------------------------

KNOWN = {"tinydsm.model.agent", "tinydsm.model.fixed", "tinydsm.model.memory", "tinydsm.model.memory.regions",
         "tinydsm.config.robot", "tinydsm.experiments.metrics", "tinydsm.cli", "tinydsm.link.session",
         "tinydsm.hil.lockstep", "tinydsm.toolchain.native"}


@pytest.mark.parametrize("module, source, words", [
    # a model module reaching up, at module level, in a function, and under TYPE_CHECKING
    ("tinydsm.model.kg", "from tinydsm.config.robot import load_robot\n", "above"),
    ("tinydsm.model.kg", "def f():\n    from ..experiments.metrics import experience\n", "above"),
    ("tinydsm.model.kg", "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import tinydsm.cli\n",
     "above"),
    ("tinydsm.config.robot", "def f():\n    from tinydsm.experiments import metrics\n", "above"),
    # the model on a third-party package
    ("tinydsm.model.fitness", "import numpy as np\n", "not the standard library"),
    # two packages of one rank
    ("tinydsm.link.session", "from tinydsm.hil.lockstep import Hil\n", "beside"),
    # a private name of another module, absolute and relative
    ("tinydsm.plan.capacity", "from tinydsm.config.robot import _parse_im\n", "private name _parse_im"),
    ("tinydsm.model.memory.sizing", "from .regions import _helper\n", "private name _helper"),
    # a private attribute of an imported module or object, by alias, by name and by dotted path
    ("tinydsm.codegen.config", "from tinydsm.model import agent as agent_mod\nagent_mod._layout(1)\n",
     "private attribute agent_mod._layout"),
    ("tinydsm.model.image_check", "from .memory.regions import MemoryMap\nMemoryMap._stats\n",
     "private attribute MemoryMap._stats"),
    ("tinydsm.plan.report", "import tinydsm.model.agent\nx = tinydsm.model.agent._plan\n",
     "private attribute tinydsm.model.agent._plan"),
    # a module in no layer
    ("tinydsm.sim.world", "import tinydsm.emulator\n", "in no layer"),
])
def test_a_planted_import_is_reported(module, source, words):
    found = violations(module, source, known=KNOWN)
    assert len(found) == 1 and words in found[0], found


@pytest.mark.parametrize("module, source", [
    ("tinydsm.model.agent", "from . import fixed\nfrom .memory import regions\nimport dataclasses\n"),
    ("tinydsm.cli", "from tinydsm.model.agent import Agent\nfrom tinydsm import __version__\nimport numpy\n"),
    ("tinydsm.hil.lockstep", "from tinydsm.toolchain.native import NativeAgent\n"),
])
def test_an_import_downwards_is_not_reported(module, source):
    assert violations(module, source, known=KNOWN) == []


def test_a_planted_cycle_is_found():
    assert cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == ["a", "b", "c", "a"]
    assert cycle({"a": {"b"}, "b": set(), "c": {"a", "b"}}) is None


def test_docs_architecture_md_names_every_module_of_every_layer():
    """The layer table's "what it holds" names each module and subpackage of its packages, so a
    newcomer finds every file there (cli/ names its commands/ folder, one module per subcommand)."""
    rows = [ln.split("|")[1:3] for ln in (ROOT / "docs" / "architecture.md").read_text().splitlines()
            if ln.startswith("| `tinydsm/")]
    unnamed = []
    for packages, holds in rows:
        named = {n.removesuffix(".py") for n in re.findall(r"`([\w.]+)/?`", holds)}
        for pkg in re.findall(r"`tinydsm/(\w+)/`", packages):
            if pkg == "cli":
                continue
            for path in (PACKAGE / pkg).iterdir():
                name = path.stem if path.suffix == ".py" else path.name
                if path.name.startswith("__") or not (path.suffix == ".py" or (path / "__init__.py").exists()):
                    continue
                if name not in named:
                    unnamed.append(f"{pkg}/{path.name}")
    assert len(rows) == len(LAYERS) and unnamed == []
