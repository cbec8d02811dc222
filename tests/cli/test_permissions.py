"""--out where the user may not look or write: one line, exit 2, nothing written.

Run as an unprivileged user (tests/cli/unprivileged.py): as root every folder is
readable and writable, and these cases could not fail.
"""

from __future__ import annotations

import pytest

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
