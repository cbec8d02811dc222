"""--out where the user may not look or write, or holds files the user may not read or remove:
one line, exit 2, nothing written.

Run as an unprivileged user (tests/cli/unprivileged.py): as root every folder is
readable and writable, and these cases could not fail.
"""

from __future__ import annotations

import os

import pytest

from tests.cli.unprivileged import NOBODY
from tinydsm.cli import main
from tinydsm.cli.commands.common import RESULTS_MANIFEST


def _one_line(result, *words: str) -> str:
    assert result.returncode == 2, (result.stdout, result.stderr)
    assert "Traceback" not in result.stderr and result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert all(w in lines[0] for w in words), lines[0]
    return lines[0]


@pytest.mark.parametrize("mode, why", [(0o000, "cannot be used (Permission denied)"),
                                       (0o600, "cannot be used (Permission denied)"),  # read, no search
                                       (0o500, "cannot write in")],  # read and search, no write
                         ids=["no access", "no search", "read only"])
def test_run_out_under_a_folder_the_user_may_not_use_is_one_line(nobody, mode, why):
    locked = nobody.folder(f"locked-{mode:o}", mode)
    result = nobody.tinydsm("run", "--minutes", "0.05", "--out", str(locked / "sub" / "out"))
    _one_line(result, "tinydsm run: error: --out = ", why)
    locked.chmod(0o700)
    assert list(locked.iterdir()) == []  # no folder made, no staging folder left


def test_learners_out_in_a_folder_the_user_cannot_search_is_refused(nobody):
    locked = nobody.folder("locked-learners", 0o000)
    _one_line(nobody.tinydsm("learners", "--seeds", "1", "--minutes", "0.05", "--workers", "1",
                             "--out", str(locked / "out")), "--out", "Permission denied")


def test_the_unprivileged_user_can_run_where_it_may_write(nobody):
    """The control: the same command in the user's own folder completes."""
    out = nobody.folder("mine", 0o700) / "out"
    result = nobody.tinydsm("run", "--minutes", "0.05", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in out.iterdir()) == [RESULTS_MANIFEST, "development.png", "image.bin", "summary.json",
                                                     "trace.jsonl"]


# --- the files of an earlier run (commands/common.py RESULTS_MANIFEST) ------------------------

RUN = ["development.png", "image.bin", "summary.json", "trace.jsonl"]


def _files(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}


def test_the_unprivileged_user_s_run_removes_its_own_earlier_run_s_stale_file(nobody):
    out = nobody.folder("stale", 0o700) / "out"
    assert nobody.tinydsm("run", "--minutes", "0.05", "--power-cuts", "1", "--out", str(out)).returncode == 0
    assert (out / "power_cuts.json").exists()
    result = nobody.tinydsm("run", "--minutes", "0.05", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in out.iterdir()) == [RESULTS_MANIFEST, *RUN]


def test_a_manifest_the_user_cannot_read_is_refused_before_any_work(nobody):
    """Its files could not be told from the user's: one line, and --out as it was."""
    out = nobody.folder("unreadable", 0o700) / "out"
    assert nobody.tinydsm("run", "--minutes", "0.05", "--out", str(out)).returncode == 0
    (out / RESULTS_MANIFEST).chmod(0o000)
    before = sorted(p.name for p in out.iterdir())
    result = nobody.tinydsm("run", "--minutes", "600", "--out", str(out))  # refused at once, not after 600 minutes
    _one_line(result, "tinydsm run: error: --out = ", f"cannot read {out / RESULTS_MANIFEST} (Permission denied)")
    assert sorted(p.name for p in out.iterdir()) == before


def test_a_stale_file_the_user_cannot_read_is_kept(nobody):
    """Whether it is still the earlier run's file cannot be told: it stays, and is forgotten."""
    out = nobody.folder("locked-stale", 0o700) / "out"
    assert nobody.tinydsm("run", "--minutes", "0.05", "--power-cuts", "1", "--out", str(out)).returncode == 0
    (out / "power_cuts.json").chmod(0o000)
    result = nobody.tinydsm("run", "--minutes", "0.05", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in out.iterdir()) == sorted([RESULTS_MANIFEST, *RUN, "power_cuts.json"])
    assert "power_cuts.json" not in (out / RESULTS_MANIFEST).read_text()


def test_a_stale_file_the_user_may_not_remove_undoes_the_whole_move(nobody):
    """In a sticky folder (a shared /tmp) only a file's owner may remove it. The earlier run's
    power_cuts.json is another user's: the run is refused in one line when it comes to remove
    it, and every file it had already replaced is put back."""
    if not nobody.prefix:
        pytest.skip("needs root, to leave a file of another user in the folder")
    shared = nobody.home / "shared"
    shared.mkdir()
    shared.chmod(0o1777)  # root's, writable by all, sticky
    assert main(["run", "--minutes", "0.05", "--power-cuts", "1", "--out", str(shared)]) == 0  # as root
    for p in shared.iterdir():
        if p.name != "power_cuts.json":  # the rest the user's own, which the user may replace
            os.chown(p, NOBODY, NOBODY)
    before = _files(shared)
    result = nobody.tinydsm("run", "--minutes", "0.05", "--seed", "2", "--out", str(shared))
    _one_line(result, "tinydsm run: error: --out = ", "Operation not permitted", "nothing written")
    assert _files(shared) == before and sorted(p.name for p in shared.iterdir()) == sorted(before)


@pytest.mark.parametrize("argv", [["link", "calibrate", "--print-board", "{d}/board.png"],
                                  ["link", "calibrate", "--camera", "97", "-o", "{d}/cam.json"],
                                  ["scale", "--skills", "2", "-o", "{d}/s.toml"]],
                         ids=["print-board", "calibrate -o", "scale -o"])
def test_a_file_in_a_read_only_folder_is_one_line_with_the_reason(nobody, argv):
    """A single file a command writes (config/files.py write_whole): the system's reason in one
    line, not OpenCV's warning beside a guess at the extension; nothing left in the folder."""
    if argv[0] == "link":
        pytest.importorskip("cv2", reason="OpenCV (the [camera] extra) is not installed")
    locked = nobody.folder(f"read-only-{argv[0]}-{len(argv)}", 0o500)
    result = nobody.tinydsm(*[a.format(d=locked) for a in argv])
    _one_line(result, "cannot be written (Permission denied)")
    locked.chmod(0o700)
    assert list(locked.iterdir()) == []
