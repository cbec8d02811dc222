"""--out is written whole or not at all (commands/common.py output_folder)."""

from __future__ import annotations

import pytest

from tinydsm.cli import main


def test_a_completed_run_moves_its_files_in_and_leaves_no_staging_folder(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "old.txt").write_text("kept")
    assert main(["run", "--minutes", "0.05", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["development.png", "image.bin", "old.txt", "summary.json", "trace.jsonl"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_failure_after_some_files_were_written_leaves_out_as_it_was(tmp_path, monkeypatch):
    def broken(*_args, **_kw):
        raise RuntimeError("the plot failed")

    monkeypatch.setattr("tinydsm.commands.run.plot_development", broken)
    with pytest.raises(RuntimeError):
        main(["run", "--minutes", "0.05", "--out", str(tmp_path / "a" / "b")])
    assert list(tmp_path.iterdir()) == []  # neither the folder, its parent, nor the staged trace


def test_a_command_that_writes_nothing_creates_no_folder(tmp_path, capsys):
    # MS is not discovered within 0.05 minutes: square reports it and writes nothing
    assert main(["square", "--minutes", "0.05", "--out", str(tmp_path / "s")]) == 1
    assert "was not discovered" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
