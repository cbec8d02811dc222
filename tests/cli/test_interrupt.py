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
#: The checkout under test: the commands run in a temporary folder and must import it, not an
#: installed copy.
ROOT = Path(__file__).resolve().parents[2]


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
    env = dict(os.environ, PYTHONUNBUFFERED="1",
               PYTHONPATH=os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]))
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
    _under_way(proc, out, 0)  # developing, its files staged in out
    proc.send_signal(signal.SIGINT)
    try:
        _, stderr = proc.communicate(timeout=5)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("run did not stop within 5 s of Ctrl-C")
    assert proc.returncode == 130
    assert stderr.strip().splitlines() == ["tinydsm run: interrupted; nothing written"], stderr
    assert sorted(p.name for p in out.iterdir()) == ["old.txt"]


# --- SIGTERM, and a second signal during the clean-up, on every long command ----------------

def _cpu_s(pid: int) -> float:
    """CPU seconds ``pid`` has used (user + system), 0 once it is gone."""
    st = _stat(pid)
    return 0.0 if st is None else (int(st[11]) + int(st[12])) / os.sysconf("SC_CLK_TCK")


def _staged(folder: Path) -> bool:
    return any(p.name.endswith(".partial") for p in folder.iterdir())


#: Each long command, made long, and how many workers it runs when under way (0: none).
LONG = {
    "run": (["run", "--minutes", "600"], 0),
    "learners": (["learners", "--seeds", "1", "--minutes", "600", "--workers", "2"], 2),
    "sweep": (["sweep", "--seeds", "1", "--minutes", "600", "--workers", "2", "--configs", "baseline,high_explore"], 2),
    "adapt": (["adapt", "--seeds", "2", "--minutes", "600", "--at", "300", "--workers", "2"], 2),
    "square": (["square", "--minutes", "600"], 0),
    "envelope": (["envelope", "--seeds", "1", "--minutes", "600", "--workers", "2", "--params", "gain_right"], 2),
    "verify": (["verify", "--minutes", "1440", "--seeds", "4"], 0),  # the world is fast: 600 min end in ~6 CPU-s
}


def _under_way(proc: subprocess.Popen, tmp_path: Path, workers: int, timeout: float = 60.0) -> list[int]:
    """Wait until ``proc`` is in its long work: its files staged and its workers started, or
    (verify, which stages at the end) its runs under way. Returns its workers."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        assert proc.poll() is None, proc.communicate()
        kids = _children(proc.pid)
        if workers and len(kids) >= workers and _staged(tmp_path):
            time.sleep(0.5)  # the workers have taken their first jobs
            return kids
        if not workers and not kids and (_staged(tmp_path) or _cpu_s(proc.pid) > 4.0):
            time.sleep(0.5)
            return []
        time.sleep(0.05)
    pytest.fail("the command never got under way")


def _stopped(proc: subprocess.Popen, what: str) -> tuple[str, str]:
    try:
        return proc.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        pytest.fail(f"{what} did not stop within 10 s of the signal")


@pytest.mark.parametrize("command", list(LONG))
def test_sigterm_stops_every_long_command_with_143_one_line_no_orphan_and_nothing_written(command, tmp_path):
    argv, workers = LONG[command]
    proc = _start([*argv, "--out", str(tmp_path / "out")], tmp_path)
    kids = _under_way(proc, tmp_path, workers)
    proc.send_signal(signal.SIGTERM)
    _, stderr = _stopped(proc, command)
    assert proc.returncode == 143, stderr
    assert stderr.strip().splitlines() == [f"tinydsm {command}: terminated; nothing written"], stderr
    time.sleep(0.2)
    assert [pid for pid in kids if _stat(pid) is not None] == []  # terminated, not orphaned
    assert list(tmp_path.iterdir()) == []  # no --out folder, no staging folder left


@pytest.mark.parametrize("first, second", [(signal.SIGINT, signal.SIGINT), (signal.SIGTERM, signal.SIGTERM),
                                           (signal.SIGINT, signal.SIGTERM), (signal.SIGTERM, signal.SIGINT)],
                         ids=["INT INT", "TERM TERM", "INT TERM", "TERM INT"])
@pytest.mark.parametrize("command", ["verify", "sweep"])
def test_a_second_signal_is_ignored_while_the_first_is_handled(command, first, second, tmp_path):
    argv, workers = LONG[command]
    proc = _start([*argv, "--out", str(tmp_path / "out")], tmp_path)
    kids = _under_way(proc, tmp_path, workers)
    proc.send_signal(first)
    for delay in (0.02, 0.1, 0.3):  # during the clean-up, and after the line is printed
        time.sleep(delay)
        if proc.poll() is None:
            proc.send_signal(second)
    _, stderr = _stopped(proc, command)
    word, code = ("interrupted", 130) if first == signal.SIGINT else ("terminated", 143)
    assert proc.returncode == code, stderr
    assert stderr.strip().splitlines() == [f"tinydsm {command}: {word}; nothing written"], stderr
    time.sleep(0.2)
    assert [pid for pid in kids if _stat(pid) is not None] == []
    assert list(tmp_path.iterdir()) == []


def _catches_sigterm(pid: int) -> bool:
    """Whether ``pid`` has a handler for SIGTERM (its SigCgt mask in /proc)."""
    try:
        text = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    mask = next(int(line.split()[1], 16) for line in text.splitlines() if line.startswith("SigCgt:"))
    return bool(mask >> (signal.SIGTERM - 1) & 1)


@pytest.mark.parametrize("delay", [0.0, 0.3, 1.0, 2.0])
def test_sigterm_on_generate_gives_the_whole_project_or_nothing(delay, tmp_path):
    """From its first import on (python -m tinydsm installs the handlers first), generate
    stops cleanly at any moment: while importing, rendering or staging."""
    out = tmp_path / "fw"
    proc = _start(["generate", "-o", str(out)], tmp_path)
    end = time.monotonic() + 30
    while not _catches_sigterm(proc.pid):  # the interpreter itself has started
        assert proc.poll() is None and time.monotonic() < end, proc.communicate()
        time.sleep(0.005)
    time.sleep(delay)
    proc.send_signal(signal.SIGTERM)
    _, stderr = _stopped(proc, "generate")
    assert proc.returncode in (0, 143), stderr
    if proc.returncode == 143:
        assert stderr.strip().splitlines() in (["tinydsm generate: terminated; nothing written"],
                                               ["tinydsm: terminated; nothing written"]), stderr  # still importing
        assert list(tmp_path.iterdir()) == []
    else:
        assert (out / "CMakeLists.txt").is_file() and not _staged(tmp_path)
