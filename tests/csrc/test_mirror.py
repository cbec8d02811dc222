"""csrc/src/ mirrors tinydsm/model/ file for file, by this checked list: each model module
``tinydsm/model/<p>.py`` has ``csrc/src/<p>.cpp`` and/or ``<p>.hpp``, both ways, and every
file that has no twin is named below with the reason. A newcomer finds the mirror of a model
file from its path alone (docs/architecture.md)."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

from tinydsm.toolchain.native_build import CSRC

ROOT = Path(__file__).resolve().parents[2]
MODEL = ROOT / "tinydsm" / "model"
SRC = CSRC / "src"

#: Model modules and their C++ twins, by the path under model/ and src/ without the suffix.
MIRROR = (
    "agent", "assessment", "bitset", "fitness", "fixed", "image_check", "kg", "motivation", "params", "persist", "program", "reasoner",
    "rng", "sas", "skills",
    "learners/annealing", "learners/proposal", "learners/qlearning", "learners/random",
    "memory/arena", "memory/buddy", "memory/regions",
)
#: Model modules with no C++ file, and why.
PYTHON_ONLY = {
    "__init__": "the package's docstring: what the specification may import",
    "expr": "the fitness language's expressions and their load-time bounds; the runtime runs their postfix tables (program.hpp)",
    "sas_types": "sensor and actuator types as data; they reach the runtime as the generated skill tables",
    "templates": "the paper's five skill kinds written in the language; generated as tables like any skill",
    "errors": "the exceptions the model raises; the runtime returns codes instead (csrc/src/result.hpp)",
    "layout": "the records' layouts; the C++ structs are generated from it (codegen: dsm_layouts.hpp)",
    "learners/__init__": "the learner registry; its C++ twin is learners/learners.hpp (a package's __init__ names no file)",
    "memory/__init__": "the package's re-exports of the allocators and their results",
    "memory/result": "AllocError and Invariant; C++ holds every code space in one file (csrc/src/result.hpp)",
    "memory/requests": "the plan's requests (Module, Request, MemoryConfig): planned on the host, generated as tables",
    "memory/sizing": "the plan sized before it is placed; the firmware gets the sizes as generated constants",
}
#: C++ files with no model module, and why.
CPP_ONLY = {
    "abi": "the runtime ABI number, the twin of tinydsm/codegen/abi.py (a test checks they agree)",
    "compiler": "the two compiler behaviours the runtime relies on, static_asserted; Python's integers need neither",
    "learners/learners": "the LEARNERS dispatch table, the twin of model/learners/__init__.py's registry",
    "image": "typed little-endian access to the caller's image bytes; Python reads them with struct",
    "result": "every code space of the runtime (the model's memory/result.py, errors.py and the agent's codes)",
}


def _stems(root: Path, suffixes: tuple[str, ...]) -> set[str]:
    return {p.relative_to(root).with_suffix("").as_posix() for p in root.rglob("*")
            if p.suffix in suffixes and "__pycache__" not in p.parts}


def test_the_lists_do_not_overlap():
    assert not set(MIRROR) & set(PYTHON_ONLY) and not set(MIRROR) & set(CPP_ONLY)
    assert len(set(MIRROR)) == len(MIRROR)


def test_every_csrc_src_file_is_listed_and_every_listed_one_exists():
    cpp = _stems(SRC, (".cpp", ".hpp"))
    assert cpp - set(MIRROR) - set(CPP_ONLY) == set(), "add the file to MIRROR, or to CPP_ONLY with a reason"
    assert (set(MIRROR) | set(CPP_ONLY)) - cpp == set(), "a listed C++ file is gone: update the list"
    assert not [p for p in SRC.rglob("*") if p.is_file() and p.suffix not in (".cpp", ".hpp")]


def test_every_model_module_is_listed_and_every_listed_one_exists():
    if not MODEL.is_dir():
        pytest.skip("tinydsm/model/ not laid out yet")
    py = _stems(MODEL, (".py",))
    assert py - set(MIRROR) - set(PYTHON_ONLY) == set(), "add the module to MIRROR, or to PYTHON_ONLY with a reason"
    assert (set(MIRROR) | set(PYTHON_ONLY)) - py == set(), "a listed model module is gone: update the list"


def test_every_exception_gives_its_reason():
    assert all(len(reason.split()) >= 4 for reason in (*PYTHON_ONLY.values(), *CPP_ONLY.values()))


def test_docs_architecture_md_names_every_file_without_a_twin():
    """docs/architecture.md's mirror paragraph names every exception of the list above (a
    package's ``__init__`` aside), so its list of the files without a partner is whole."""
    text = " ".join((ROOT / "docs" / "architecture.md").read_text().split())
    para = text.split("Files with no partner", 1)[1].split("checked mirror list", 1)[0]
    named = set(re.findall(r"`([\w/]+)\.(?:py|hpp)`", para))
    files = {f for f in (*PYTHON_ONLY, *CPP_ONLY) if not f.endswith("__init__")}
    assert files - named == set() and named - files <= {"dsm_layouts"}  # the generated twin of layout.py


def test_every_python_path_a_csrc_comment_names_exists():
    """A C++ file says which model module it mirrors (``tinydsm/model/kg.py``); every such
    path in csrc/ and in the firmware's own sources (tinydsm/codegen/firmware/) names a file
    or folder of the tree, so a newcomer reading side by side finds the twin where the
    comment says."""
    named = {(p.relative_to(ROOT).as_posix(), m)
             for folder in (CSRC, ROOT / "tinydsm" / "codegen" / "firmware")
             for p in folder.rglob("*") if p.suffix in (".cpp", ".hpp", ".h")
             for m in re.findall(r"\btinydsm/[\w/]+(?:\.py|/)", p.read_text())}
    assert named and {(f, m) for f, m in named if not (ROOT / m).exists()} == set()


def test_every_model_name_a_csrc_comment_names_exists():
    """A C++ declaration names the model's twin by its dotted path
    (``tinydsm.model.agent.NO_RECORD``, ``tinydsm.model.persist.BOOT_*``); each one imports."""
    named = {(p.relative_to(CSRC).as_posix(), m)
             for p in CSRC.rglob("*") if p.suffix in (".cpp", ".hpp", ".h")
             for m in re.findall(r"\btinydsm(?:\.\w+)+", p.read_text()) if m != "tinydsm.h"}

    def resolves(dotted: str) -> bool:
        parts = dotted.split(".")
        for i in range(len(parts), 0, -1):
            try:
                obj = importlib.import_module(".".join(parts[:i]))
            except ImportError:
                continue
            for j, name in enumerate(parts[i:], i):
                if name.endswith("_") and j == len(parts) - 1:  # a prefix: BOOT_*
                    return any(a.startswith(name) for a in dir(obj))
                if not hasattr(obj, name):
                    return False
                obj = getattr(obj, name)
            return True
        return False

    assert named and {(f, m) for f, m in named if not resolves(m)} == set()


def test_every_cpp_file_docs_architecture_md_names_exists():
    """docs/architecture.md names the runtime's files by their path under csrc/src/ (as they
    include each other: ``memory/regions.hpp``) or from the checkout's root; the generated
    files (``dsm_*``) aside, each one is there."""
    text = (ROOT / "docs" / "architecture.md").read_text()
    named = {m for m in re.findall(r"`\"?([\w/.]+\.(?:hpp|cpp|h))\"?`", text) if not m.startswith("dsm_")}
    missing = {m for m in named if not (ROOT / m if m.startswith("csrc/") else SRC / m).is_file()}
    assert named and missing == set()


def test_docs_architecture_md_names_every_file_that_implements_the_c_api():
    """Each function of csrc/include/tinydsm.h is defined in csrc/api/ or in a file that
    docs/architecture.md names beside it (the snapshot store's section: csrc/src/persist.cpp)."""
    api = set(re.findall(r"^\w[\w\s*]*?\b(dsm_\w+)\(", (CSRC / "include" / "tinydsm.h").read_text(), re.M))
    where = {}
    for p in CSRC.rglob("*.cpp"):
        for name in re.findall(r"^\w[\w\s*\"]*?\b(dsm_\w+)\([^;]*?\)\s*\{", p.read_text(), re.M | re.S):
            where[name] = p.relative_to(ROOT).as_posix()
    assert api - set(where) == set(), "a C API function has no definition"
    outside = {where[n] for n in api if not where[n].startswith("csrc/api/")}
    text = " ".join((ROOT / "docs" / "architecture.md").read_text().split())
    assert {f for f in outside if f"`{f}`" not in text} == set()


def _python_functions(path: Path) -> list[str]:
    """The functions and methods a model module defines, in order, without their leading and
    trailing underscores (``_create`` and ``__init__`` read as C++'s ``create`` and ``init``).
    A ``Protocol``'s methods are declarations (C++ has them as a struct of callbacks): skipped."""
    import ast

    out: list[str] = []

    def walk(body: list[ast.stmt]) -> None:
        for node in body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                out.append(node.name.strip("_"))
            elif isinstance(node, ast.ClassDef) and not any(
                    getattr(b, "id", getattr(b, "attr", None)) == "Protocol" for b in node.bases):
                walk(node.body)

    walk(ast.parse(path.read_text()).body)
    return out


#: Comments, string and character literals, and preprocessor lines: blanked before C++ is scanned.
_CPP_NOISE = re.compile(r"""//[^\n]*|/\*.*?\*/|"(?:\\.|[^"\\\n])*"|'(?:\\.|[^'\\\n])*'|^[ \t]*#[^\n]*""", re.S | re.M)


def _cpp_functions(path: Path) -> list[str]:
    """The functions a C++ file defines at namespace scope, in order: free functions and
    out-of-line members (``Agent::create`` reads as ``create``). A class body's inline
    accessors are its declaration, not its definitions, and are not counted. Each ``{`` is
    classified by the text since the last ``{``, ``}`` or ``;``: a namespace or ``extern "C"``
    (entered), a class (entered), a function (its name kept, its body skipped) or anything
    else (an initializer, an enum: skipped)."""
    text = _CPP_NOISE.sub(" ", path.read_text())
    out: list[str] = []
    scopes: list[str] = []  # "ns" or "class", outermost first
    skip, start = 0, 0
    for m in re.finditer(r"[{};]", text):
        brace, head, start = m.group(), text[start:m.start()].strip(), m.end()
        if skip:
            skip += {"{": 1, "}": -1}.get(brace, 0)
            continue
        if brace == "}":
            if scopes:
                scopes.pop()
            continue
        if brace == ";":
            continue
        head = re.sub(r"^template\s*<[^{}]*?>\s*", "", head)
        if re.match(r"namespace\b|extern\s*$", head):
            scopes.append("ns")
        elif re.match(r"(?:\w+\s+)*(?:class|struct|union)\b", head) and "(" not in head:
            scopes.append("class")
        else:
            paren = head.find("(")
            name = re.search(r"(~?\w+)\s*$", head[:paren]) if paren > 0 else None
            if name and "=" not in head[:paren] and not head.startswith("enum") and "class" not in scopes:
                out.append(name.group(1))
            skip = 1
    return out


@pytest.mark.parametrize("stem", MIRROR)
def test_each_pair_defines_the_functions_it_shares_in_the_same_order(stem):
    """A model module and its C++ twin read side by side: the functions and methods both define
    by name (``_create`` and ``Agent::create``, ``crc32`` and ``crc32``) come in the same order
    in the .py as in each of its .hpp and .cpp. A name either side defines twice is ambiguous
    and not compared."""
    py = _python_functions(MODEL / f"{stem}.py")
    for cpp_file in (SRC / f"{stem}{suffix}" for suffix in (".hpp", ".cpp")):
        if not cpp_file.is_file():
            continue
        cpp = _cpp_functions(cpp_file)
        shared = {n for n in set(py) & set(cpp) if py.count(n) == 1 and cpp.count(n) == 1}
        assert [n for n in py if n in shared] == [n for n in cpp if n in shared], cpp_file.name


def test_the_order_test_reads_both_languages():
    """The scanners behind the order test find what a reader finds: the agent's step methods
    and its file-local helper on both sides, the snapshot store's twins, an allocator's members."""
    agent_py, agent_cpp = _python_functions(MODEL / "agent.py"), _cpp_functions(SRC / "agent.cpp")
    assert len(set(agent_py) & set(agent_cpp)) > 20 and "sat_inc" in agent_cpp
    assert "pose_valid" in agent_py and "pose_valid" not in agent_cpp  # an inline accessor of the class
    assert "read_scalar" not in agent_py  # WorldIO is a Protocol; Agent has no read_scalar of its own
    store = [n for n in _cpp_functions(SRC / "persist.cpp") if n in ("boot", "blank", "target", "save")]
    assert store == ["boot", "blank", "target", "save"]
    assert {"alloc", "free", "check_invariants"} <= set(_cpp_functions(SRC / "memory" / "buddy.cpp"))
