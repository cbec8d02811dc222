"""What the docs name exists as they name it: every repository path in README.md, docs/*.md and
the code's docstrings and comments is a file or folder of the tree, and every `tinydsm` command
line the docs write out in a shell block parses as the command line would parse it."""

from __future__ import annotations

import argparse
import ast
import contextlib
import io
import re
import shlex
import tokenize
from pathlib import Path

import pytest

from tinydsm.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
#: A path the text names: one of the tree's top folders and what follows it, up to a character
#: no path here holds. A placeholder (`<name>`, `{k}`, `*`, a lone capital: `recheck-R`) makes
#: it a pattern, not a path.
PATH = re.compile(r"(?<![\w./-])((?:tinydsm|csrc|tests|bench|docs|examples|scripts)/[\w./<>{}*-]*[\w/*])")
#: The folders whose sources' docstrings and comments are checked.
SOURCES = ("tinydsm", "bench", "tests", "scripts")


def _named_paths(text: str) -> list[str]:
    return [p for p in PATH.findall(text) if not set(p) & set("<>{}*") and not re.search(r"(?<![^/-])[A-Z]$", p)]


def _prose(source: str) -> str:
    """A Python file's docstrings and comments: where it names paths for a reader (its string
    literals are data: a test's fixture folder is not a path of the tree)."""
    parts = [t.string for t in tokenize.generate_tokens(io.StringIO(source).readline) if t.type == tokenize.COMMENT]
    for node in ast.walk(ast.parse(source)):  # a string statement: a docstring (an attribute's too)
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant) and isinstance(node.value.value, str):
            parts.append(node.value.value)
    return "\n".join(parts)


def test_every_path_the_docs_name_exists():
    missing = [f"{doc.relative_to(ROOT)}: {p}" for doc in DOCS for p in _named_paths(doc.read_text())
               if not (ROOT / p).exists()]
    assert missing == []


def test_every_path_a_docstring_or_comment_names_exists():
    files = [p for top in SOURCES for p in (ROOT / top).rglob("*.py") if "__pycache__" not in p.parts]
    missing = [f"{f.relative_to(ROOT)}: {p}" for f in files for p in _named_paths(_prose(f.read_text()))
               if not (ROOT / p).exists()]
    assert missing == []


def _command_texts(text: str, blocks: str = r"\w*") -> list[str]:
    """The command lines of a document: each line of its code blocks of the kind ``blocks``
    (continuations joined, comments dropped) and each inline code span, its line breaks as spaces."""
    out = []
    for block in re.findall(r"```" + blocks + r"\n(.*?)```", text, re.S):
        for line in block.replace("\\\n", " ").splitlines():
            out.append(re.split(r"\s#\s", line, maxsplit=1)[0].strip())
    out += [" ".join(span.split()) for span in re.findall(r"`([^`]+)`", re.sub(r"```.*?```", "", text, flags=re.S))]
    return out


def _tinydsm_commands() -> list[tuple[str, list[str]]]:
    """Every concrete `tinydsm` command line of the docs: one with an option, no usage syntax
    (`[...]`, `|`, `<...>`, `...`: the help's, which argparse writes itself), no placeholder
    (`N`, `F`), and not ending on an option (`tinydsm run --resume` names the option)."""
    out = []
    for doc in DOCS:
        for line in _command_texts(doc.read_text(), blocks="sh"):  # not a diagram's labels
            words = line.split()
            while words and re.fullmatch(r"[A-Z_]+=\S*", words[0]):
                words.pop(0)  # VAR=value before the command
            if (len(words) < 3 or words[0].split("/")[-1] != "tinydsm" or re.search(r"[\[|<]|\.\.\.", line)
                    or not any(w.startswith("-") for w in words) or words[-1].startswith("-")
                    or any(re.fullmatch(r"[A-Z]+", w) for w in words)):
                continue
            out.append((doc.name, shlex.split(" ".join(words))[1:]))
    return out


def test_the_docs_write_out_command_lines():
    assert len(_tinydsm_commands()) >= 30


@pytest.mark.parametrize("doc, argv", _tinydsm_commands(), ids=lambda v: " ".join(v) if isinstance(v, list) else v)
def test_every_command_line_in_the_docs_parses(doc, argv):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            build_parser([argv[0]]).parse_args(argv)
        except SystemExit as e:
            assert e.code == 0, f"{doc}: tinydsm {' '.join(argv)}: {err.getvalue().strip()}"


def _options() -> dict[str, set[str]]:
    """Each subcommand's option strings (`link calibrate` apart from `link`)."""
    def sub(parser):
        return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices
    commands = sub(build_parser())
    out = {name: set(p._option_string_actions) for name, p in commands.items()}
    out["link calibrate"] = set(sub(commands["link"])["calibrate"]._option_string_actions)
    return out


def test_every_option_the_docs_give_a_command_is_one_of_its_options():
    """Usage lines included: an option renamed or gone is stale wherever the docs name it."""
    options, stale = _options(), []
    for doc in DOCS:
        for text in _command_texts(doc.read_text()):
            for m in re.finditer(r"\btinydsm (link calibrate|\w+)\b((?:(?!tinydsm ).)*)", text):
                if m.group(1) in options:
                    stale += [f"{doc.name}: tinydsm {m.group(1)} {o}"
                              for o in re.findall(r"(?<![\w-])(--?[a-z][\w-]*)", m.group(2)) if o not in options[m.group(1)]]
    assert stale == []


def test_the_commands_the_readme_says_need_no_argument_parse_with_none():
    """README.md: every command's --config defaults to the built-in robot; the commands it says
    need no argument parse with none, and those it says need some refuse to."""
    text = " ".join((ROOT / "README.md").read_text().split())
    m = re.search(r"and ((?:`\w+`,? )+)and `(\w+)` need no argument at all \(([^)]*)\)", text)
    assert m, "README.md no longer says which commands need no argument"
    free = re.findall(r"`(\w+)`", m.group(1)) + [m.group(2)]
    needy = re.findall(r"`(\w+)` (?:needs|its|a|what)", m.group(3))
    options = _options()
    assert set(free) | set(needy) == set(options) - {"link calibrate"}
    for name in options:
        assert "--config" in options[name] or name == "link calibrate", name
    for name in free:
        args = build_parser([name]).parse_args([name])
        assert args.config is None, name  # None: the built-in millirobot
    for name in ("generate", "scale"):
        with contextlib.redirect_stderr(io.StringIO()), pytest.raises(SystemExit):
            build_parser([name]).parse_args([name])


def test_docs_hil_md_s_module_table_names_files_that_are_there():
    """docs/hil.md's table of the loop's modules: each under tinydsm/hil/, or at the path it gives."""
    section = (ROOT / "docs" / "hil.md").read_text().split("## How the loop runs", 1)[1].split("\n## ", 1)[0]
    names = [n for ln in section.splitlines() if ln.startswith("| `") for n in re.findall(r"`([\w/]+\.\w+)`", ln.split("|")[1])]
    assert len(names) >= 6
    missing = [n for n in names if not (ROOT / "tinydsm" / ("hil/" + n if "/" not in n else n)).is_file()]
    assert missing == []


def test_every_test_the_docs_name_is_defined():
    defined = {m for f in (ROOT / "tests").rglob("*.py") for m in re.findall(r"^def (test_\w+)", f.read_text(), re.M)}
    named = {t for doc in DOCS for t in re.findall(r"`(test_\w+)`", doc.read_text())}
    assert named and named - defined == set()


def test_the_readme_lists_every_document():
    listed = re.findall(r"^- `(docs/[\w-]+\.md)`:", (ROOT / "README.md").read_text().split("## Documentation", 1)[1], re.M)
    assert sorted(listed) == sorted(f"docs/{p.name}" for p in (ROOT / "docs").glob("*.md"))


def test_the_readme_names_every_example():
    text = " ".join((ROOT / "README.md").read_text().split())
    named = set(re.findall(r"`([\w-]+\.toml)`", text.split("`examples/` has", 1)[1].split("A bad config", 1)[0]))
    assert named == {p.name for p in (ROOT / "examples").glob("*.toml")}


def _example_commands() -> list[tuple[str, list[str]]]:
    """The `tinydsm` command lines an example's opening comments give (what to run it with)."""
    out = []
    for f in sorted((ROOT / "examples").glob("*.toml")):
        for line in f.read_text().splitlines():
            m = re.match(r"#\s+(tinydsm .*?)(?:\s+->.*)?$", line)
            if m:
                out.append((f.name, shlex.split(m.group(1))[1:]))
    return out


@pytest.mark.parametrize("example, argv", _example_commands(), ids=lambda v: " ".join(v) if isinstance(v, list) else v)
def test_every_command_an_example_gives_parses_and_names_an_existing_file(example, argv):
    with contextlib.redirect_stderr(io.StringIO()) as err, contextlib.redirect_stdout(io.StringIO()):
        try:
            args = build_parser([argv[0]]).parse_args(argv)
        except SystemExit as e:
            assert e.code == 0, f"{example}: tinydsm {' '.join(argv)}: {err.getvalue().strip()}"
    for key in ("config", "experiment"):
        path = getattr(args, key, None)
        assert path is None or (ROOT / path).is_file(), f"{example}: --{key} {path}"


def test_every_path_the_compiled_drive_s_comments_name_exists():
    """The world's C sources (tinydsm/sim/drive.c, drive.h) point a reader at the Python they
    mirror: every `folder/file.py|.c|.h` their comments name is a file of the tree."""
    named = re.compile(r"(?<![\w./-])((?:[\w-]+/)+[\w-]+\.(?:py|c|h))\b")
    files = sorted((ROOT / "tinydsm" / "sim").glob("*.[ch]"))
    assert files
    missing = [f"{f.relative_to(ROOT)}: {p}" for f in files for p in named.findall(f.read_text())
               if not (ROOT / p).exists()]
    assert missing == []
