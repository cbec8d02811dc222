"""``tinydsm generate`` and the files of ``-o DIR``: it writes, replaces and removes only the
files it wrote (its manifest), never one it did not, keeps a user's version as FILE.orig
under --force, and writes nothing when it refuses, fails or is interrupted."""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from importlib import resources
from pathlib import Path

import pytest

from tinydsm.codegen.pico import render_project
from tinydsm.codegen.render import GENERATOR
from tinydsm.cli import main
from tinydsm.cli.commands import generate as gen
from tinydsm.cli.commands.generate import MANIFEST, manifest_text, read_manifest, write_project
from tinydsm.config.robot import load_robot

BUILTIN = resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text()
ROOT = Path(__file__).resolve().parents[2]


def tree(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (hidden ones and .git included) by path, with its bytes;
    a symbolic link as ``-> target``."""
    out = {}
    for p in sorted(folder.rglob("*")):
        rel = p.relative_to(folder).as_posix()
        if p.is_symlink():
            out[rel] = f"-> {os.readlink(p)}".encode()
        elif p.is_file():
            out[rel] = p.read_bytes()
    return out


def generate(out: Path, *argv: str) -> int:
    return main(["generate", "-o", str(out), *argv])


def edited_config(tmp_path: Path) -> str:
    """The millirobot with N_init 40: two files of the project change."""
    path = tmp_path / "edited.toml"
    path.write_text(BUILTIN.replace("N_init = 50.0", "N_init = 40.0", 1))
    return str(path)


def project() -> dict[str, bytes]:
    """The built-in robot's project, its manifest included, as generate writes it."""
    robot = load_robot()
    files = render_project(robot)
    files[MANIFEST] = manifest_text(files, GENERATOR, robot.name).encode()
    return files


def refused(capsys, *words: str) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for w in words:
        assert w in err, err
    return err


@pytest.fixture
def out(tmp_path) -> Path:
    return tmp_path / "fw"


# -- the user's files are kept -------------------------------------------------------------------

def test_a_build_folder_notes_and_extra_sources_survive_regeneration(tmp_path, out, capsys):
    assert generate(out) == 0
    (out / "build" / "CMakeFiles").mkdir(parents=True)
    (out / "build" / "CMakeFiles" / "x.o").write_bytes(b"\x7fELF")
    (out / "build" / "CMakeCache.txt").write_text("cache\n")
    (out / "NOTES.md").write_text("n\n")
    (out / "src" / "extra.cpp").write_text("c\n")
    mine = {p: d for p, d in tree(out).items() if p.startswith("build/") or p in ("NOTES.md", "src/extra.cpp")}
    assert generate(out) == 0  # the same project
    assert generate(out, "--config", edited_config(tmp_path)) == 0  # a changed one
    after = tree(out)
    assert {p: after[p] for p in mine} == mine
    assert after["generated/dsm_config.cpp"] == render_project(load_robot(edited_config(tmp_path)))[
        "generated/dsm_config.cpp"]
    assert set(read_manifest(out)) == set(render_project(load_robot()))  # the user's files are not listed


def test_forcing_into_a_foreign_folder_keeps_its_files_and_leaves_them_the_users(out, capsys):
    out.mkdir()
    (out / "keep.txt").write_text("mine\n")
    assert generate(out) == 2
    refused(capsys, "is not a tinydsm generate output", "--force")
    assert tree(out) == {"keep.txt": b"mine\n"}
    assert generate(out, "--force") == 0
    assert set(read_manifest(out)) == set(render_project(load_robot()))  # keep.txt is not generate's
    assert generate(out) == 0  # a plain generate afterwards: keep.txt is still the user's
    assert tree(out)["keep.txt"] == b"mine\n"


def test_only_the_files_that_change_are_rewritten(tmp_path, out, capsys):
    assert generate(out) == 0
    for p in tree(out):
        os.utime(out / p, ns=(1, 1))  # an old stamp: a rewrite changes it
    capsys.readouterr()
    assert generate(out, "--config", edited_config(tmp_path)) == 0
    printed = capsys.readouterr().out
    assert f"(3 written, {len(project()) - 3} unchanged)" in printed
    # docs/generate.md quotes this line, for an -o of fw
    quoted = printed.strip().replace(f" in {out} (", " in fw (")
    assert f"\n{quoted}\n" in (ROOT / "docs" / "generate.md").read_text()
    # the two tables and the manifest; the rest keep their stamps, so a build need not redo them
    assert {p for p in tree(out) if (out / p).stat().st_mtime_ns != 1} == {
        "generated/dsm_config.cpp", "generated/dsm_config.hpp", MANIFEST}


def test_the_docs_summary_line_is_what_generate_prints(tmp_path, monkeypatch, capsys):
    quoted = re.search(r"^tinydsm generate: \d+ files .*$", (ROOT / "docs" / "generate.md").read_text(), re.M)
    monkeypatch.chdir(tmp_path)
    assert generate(Path("fw")) == 0
    capsys.readouterr()
    assert generate(Path("fw"), "--config", edited_config(tmp_path)) == 0
    assert capsys.readouterr().out.splitlines() == [quoted.group(0)]


# -- a file the user changed: refused, or kept as FILE.orig -------------------------------------

def test_an_edited_file_is_refused_and_kept_as_orig_with_force(tmp_path, out, capsys):
    assert generate(out) == 0
    (out / "src" / "main.cpp").write_text("// mine\n")
    before = tree(out)
    assert generate(out) == 2
    refused(capsys, "src/main.cpp was changed since it was generated", "--force keeps it as src/main.cpp.orig")
    assert tree(out) == before and sorted(p.name for p in tmp_path.iterdir()) == ["fw"]  # nothing written
    assert generate(out, "--force") == 0
    assert "kept your src/main.cpp as src/main.cpp.orig" in capsys.readouterr().out
    after = tree(out)
    assert after["src/main.cpp.orig"] == b"// mine\n" and after["src/main.cpp"] == project()["src/main.cpp"]
    (out / "src" / "main.cpp").write_text("// mine again\n")  # a second edit: .orig is taken
    assert generate(out, "--force") == 0
    after = tree(out)
    assert after["src/main.cpp.orig"] == b"// mine\n" and after["src/main.cpp.orig.1"] == b"// mine again\n"
    assert generate(out) == 0  # the .orig files are the user's now: kept
    assert tree(out) == after


def test_a_file_generate_did_not_write_is_never_overwritten(out, capsys):
    assert generate(out) == 0
    manifest = read_manifest(out)
    del manifest["src/uart_frame.cpp"]  # an earlier output without this file: the user's own
    (out / MANIFEST).write_text("\n".join(["tinydsm-generated 1", "generator g", "robot r"]
                                          + [f"{d}  {p}" for p, d in manifest.items()]) + "\n")
    (out / "src" / "uart_frame.cpp").write_text("// my parser\n")
    assert generate(out) == 2
    refused(capsys, "src/uart_frame.cpp exists and was not written by tinydsm generate")
    assert generate(out, "--force") == 0
    assert (out / "src" / "uart_frame.cpp.orig").read_text() == "// my parser\n"


def test_a_deleted_file_is_written_again(out):
    assert generate(out) == 0
    (out / "README.md").unlink()
    shutil.rmtree(out / "runtime")
    assert generate(out) == 0
    assert tree(out) == project()


def test_an_identical_foreign_file_is_taken_over_without_orig(out):
    out.mkdir()
    (out / "README.md").write_bytes(project()["README.md"])
    assert generate(out, "--force") == 0
    assert tree(out) == project()


# -- an earlier output's file the new project lacks ----------------------------------------------

@pytest.fixture
def older(out) -> dict[str, bytes]:
    """An earlier output whose project had src/gone.cpp and src/old/a.cpp, which the current
    one lacks."""
    files = project()
    del files[MANIFEST]
    files |= {"src/gone.cpp": b"int gone;\n", "src/old/a.cpp": b"int a;\n"}
    files[MANIFEST] = manifest_text(files, GENERATOR, "millirobot").encode()
    write_project(files, out)
    return files


def test_a_stale_unchanged_file_is_removed(out, older, capsys):
    (out / "NOTES.md").write_text("n\n")
    assert generate(out) == 0
    assert "2 of the earlier output removed" in capsys.readouterr().out
    assert tree(out) == {**project(), "NOTES.md": b"n\n"}  # src/old/, left empty, is gone too


def test_a_stale_file_in_a_folder_the_user_uses_leaves_the_folder(out, older):
    (out / "src" / "old" / "mine.cpp").write_text("m\n")
    assert generate(out) == 0
    assert tree(out) == {**project(), "src/old/mine.cpp": b"m\n"}


def test_a_stale_changed_file_is_refused_and_kept_as_orig_with_force(tmp_path, out, older, capsys):
    (out / "src" / "gone.cpp").write_text("int mine;\n")
    before = tree(out)
    assert generate(out) == 2
    refused(capsys, "src/gone.cpp was changed since it was generated, and the new project has no such file")
    assert tree(out) == before and sorted(p.name for p in tmp_path.iterdir()) == ["fw"]
    assert generate(out, "--force") == 0
    assert tree(out) == {**project(), "src/gone.cpp.orig": b"int mine;\n"}


# -- a git repository ---------------------------------------------------------------------------

def _git(repo: Path, *argv: str) -> str:
    env = {**os.environ, "GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@e", "GIT_COMMITTER_NAME": "t",
           "GIT_COMMITTER_EMAIL": "t@e", "GIT_CONFIG_GLOBAL": os.devnull, "GIT_CONFIG_NOSYSTEM": "1"}
    return subprocess.run(["git", "-C", str(repo), *argv], check=True, capture_output=True, text=True,
                          env=env).stdout


@pytest.mark.skipif(shutil.which("git") is None, reason="no git")
def test_a_git_clone_survives_force_then_plain_generate(tmp_path, capsys):
    origin = tmp_path / "origin"
    origin.mkdir()
    _git(origin, "init", "-q", "-b", "main")
    for i, (path, text) in enumerate([("README.md", "# my robot\n"), ("src/main.cpp", "int main() {}\n"),
                                      ("CMakeLists.txt", "project(mine)\n"), ("docs/notes.md", "notes\n")]):
        (origin / path).parent.mkdir(parents=True, exist_ok=True)
        (origin / path).write_text(text)
        _git(origin, "add", path)
        _git(origin, "commit", "-q", "-m", f"commit {i}")
    clone = tmp_path / "clone"
    _git(tmp_path, "clone", "-q", str(origin), str(clone))
    (clone / "build").mkdir()
    (clone / "build" / "a.o").write_bytes(b"\x00\x01")  # untracked, as a build leaves it
    before = tree(clone)
    assert any(p.startswith(".git/objects/") for p in before)
    assert generate(clone) == 2  # foreign: refused
    assert tree(clone) == before
    assert generate(clone, "--force") == 0
    assert generate(clone) == 0
    assert generate(clone, "--config", edited_config(tmp_path)) == 0
    after = tree(clone)
    ours = set(project())
    for path, data in before.items():  # every file that was there, .git's included, byte for byte
        assert after[path if path not in ours else f"{path}.orig"] == data, path
    assert {p for p in after if p.startswith(".git/")} == {p for p in before if p.startswith(".git/")}
    _git(clone, "fsck", "--strict")
    assert len(_git(clone, "log", "--oneline").splitlines()) == 4
    status = _git(clone, "status", "--porcelain")
    assert " M README.md" in status and " M src/main.cpp" in status and " M docs/notes.md" not in status


# -- what generate never writes through ----------------------------------------------------------

def test_a_folder_where_the_project_has_a_file_is_refused_even_forced(tmp_path, out, capsys):
    assert generate(out) == 0
    (out / "README.md").unlink()
    (out / "README.md").mkdir()
    (out / "README.md" / "mine.txt").write_text("m\n")
    before = tree(out)
    for argv in ((), ("--force",)):
        assert generate(out, *argv) == 2
        refused(capsys, "README.md is a folder where the project has a file")
        assert tree(out) == before


def test_a_linked_subfolder_is_refused_and_its_target_untouched(tmp_path, out, capsys):
    assert generate(out) == 0
    elsewhere = tmp_path / "elsewhere"
    shutil.move(out / "runtime", elsewhere)
    (out / "runtime").symlink_to(elsewhere)
    (elsewhere / "src" / "agent.cpp").write_text("// mine\n")
    before = tree(elsewhere)
    for argv in ((), ("--force",)):
        assert generate(out, *argv) == 2
        refused(capsys, "runtime is a symbolic link", "writes only inside the folder")
        assert tree(elsewhere) == before and (out / "runtime").is_symlink()


def test_a_link_where_the_project_has_a_file_is_the_users_and_never_written_through(tmp_path, out, capsys):
    assert generate(out) == 0
    target = tmp_path / "my-readme.md"
    target.write_text("mine\n")
    (out / "README.md").unlink()
    (out / "README.md").symlink_to(target)
    assert generate(out) == 2
    refused(capsys, "README.md was changed since it was generated")
    assert generate(out, "--force") == 0
    assert target.read_text() == "mine\n" and os.readlink(out / "README.md.orig") == str(target)
    assert (out / "README.md").read_bytes() == project()["README.md"] and not (out / "README.md").is_symlink()


def test_a_manifest_naming_files_outside_the_folder_is_no_manifest(tmp_path, out, capsys):
    victim = tmp_path / "victim.txt"
    victim.write_text("v\n")
    assert generate(out) == 0
    digest = hashlib.sha256(b"v\n").hexdigest()
    with open(out / MANIFEST, "a") as fh:
        fh.write(f"{digest}  ../victim.txt\n")  # what a later project without it would remove
    assert read_manifest(out) is None
    assert generate(out) == 2
    refused(capsys, "is not a tinydsm generate output")
    assert generate(out, "--force") == 0
    assert victim.read_text() == "v\n"
    assert (out / f"{MANIFEST}.orig").exists()  # the tampered manifest was the user's file


# -- -o: a symbolic link, a long name -------------------------------------------------------------

def test_o_a_link_to_an_earlier_output_updates_it_and_keeps_the_link(tmp_path, out, capsys):
    assert generate(out) == 0
    (out / "NOTES.md").write_text("n\n")
    link = tmp_path / "latest"
    link.symlink_to("fw")
    capsys.readouterr()
    assert generate(link, "--config", edited_config(tmp_path)) == 0
    assert f"in {link} (-> {out})" in capsys.readouterr().out
    assert link.is_symlink() and os.readlink(link) == "fw"
    assert (out / "NOTES.md").read_text() == "n\n"
    assert (out / "generated" / "dsm_config.cpp").read_bytes() == render_project(
        load_robot(edited_config(tmp_path)))["generated/dsm_config.cpp"]
    dangling = tmp_path / "next"
    dangling.symlink_to("made")  # a link to nothing: the folder it names is made
    assert generate(dangling) == 0
    assert dangling.is_symlink() and tree(tmp_path / "made") == project()
    loop = tmp_path / "loop"
    loop.symlink_to("loop")
    assert generate(loop) == 2
    refused(capsys, "-o = ", "Too many levels of symbolic links")


@pytest.mark.parametrize("name", ["a" * 256, "a" * 300 + "/fw"])
def test_o_with_a_name_over_255_characters_is_one_line(tmp_path, capsys, name):
    assert generate(tmp_path / name) == 2
    refused(capsys, "error: -o = ", "File name too long")
    assert list(tmp_path.iterdir()) == []


def test_o_with_a_name_of_255_characters_is_written(tmp_path):
    out = tmp_path / ("b" * 255)  # the longest name: the staging folder's must still fit
    assert generate(out) == 0
    assert tree(out) == project() and [p.name for p in tmp_path.iterdir()] == [out.name]


def test_o_a_file_is_refused(tmp_path, capsys):
    (tmp_path / "f").write_text("x\n")
    assert generate(tmp_path / "f") == 2
    refused(capsys, "exists and is not a folder")


# -- all or nothing ------------------------------------------------------------------------------

def test_an_error_halfway_through_the_install_undoes_it(tmp_path, out, older, monkeypatch, capsys):
    (out / "src" / "gone.cpp").write_text("int mine;\n")  # kept as .orig, then a stale file removed, ...
    (out / "README.md").write_text("mine\n")
    before = tree(out)
    real, calls, failed = os.replace, [], []

    def failing(src, dst):
        calls.append(dst)
        if len(calls) == 6:  # after the .orig moves and the removals, among the writes
            failed.append(Path(dst).relative_to(out).as_posix())
            raise OSError(28, "No space left on device", str(dst))
        return real(src, dst)

    monkeypatch.setattr(gen.os, "replace", failing)
    assert generate(out, "--force", "--config", edited_config(tmp_path)) == 2
    refused(capsys, f"cannot write: {failed[0]}: No space left on device")
    assert tree(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["edited.toml", "fw"]


def test_ctrl_c_while_staging_leaves_the_earlier_output(tmp_path, out, monkeypatch, capsys):
    assert generate(out) == 0
    before = tree(out)
    real, written = Path.write_bytes, []

    def interrupted(self, data):
        written.append(self)
        if len(written) == 2:  # halfway through staging the new project's three files
            raise KeyboardInterrupt
        return real(self, data)

    monkeypatch.setattr(Path, "write_bytes", interrupted)
    assert generate(out, "--config", edited_config(tmp_path)) == 130
    assert "interrupted; nothing written" in capsys.readouterr().err
    assert tree(out) == before and sorted(p.name for p in tmp_path.iterdir()) == ["edited.toml", "fw"]


# -- permissions, as an unprivileged user (root sees no permission error) ---------------------------

NOBODY = 65534


@pytest.fixture
def unprivileged():
    """A folder in /tmp owned by an unprivileged user, with an earlier output ``fw`` in it, and
    a function that runs generate as that user on the edited millirobot (two tables change)."""
    if os.geteuid() != 0 or shutil.which("setpriv") is None:
        pytest.skip("needs root and setpriv to run generate as an unprivileged user")
    base = Path(tempfile.mkdtemp(prefix="tinydsm-gen-"))  # /tmp, not root's pytest folder
    home = Path(tempfile.mkdtemp(prefix="tinydsm-home-"))  # matplotlib's cache, say
    assert generate(base / "fw") == 0
    (base / "edited.toml").write_text(BUILTIN.replace("N_init = 50.0", "N_init = 40.0", 1))
    for p in [base, home, *base.rglob("*")]:
        os.chown(p, NOBODY, NOBODY, follow_symlinks=False)
    base.chmod(0o755)

    def run() -> subprocess.CompletedProcess:
        return subprocess.run(["setpriv", f"--reuid={NOBODY}", f"--regid={NOBODY}", "--clear-groups",
                               sys.executable, "-m", "tinydsm", "generate", "-o", str(base / "fw"),
                               "--config", str(base / "edited.toml")], cwd=ROOT, capture_output=True,
                              text=True, env={**os.environ, "HOME": str(home), "MPLCONFIGDIR": str(home)})

    yield base, run
    for p in (base, base / "fw" / "generated"):
        p.chmod(0o755)
    shutil.rmtree(base)
    shutil.rmtree(home)


def test_a_folder_the_user_cannot_write_is_one_line_and_left_as_it_was(unprivileged):
    base, run = unprivileged
    (base / "fw" / "generated").chmod(0o555)  # the two changed tables cannot be replaced
    before = tree(base / "fw")
    done = run()
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert "cannot write: generated/dsm_config.cpp: Permission denied" in done.stderr
    assert tree(base / "fw") == before and sorted(p.name for p in base.iterdir()) == ["edited.toml", "fw"]


def test_an_output_in_a_folder_the_user_cannot_write_is_staged_inside_it(unprivileged):
    base, run = unprivileged
    base.chmod(0o555)  # no staging folder beside fw: it is made inside fw
    done = run()
    assert done.returncode == 0, done.stderr
    assert f"(3 written, {len(project()) - 3} unchanged)" in done.stdout
    assert "c.im.N_init = 2621440;" in (base / "fw" / "generated" / "dsm_config.cpp").read_text()
    assert set(tree(base / "fw")) == set(project())  # no staging folder left inside


#: generate of another robot into OUT, its install slowed: it pauses after each file it moves into OUT.
_SLOW_GENERATE = """
import os, sys, time
from pathlib import Path

out, flag, config = sys.argv[1], sys.argv[2], sys.argv[3]
real = os.replace
def slow(src, dst):
    real(src, dst)
    if os.path.abspath(dst).startswith(out + os.sep):
        Path(flag).touch()
        time.sleep(0.05)
os.replace = slow
from tinydsm.cli import main
sys.exit(main(["generate", "--config", config, "-o", out]))
"""


def test_two_generates_into_one_folder_at_once_take_turns(tmp_path, capsys):
    """A generate that starts while another is installing into the same folder waits for it:
    the folder holds one robot's project whole, every file as its manifest says."""
    out, flag = tmp_path / "fw", tmp_path / "moving"
    assert main(["generate", "-o", str(out)]) == 0
    led = str(Path(__file__).resolve().parent / "led-robot.toml")
    first = subprocess.Popen([sys.executable, "-c", _SLOW_GENERATE, str(out), str(flag), led],
                             stdout=subprocess.DEVNULL, cwd=Path(__file__).resolve().parents[2])
    try:
        deadline = time.monotonic() + 120
        while not flag.exists():  # the first is midway through its install
            assert first.poll() is None and time.monotonic() < deadline, "the first generate never moved a file"
            time.sleep(0.01)
        assert main(["generate", "-o", str(out)]) == 0
    finally:
        assert first.wait(timeout=120) == 0
    capsys.readouterr()
    entries = read_manifest(out)
    assert entries is not None
    for path, digest in entries.items():
        assert hashlib.sha256((out / path).read_bytes()).hexdigest() == digest, path
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fw", "moving"]
