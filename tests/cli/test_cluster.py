"""--scheduler: the experiment commands on a Dask cluster give the local pool's results, byte
for byte, even when a worker is lost mid-run; a stop cancels the cluster's futures; a missing
extra or a scheduler that does not answer is one line and exit 2.

The cluster is a ``LocalCluster`` of two worker processes on 127.0.0.1 (no dashboard); the
commands run as subprocesses, as a user runs them, and the test's own client watches the
scheduler. Runs are a few simulated minutes each, to keep CI cheap.
"""

from __future__ import annotations

import importlib.util
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tinydsm.cli import main
from tinydsm.cli.commands import common
from tinydsm.cli.commands.common import CONNECT_TIMEOUT_S, SCHEDULER_ENV

TINYDSM = [sys.executable, "-m", "tinydsm"]
ROOT = Path(__file__).resolve().parents[2]  #: the checkout under test, imported by the commands

needs_distributed = pytest.mark.skipif(importlib.util.find_spec("distributed") is None,
                                       reason="Dask distributed is not installed (pip install '.[cluster]')")

#: Short runs of two commands: six jobs each, a few seconds apiece.
COMMANDS = {
    "sweep": ["sweep", "--seeds", "3", "--minutes", "3", "--configs", "baseline,high_explore"],
    "envelope": ["envelope", "--seeds", "2", "--minutes", "2", "--params", "gain_right"],
}


def _env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != SCHEDULER_ENV}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])
    return env | extra


def _start(args: list[str], cwd: Path) -> subprocess.Popen:
    return subprocess.Popen(TINYDSM + args, cwd=cwd, env=_env(PYTHONUNBUFFERED="1"), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _files(folder: Path) -> dict[str, bytes]:
    """Every file the command wrote, by name, with its bytes."""
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def _ran(args: list[str], cwd: Path, out: Path) -> dict[str, bytes]:
    proc = _start(args + ["--out", str(out)], cwd)
    stdout, stderr = proc.communicate(timeout=600)
    assert proc.returncode == 0, stderr
    return _files(out)


def _cluster():
    from distributed import Client, LocalCluster

    # No dashboard; the scheduler's plain HTTP server (it always has one) on a free port of 127.0.0.1
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                           scheduler_port=0, dashboard_address=None, worker_dashboard_address=None,
                           scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
    return cluster, Client(cluster, set_as_default=False)


def _close_at_once(cluster, client) -> None:
    """Close a cluster whose workers may still run a job: a worker runs its job on to its end,
    and closing waits seconds for it; the test is done with them, so they are killed first."""
    client.close()
    for nanny in cluster.workers.values():
        if nanny.process is not None and nanny.process.process is not None:
            os.kill(nanny.process.process.pid, signal.SIGKILL)
    cluster.close()


@pytest.fixture(scope="module")
def cluster():
    cluster, client = _cluster()
    yield cluster, client
    client.close()
    cluster.close()


@pytest.fixture(scope="module")
def local(tmp_path_factory) -> dict[str, dict[str, bytes]]:
    """The local pool's files of each command (two worker processes), computed once."""
    tmp = tmp_path_factory.mktemp("local")
    return {name: _ran(args + ["--workers", "2"], tmp, tmp / name) for name, args in COMMANDS.items()}


def _states(client) -> dict[str, str]:
    """The state of every task the scheduler holds, by key."""
    return client.run_on_scheduler(lambda dask_scheduler: {k: t.state for k, t in dask_scheduler.tasks.items()})


@needs_distributed
@pytest.mark.parametrize("command", COMMANDS)
def test_cluster_results_are_the_local_pools_byte_for_byte(tmp_path, cluster, local, command):
    _, client = cluster
    got = _ran(COMMANDS[command] + ["--scheduler", client.scheduler.address], tmp_path, tmp_path / "out")
    assert got.keys() == local[command].keys()
    for name in got:
        assert got[name] == local[command][name], name


@needs_distributed
def test_a_worker_lost_mid_sweep_is_retried_and_the_sweep_is_identical(tmp_path, cluster, local):
    _, client = cluster
    before = set(client.scheduler_info()["workers"])
    proc = _start(COMMANDS["sweep"] + ["--scheduler", client.scheduler.address, "--out", str(tmp_path / "out")],
                  tmp_path)
    end = time.monotonic() + 120
    while True:  # after the first results, kill a worker that is running a job
        assert proc.poll() is None and time.monotonic() < end, proc.communicate()
        states = _states(client)
        if "memory" in states.values() and "processing" in states.values():
            busy = [w for w, keys in client.processing().items() if keys]
            if busy:
                break
        time.sleep(0.05)
    nanny, = (n for n in cluster[0].workers.values() if n.worker_address == busy[0])
    os.kill(nanny.process.process.pid, signal.SIGKILL)  # lost, as a machine that goes down
    _, stderr = proc.communicate(timeout=600)
    assert proc.returncode == 0, stderr
    assert busy[0] not in client.scheduler_info()["workers"]  # it was lost (its nanny started another)
    assert busy[0] in before
    got = _files(tmp_path / "out")
    assert got.keys() == local["sweep"].keys()
    for name in got:
        assert got[name] == local["sweep"][name], name


@needs_distributed
@pytest.mark.parametrize("sig, code, word", [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")],
                         ids=["Ctrl-C", "SIGTERM"])
def test_a_stop_cancels_the_clusters_futures_one_line_nothing_written(tmp_path, sig, code, word):
    cluster, client = _cluster()  # its own: a job already running on a worker runs on to its end
    proc = None
    try:
        proc = _start(["sweep", "--seeds", "2", "--minutes", "120", "--configs", "baseline,high_explore",
                       "--scheduler", client.scheduler.address, "--out", str(tmp_path / "out")], tmp_path)
        end = time.monotonic() + 60
        # both workers took a job and the sweep submitted all four (it submits one by one: on a
        # busy machine the workers may start before the last is in)
        while (states := list(_states(client).values())).count("processing") < 2 or len(states) < 4:
            assert proc.poll() is None and time.monotonic() < end, proc.communicate()
            time.sleep(0.05)
        assert len(states) == 4
        proc.send_signal(sig)
        try:
            _, stderr = proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            pytest.fail("sweep did not stop within 10 s")
        assert proc.returncode == code, stderr
        assert stderr.strip().splitlines() == [f"tinydsm sweep: {word}; nothing written"], stderr
        assert sorted(p.name for p in tmp_path.iterdir()) == []
        end = time.monotonic() + 10
        while _states(client):  # the cluster forgot every job: cancelled, not left queued
            assert time.monotonic() < end, _states(client)
            time.sleep(0.05)
    finally:
        if proc is not None and proc.poll() is None:  # a failure above: no sweep left to the next test
            proc.kill()
            proc.communicate()
        _close_at_once(cluster, client)


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_without_distributed_the_scheduler_says_how_to_install_it(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed raises ImportError
    out = tmp_path / "out"
    assert main(["sweep", "--seeds", "1", "--minutes", "1", "--scheduler", "tcp://127.0.0.1:8786",
                 "--out", str(out)]) == 2
    line = _one_line(capsys)
    assert "--scheduler" in line and "pip install 'tinydsm[cluster]'" in line, line
    assert list(tmp_path.iterdir()) == []


@needs_distributed
@pytest.mark.parametrize("listening", [False, True], ids=["nothing there", "silent listener"])
def test_a_scheduler_that_does_not_answer_is_one_line_exit_2_within_seconds(tmp_path, monkeypatch, capsys, listening):
    # the silent listener is waited for the whole timeout: 1 s here (the line says the timeout
    # the command waited; test_the_figures_docs_cluster_md_quotes... holds the real one to the docs)
    import distributed  # noqa: F401  (imported before the clock starts)

    monkeypatch.setattr(common, "CONNECT_TIMEOUT_S", 1)
    timeout = common.CONNECT_TIMEOUT_S
    with socket.socket() as s:  # a port that refuses, or one that accepts and never answers
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        if listening:
            s.listen()
        else:
            s.close()
        t0 = time.monotonic()
        assert main(["envelope", "--seeds", "1", "--minutes", "1", "--params", "default",
                     "--scheduler", f"tcp://127.0.0.1:{port}", "--out", str(tmp_path / "out")]) == 2
        assert time.monotonic() - t0 < timeout + 3
    why = f"no Dask scheduler answered within {timeout} s" if listening else \
        "no Dask scheduler answers there (Connection refused)"
    assert _one_line(capsys) == f"tinydsm envelope: error: --scheduler = 'tcp://127.0.0.1:{port}': {why}"
    assert list(tmp_path.iterdir()) == []


@needs_distributed
@pytest.mark.parametrize("address, why", [("foo://host:1", "unknown address scheme"),
                                          ("tcp://host", "missing port"), (" ", "must name a scheduler")])
def test_a_malformed_address_from_the_environment_is_one_line_exit_2(tmp_path, monkeypatch, capsys, address, why):
    monkeypatch.setenv(SCHEDULER_ENV, address)
    assert main(["learners", "--seeds", "1", "--minutes", "1", "--out", str(tmp_path / "out")]) == 2
    line = _one_line(capsys)
    # named as the variable it came from: the user gave no --scheduler
    assert line.startswith(f"tinydsm learners: error: {SCHEDULER_ENV} = {address!r}: ") and why in line, line
    assert list(tmp_path.iterdir()) == []


@needs_distributed
def test_workers_of_another_tinydsm_version_are_refused(tmp_path, cluster, monkeypatch, capsys):
    import tinydsm

    _, client = cluster
    monkeypatch.setattr(tinydsm, "__version__", "0.0.0-other")
    assert main(["adapt", "--seeds", "1", "--scheduler", client.scheduler.address,
                 "--out", str(tmp_path / "out")]) == 2
    line = _one_line(capsys)
    assert "runs tinydsm" in line and "this is 0.0.0-other; every worker needs the same version" in line, line
    assert list(tmp_path.iterdir()) == []


@needs_distributed
@pytest.mark.parametrize("wait_s", [0.0, 1.0])  # as the identity is asked, and while its answer is awaited
def test_ctrl_c_while_connecting_is_one_line_130_at_once(tmp_path, wait_s):
    with socket.socket() as s:  # a listener that never answers: the command waits on it
        s.bind(("127.0.0.1", 0))
        s.listen()
        s.settimeout(60)
        address = f"tcp://127.0.0.1:{s.getsockname()[1]}"
        proc = _start(["sweep", "--seeds", "1", "--minutes", "1", "--scheduler", address,
                       "--out", str(tmp_path / "out")], tmp_path)
        # started, and connecting: it tried the port, then connected to ask who listens
        # (commands/common.py _connect), and waits for the answer
        probe, _ = s.accept()
        asked, _ = s.accept()
        time.sleep(wait_s)
        assert proc.poll() is None
        proc.send_signal(signal.SIGINT)
        try:
            _, stderr = proc.communicate(timeout=CONNECT_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            proc.kill()
            pytest.fail("sweep did not stop at once")
        probe.close()
        asked.close()
    assert proc.returncode == 130, stderr
    assert stderr.strip().splitlines() == ["tinydsm sweep: interrupted; nothing written"], stderr
    assert list(tmp_path.iterdir()) == []


def test_the_figures_docs_cluster_md_quotes_are_the_codes_and_dasks():
    """docs/cluster.md: the retries, the connect timeout, the scheduler variable and Dask's
    allowed-failures default, as the code (and the installed Dask) has them."""
    import re

    from tinydsm.cli.commands.common import CLUSTER_RETRIES

    text = " ".join((ROOT / "docs" / "cluster.md").read_text().split())
    assert f"`CLUSTER_RETRIES` ({CLUSTER_RETRIES})" in text
    assert f"`CONNECT_TIMEOUT_S` ({CONNECT_TIMEOUT_S}) seconds" in text
    assert f"export {SCHEDULER_ENV}=" in text
    if importlib.util.find_spec("distributed") is not None:
        import dask
        import distributed  # noqa: F401  (registers the distributed.* config defaults)

        failures = dask.config.get("distributed.scheduler.allowed-failures")
        assert re.search(rf"`distributed\.scheduler\.allowed-failures`, {failures} by default", text)
        from distributed.scheduler import Scheduler

        port = Scheduler.default_port  # what `dask scheduler` listens on
        assert f"the scheduler, which listens on port {port}:" in text
        assert text.count(f"tcp://HOST:{port}") >= 3
        readme = " ".join((ROOT / "README.md").read_text().split())
        assert f"with `--scheduler tcp://HOST:{port}` (or `TINYDSM_SCHEDULER`)" in readme
