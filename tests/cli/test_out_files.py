"""What --out holds after a command: the files it declares, and none of an earlier run's that
this one did not write (commands/common.py output_folder and RESULTS_MANIFEST)."""

from __future__ import annotations

import hashlib
import importlib
import os

import pytest

from tinydsm.cli import main
from tinydsm.cli.commands.common import RESULTS_MANIFEST, output_folder

#: Each command with short arguments under which it writes every file it may write.
EVERY_FILE = {
    "run": ["run", "--minutes", "0.05", "--power-cuts", "1"],
    "verify": ["verify", "--minutes", "0.05"],
    "learners": ["learners", "--seeds", "1", "--minutes", "0.05", "--workers", "1"],
    "sweep": ["sweep", "--seeds", "1", "--minutes", "0.05", "--configs", "baseline,high_explore", "--workers", "1"],
    "adapt": ["adapt", "--seeds", "1", "--minutes", "0.2", "--at", "0.1", "--workers", "1"],
    "square": ["square", "--runs", "1", "--minutes", "8"],
    "envelope": ["envelope", "--seeds", "1", "--minutes", "0.05", "--params", "default", "--workers", "1"],
}


def _visible(folder):
    return sorted(p.name for p in folder.iterdir() if p.name != RESULTS_MANIFEST)


def _manifest(folder):
    """command -> the names the manifest lists for it."""
    lines = (folder / RESULTS_MANIFEST).read_text().splitlines()
    assert lines[0] == "tinydsm-results 1"
    entries: dict[str, list[str]] = {}
    for line in lines[1:]:
        command, digest, name = line.split("  ")
        assert len(digest) == 64
        entries.setdefault(command, []).append(name)
    return entries


def _snapshot(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}


@pytest.mark.parametrize("command", sorted(EVERY_FILE))
def test_a_command_writes_exactly_the_files_it_declares(tmp_path, command):
    """The declared list is what the up-front check and the stale rule go by: it must be whole
    (output_folder refuses an undeclared file) and no larger than what the command writes."""
    files = importlib.import_module(f"tinydsm.cli.commands.{command}").FILES
    out = tmp_path / "out"
    assert main([*EVERY_FILE[command], "--out", str(out)]) == 0
    assert _visible(out) == sorted(files)
    assert _manifest(out) == {command: sorted(files)}


def test_a_file_the_command_does_not_declare_is_refused_as_a_bug_and_nothing_is_written(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(RuntimeError, match="tinydsm run wrote extra.txt, which is not a file it declares"):
        with output_folder(str(out), "run", ("trace.jsonl",)) as stage:
            (stage / "trace.jsonl").write_text("{}\n")
            (stage / "extra.txt").write_text("?")
    assert list(tmp_path.iterdir()) == []


def test_a_file_the_last_run_wrote_and_this_one_does_not_is_removed(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "--minutes", "0.05", "--power-cuts", "1", "--out", str(out)]) == 0
    (out / "notes.txt").write_text("mine")
    assert main(["run", "--minutes", "0.05", "--out", str(out)]) == 0
    assert _visible(out) == ["development.png", "image.bin", "notes.txt", "summary.json", "trace.jsonl"]
    assert _manifest(out) == {"run": ["development.png", "image.bin", "summary.json", "trace.jsonl"]}
    assert (out / "notes.txt").read_text() == "mine"


def test_a_run_that_writes_nothing_removes_its_earlier_run_s_files(tmp_path, capsys):
    """square writes nothing when MS was not discovered: the earlier seed's squares must not stay
    in --out as if they were this run's. Another command's files and the user's stay."""
    out = tmp_path / "out"
    assert main(EVERY_FILE["square"] + ["--out", str(out)]) == 0
    assert main(["verify", "--minutes", "0.05", "--out", str(out)]) == 0
    (out / "notes.txt").write_text("mine")
    capsys.readouterr()
    assert main(["square", "--minutes", "0.05", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "was not discovered" in err
    assert f"tinydsm square: removed its earlier run's results.json, square.png, summary.md from {out}" in err
    assert _visible(out) == ["notes.txt", "report.json"]
    assert _manifest(out) == {"verify": ["report.json"]}
    assert main(["square", "--minutes", "0.05", "--out", str(out)]) == 1  # nothing left to remove
    assert "removed" not in capsys.readouterr().err
    assert _visible(out) == ["notes.txt", "report.json"]


def test_a_sweep_of_fewer_configs_removes_the_paired_figure_it_no_longer_draws(tmp_path):
    out = tmp_path / "sweep"
    argv = ["sweep", "--seeds", "1", "--minutes", "0.05", "--workers", "1", "--out", str(out)]
    assert main([*argv, "--configs", "baseline,high_explore"]) == 0
    assert (out / "paired.png").exists()
    assert main([*argv, "--configs", "high_explore"]) == 0  # no baseline: nothing to pair against
    assert "paired.png" not in _visible(out) and "paired.png" not in _manifest(out)["sweep"]


def test_a_file_of_the_same_name_the_user_put_there_is_kept(tmp_path):
    """run writes power_cuts.json only with --power-cuts; one it never wrote is the user's."""
    out = tmp_path / "run"
    out.mkdir()
    (out / "power_cuts.json").write_text("my notes")
    assert main(["run", "--minutes", "0.05", "--out", str(out)]) == 0
    assert main(["run", "--minutes", "0.05", "--seed", "2", "--out", str(out)]) == 0
    assert (out / "power_cuts.json").read_text() == "my notes"
    assert "power_cuts.json" not in _manifest(out)["run"]


def test_a_stale_file_the_user_changed_is_kept_and_forgotten(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "--minutes", "0.05", "--power-cuts", "1", "--out", str(out)]) == 0
    (out / "power_cuts.json").write_text("edited")
    assert main(["run", "--minutes", "0.05", "--out", str(out)]) == 0
    assert (out / "power_cuts.json").read_text() == "edited"
    assert "power_cuts.json" not in _manifest(out)["run"]
    assert main(["run", "--minutes", "0.05", "--power-cuts", "1", "--out", str(out)]) == 0  # written again: its own
    assert "power_cuts.json" in _manifest(out)["run"]


def test_the_files_of_another_command_in_the_same_folder_are_kept(tmp_path):
    out = tmp_path / "out"
    assert main(["run", "--minutes", "0.05", "--out", str(out)]) == 0
    assert main(["verify", "--minutes", "0.05", "--out", str(out)]) == 0
    assert _visible(out) == ["development.png", "image.bin", "report.json", "summary.json", "trace.jsonl"]
    assert _manifest(out) == {"run": ["development.png", "image.bin", "summary.json", "trace.jsonl"],
                              "verify": ["report.json"]}


def test_a_file_another_command_writes_over_becomes_that_command_s(tmp_path):
    """sweep and learners both write summary.md, results.json and runs.csv: the last writer owns them."""
    out = tmp_path / "out"
    sweep = ["sweep", "--seeds", "1", "--minutes", "0.05", "--workers", "1", "--out", str(out)]
    assert main([*sweep, "--configs", "baseline,high_explore"]) == 0
    assert main(["learners", "--seeds", "1", "--minutes", "0.05", "--workers", "1", "--out", str(out)]) == 0
    assert _manifest(out) == {"learners": ["learners.png", "results.json", "runs.csv", "summary.md"],
                              "sweep": ["im_health.png", "paired.png", "pareto.png"]}
    assert main([*sweep, "--configs", "high_explore"]) == 0  # its paired.png goes; learners.png stays
    assert _visible(out) == ["im_health.png", "learners.png", "pareto.png", "results.json", "runs.csv", "summary.md"]
    assert _manifest(out) == {"learners": ["learners.png"],
                              "sweep": ["im_health.png", "pareto.png", "results.json", "runs.csv", "summary.md"]}


def test_a_manifest_naming_a_file_the_command_never_writes_removes_nothing(tmp_path):
    """The manifest is a file the user can edit: only the command's own declared names are ever removed."""
    out = tmp_path / "run"
    assert main(["run", "--minutes", "0.05", "--out", str(out)]) == 0
    (out / "notes.txt").write_text("mine")
    (tmp_path / "outside.txt").write_text("mine too")
    digest = hashlib.sha256(b"mine").hexdigest()
    with (out / RESULTS_MANIFEST).open("a") as fh:
        fh.write(f"run  {digest}  notes.txt\n")
    assert main(["run", "--minutes", "0.05", "--out", str(out)]) == 0
    assert (out / "notes.txt").read_text() == "mine"
    (out / RESULTS_MANIFEST).write_text(f"tinydsm-results 1\nrun  {digest}  ../outside.txt\n")  # not a manifest
    assert main(["run", "--minutes", "0.05", "--out", str(out)]) == 0
    assert (tmp_path / "outside.txt").read_text() == "mine too"
    assert _manifest(out) == {"run": ["development.png", "image.bin", "summary.json", "trace.jsonl"]}


def test_a_failure_while_a_stale_file_is_removed_puts_everything_back(tmp_path, capsys, monkeypatch):
    out = tmp_path / "run"
    assert main(["run", "--minutes", "0.05", "--power-cuts", "1", "--out", str(out)]) == 0
    before = _snapshot(out)
    real = os.replace

    def failing(src, dst):
        if str(src) == str(out / "power_cuts.json"):  # the last move: every new file is in by now
            raise OSError(13, "Permission denied")
        return real(src, dst)

    monkeypatch.setattr("tinydsm.cli.commands.common.os.replace", failing)
    capsys.readouterr()
    assert main(["run", "--minutes", "0.05", "--seed", "2", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Permission denied" in err and "nothing written" in err
    assert _snapshot(out) == before  # the new files out, the old ones and the manifest back
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_an_interrupted_run_removes_no_stale_file(tmp_path, capsys, monkeypatch):
    out = tmp_path / "run"
    assert main(["run", "--minutes", "0.05", "--power-cuts", "1", "--out", str(out)]) == 0
    before = _snapshot(out)

    def interrupted(*_args, **_kw):
        raise KeyboardInterrupt

    monkeypatch.setattr("tinydsm.cli.commands.run.plot_development", interrupted)
    capsys.readouterr()
    assert main(["run", "--minutes", "0.05", "--out", str(out)]) == 130
    assert capsys.readouterr().err.strip().splitlines() == ["tinydsm run: interrupted; nothing written"]
    assert _snapshot(out) == before
