"""--out is written whole or not at all (commands/common.py output_folder)."""

from __future__ import annotations

import importlib
from pathlib import Path

import pytest

from tinydsm.cli import main
from tinydsm.cli.commands.common import RESULTS_MANIFEST


def test_a_completed_run_moves_its_files_in_and_leaves_no_staging_folder(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "old.txt").write_text("kept")
    assert main(["run", "--minutes", "0.05", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == [RESULTS_MANIFEST, "development.png", "image.bin", "old.txt",
                                                     "summary.json", "trace.jsonl"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_failure_after_some_files_were_written_leaves_out_as_it_was(tmp_path, monkeypatch):
    def broken(*_args, **_kw):
        raise RuntimeError("the plot failed")

    monkeypatch.setattr("tinydsm.cli.commands.run.plot_development", broken)
    with pytest.raises(RuntimeError):
        main(["run", "--minutes", "0.05", "--out", str(tmp_path / "a" / "b")])
    assert list(tmp_path.iterdir()) == []  # neither the folder, its parent, nor the staged trace


def test_a_command_that_writes_nothing_creates_no_folder(tmp_path, capsys):
    # MS is not discovered within 0.05 minutes: square reports it and writes nothing
    assert main(["square", "--minutes", "0.05", "--out", str(tmp_path / "s")]) == 1
    assert "was not discovered" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_one_minute_is_said_in_the_singular(tmp_path, capsys):
    from tinydsm.cli.commands.common import minutes_text

    assert main(["square", "--minutes", "1", "--out", str(tmp_path / "s")]) == 1  # MS undiscovered by then
    assert "MS was not discovered within 1 simulated minute; nothing written" in capsys.readouterr().err
    assert [minutes_text(m) for m in (1, 0.5, 2, 1.5)] == ["1 minute", "0.5 minutes", "2 minutes", "1.5 minutes"]


def _snapshot(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}


#: Each command with short arguments, and a function it calls once its work starts.
STARTS = {
    "run": (["run", "--minutes", "0.05"], "tinydsm.cli.commands.run.progress"),
    "verify": (["verify", "--minutes", "0.05"], "tinydsm.toolchain.native.module_for"),
    "learners": (["learners", "--seeds", "1", "--minutes", "0.05"], "tinydsm.cli.commands.learners.run_all"),
    "sweep": (["sweep", "--seeds", "1", "--minutes", "0.05"], "tinydsm.cli.commands.sweep.run_all"),
    "adapt": (["adapt", "--seeds", "1", "--minutes", "0.2", "--at", "0.1"], "tinydsm.cli.commands.adapt.run_all"),
    "square": (["square", "--minutes", "0.05"], "tinydsm.cli.commands.square.Development"),
    "envelope": (["envelope", "--seeds", "1", "--minutes", "0.05", "--params", "default"],
                 "tinydsm.cli.commands.envelope.run_all"),
    "link": (["link", "--port", "/dev/null", "--log-port", "/dev/null", "--source", "sim"], "tinydsm.link.port.open_port"),
    "hil": (["hil", "--minutes", "0.05"], "tinydsm.hil.bridge.why_unavailable"),
}


@pytest.mark.parametrize("command", sorted(STARTS))
def test_a_folder_where_a_file_goes_is_refused_before_any_work(tmp_path, capsys, monkeypatch, command):
    argv, start = STARTS[command]

    def no_work(*_args, **_kw):
        raise AssertionError("the work started")

    monkeypatch.setattr(start, no_work)
    files = importlib.import_module(f"tinydsm.cli.commands.{command}").FILES
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("kept")
    (out / files[-1]).mkdir()  # the last: for run, power_cuts.json, which it writes only with --power-cuts
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.splitlines() == [f"tinydsm {command}: error: --out = '{out}': {out / files[-1]} is a folder "
                                f"where the file {files[-1]} goes"]
    assert sorted(p.name for p in out.iterdir()) == sorted([files[-1], "mine.txt"]) and not any((out / files[-1]).iterdir())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_folder_made_where_a_file_goes_while_the_command_ran_is_refused_before_any_file_is_replaced(
        tmp_path, capsys, monkeypatch):
    from tinydsm.cli.commands import run

    out = tmp_path / "run"
    assert main(["run", "--minutes", "0.05", "--out", str(out)]) == 0
    real = run.plot_development

    def racing(*args, **kw):  # the folder appears after the up-front check
        (out / "trace.jsonl").unlink()
        (out / "trace.jsonl").mkdir()
        return real(*args, **kw)

    monkeypatch.setattr(run, "plot_development", racing)
    capsys.readouterr()
    assert main(["run", "--minutes", "0.05", "--seed", "2", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "trace.jsonl is a folder" in err and "nothing written" in err
    assert sorted(p.name for p in out.iterdir()) == [RESULTS_MANIFEST, "development.png", "image.bin", "summary.json",
                                                     "trace.jsonl"] and (out / "trace.jsonl").is_dir()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_move_that_fails_midway_puts_every_earlier_file_back(tmp_path, capsys, monkeypatch):
    import os

    out = tmp_path / "run"
    assert main(["run", "--minutes", "0.05", "--out", str(out)]) == 0
    (out / "mine.txt").write_text("kept")
    before = _snapshot(out)
    real, moves = os.replace, []

    def failing(src, dst):
        moves.append(dst)
        if len(moves) == 5:  # the manifest and 4 files: 2 moves each (the old aside, the new in); fail in the third
            raise OSError(28, "No space left on device")
        return real(src, dst)

    monkeypatch.setattr("tinydsm.cli.commands.common.os.replace", failing)
    assert main(["run", "--minutes", "0.05", "--seed", "2", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "No space left on device" in err and "nothing written" in err
    assert _snapshot(out) == before  # the two files already replaced are the old ones again
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_move_that_fails_into_a_new_folder_leaves_no_folder(tmp_path, capsys, monkeypatch):
    def failing(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr("tinydsm.cli.commands.common.os.replace", failing)
    assert main(["run", "--minutes", "0.05", "--out", str(tmp_path / "a" / "b")]) == 2
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("below", ["", "sub"])
def test_an_out_through_a_dangling_symbolic_link_is_refused_before_any_work(tmp_path, capsys, monkeypatch, below):
    link = tmp_path / "results"
    link.symlink_to(tmp_path / "unmounted")

    def no_work(*_args, **_kw):
        raise AssertionError("the run started")

    monkeypatch.setattr("tinydsm.cli.commands.run.progress", no_work)  # the run starts with its bar
    assert main(["run", "--minutes", "0.05", "--out", str(link / below)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"tinydsm run: error: --out = '{link / below}': {link} is a symbolic link to "
                   f"{tmp_path / 'unmounted'}, which does not exist"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]


#: A command's move, slowed down: it pauses after each file it moves into OUT, and says when it first did.
_SLOW_MOVE = """
import os, sys, time
from pathlib import Path
from tinydsm.cli.commands import common

out, flag = sys.argv[1], sys.argv[2]
real = os.replace
def slow(src, dst):
    real(src, dst)
    if os.path.dirname(os.path.abspath(dst)) == out:
        Path(flag).touch()
        time.sleep(0.4)
os.replace = slow
with common.output_folder(out, "run", ("a", "b", "c")) as stage:
    for name in "abc":
        (stage / name).write_text("first")
"""


def test_two_commands_moving_into_the_same_out_at_once_take_turns(tmp_path):
    """Two runs into one --out that complete at the same moment: the second's move waits for the
    first's, so --out holds one run's files whole, and a manifest that matches them."""
    import hashlib
    import subprocess
    import sys
    import time

    from tinydsm.cli.commands.common import output_folder

    out, flag = tmp_path / "out", tmp_path / "moving"
    first = subprocess.Popen([sys.executable, "-c", _SLOW_MOVE, str(out), str(flag)])
    try:
        deadline = time.monotonic() + 60
        while not flag.exists():  # the first is midway through its move
            assert first.poll() is None and time.monotonic() < deadline, "the first command never moved a file"
            time.sleep(0.01)
        with output_folder(str(out), "run", ("a", "b", "c")) as stage:
            for name in "abc":
                (stage / name).write_text("second")
    finally:
        assert first.wait(timeout=60) == 0
    texts = {name: (out / name).read_text() for name in "abc"}
    assert len(set(texts.values())) == 1, texts  # one run's files, not a mix
    manifest = (out / RESULTS_MANIFEST).read_text().splitlines()[1:]
    assert sorted(manifest) == [f"run  {hashlib.sha256(texts[n].encode()).hexdigest()}  {n}" for n in "abc"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["moving", "out"]  # no staging folder left


def test_an_ascii_locale_writes_the_same_files_and_escapes_what_it_prints(tmp_path):
    """LANG unset and no locale coercion: Python's locale encoding is ASCII. The files are UTF-8
    whatever the locale (the same bytes as in a UTF-8 one), and the table printed escapes its
    "–" rather than end the command in a UnicodeEncodeError after its runs, with nothing written."""
    import os
    import subprocess
    import sys

    argv = ["learners", "--seeds", "1", "--minutes", "0.05", "--workers", "1"]
    assert main([*argv, "--out", str(tmp_path / "utf8")]) == 0
    env = dict(os.environ, LC_ALL="C", PYTHONCOERCECLOCALE="0", PYTHONUTF8="0")
    r = subprocess.run([sys.executable, "-m", "tinydsm", *argv, "--out", str(tmp_path / "ascii")], env=env,
                       capture_output=True, cwd=Path(__file__).resolve().parents[2], timeout=300)
    assert r.returncode == 0, r.stderr.decode(errors="replace")
    assert b"min\\u2013max" in r.stdout
    for name in ("summary.md", "results.json", "runs.csv"):
        assert (tmp_path / "ascii" / name).read_bytes() == (tmp_path / "utf8" / name).read_bytes(), name
    assert "–" in (tmp_path / "ascii" / "summary.md").read_text(encoding="utf-8")


#: Each command that prints its table, with short arguments (square: long enough to develop its square).
PRINTS = {
    "learners": ["learners", "--seeds", "1", "--minutes", "0.05", "--workers", "1"],
    "sweep": ["sweep", "--seeds", "1", "--minutes", "0.05", "--workers", "1", "--configs", "baseline"],
    "adapt": ["adapt", "--seeds", "1", "--minutes", "0.2", "--at", "0.1", "--workers", "1"],
    "envelope": ["envelope", "--seeds", "1", "--minutes", "0.05", "--workers", "1", "--params", "default"],
    "square": ["square", "--runs", "2"],
}


@pytest.mark.parametrize("command", sorted(PRINTS))
def test_a_reader_gone_before_the_table_is_printed_takes_no_result_away(tmp_path, command):
    """`tinydsm sweep | head -1`: the reader may be gone when the table is printed. The files are
    in --out by then; the command ends quietly (exit 1, as any command whose reader went away)."""
    import os
    import subprocess
    import sys

    read, write = os.pipe()
    os.close(read)  # the reader is gone before the first line
    try:
        r = subprocess.run([sys.executable, "-m", "tinydsm", *PRINTS[command], "--out", str(tmp_path / "o")],
                           stdout=write, stderr=subprocess.PIPE, text=True, timeout=300,
                           env=dict(os.environ, PYTHONUNBUFFERED="1"),  # every print reaches the pipe at once
                           cwd=Path(__file__).resolve().parents[2])
    finally:
        os.close(write)
    assert r.returncode == 1 and r.stderr == "", r.stderr
    assert (tmp_path / "o" / "summary.md").is_file() and (tmp_path / "o" / "results.json").is_file()
