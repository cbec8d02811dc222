"""Ctrl-C: one line, exit status 130 within seconds, no process left behind, and nothing
written (the --out folder is left as it was; commands/common.py stages the files)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

TINYDSM = [sys.executable, "-m", "tinydsm"]


def _stat(pid: int) -> list[str] | None:
    """State and parent of a live (not zombie) process, from /proc; None if gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()
    except OSError:
        return None
    return None if fields[0] in ("Z", "X") else fields


def _children(pid: int) -> list[int]:
    """Live child processes of ``pid``."""
    return [int(e.name) for e in Path("/proc").iterdir()
            if e.name.isdigit() and (st := _stat(int(e.name))) is not None and int(st[1]) == pid]


def _start(args: list[str], tmp_path: Path) -> subprocess.Popen:
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen(TINYDSM + args, cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _wait_for_workers(proc: subprocess.Popen, n: int, timeout: float = 30.0) -> list[int]:
    """Wait until ``proc`` runs ``n`` workers: the runs are under way."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        kids = _children(proc.pid)
        if len(kids) >= n:
            time.sleep(0.5)  # the workers have taken their first jobs
            return kids
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    pytest.fail("the workers never started")


@pytest.mark.parametrize("second", [False, True], ids=["one Ctrl-C", "two Ctrl-C"])
def test_sigint_stops_sweep_with_130_no_orphan_and_nothing_written(tmp_path, second):
    out = tmp_path / "sweep"
    proc = _start(["sweep", "--seeds", "2", "--minutes", "120", "--workers", "2", "--out", str(out)], tmp_path)
    workers = _wait_for_workers(proc, 2)
    proc.send_signal(signal.SIGINT)
    if second:
        time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
    t0 = time.monotonic()
    try:
        stdout, stderr = proc.communicate(timeout=5)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("sweep did not stop within 5 s of Ctrl-C")
    assert time.monotonic() - t0 < 5
    assert proc.returncode == 130, stderr
    assert stderr.strip().splitlines() == ["tinydsm sweep: interrupted; nothing written"], stderr
    assert "Traceback" not in stderr
    time.sleep(0.2)
    assert [pid for pid in workers if _stat(pid) is not None] == []  # terminated, not orphaned
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # no --out folder, no staging folder left


def test_sigint_stops_run_with_one_line_and_leaves_an_existing_folder_as_it_was(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "old.txt").write_text("kept")
    proc = _start(["run", "--minutes", "600", "--out", str(out)], tmp_path)
    time.sleep(3)  # importing, then developing
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(signal.SIGINT)
    try:
        _, stderr = proc.communicate(timeout=5)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("run did not stop within 5 s of Ctrl-C")
    assert proc.returncode == 130
    assert stderr.strip().splitlines() == ["tinydsm run: interrupted; nothing written"], stderr
    assert sorted(p.name for p in out.iterdir()) == ["old.txt"]
