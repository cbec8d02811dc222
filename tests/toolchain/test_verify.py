"""tinydsm/toolchain/verify.py's reports: where the first difference lies, and what it says;
and ``assert_identical``, the entry point of a user's own tests, with docs/verify.md's example.

The lockstep's identity on whole runs is in tests/cli/test_verify.py (two ways) and
test_verify_target.py (three ways); here, the report of a difference the runs never make."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tinydsm.cli import main
from tinydsm.config.robot import load_robot
from tinydsm.model.agent import Agent
from tinydsm.model.errors import ConfigError
from tinydsm.toolchain import native
from tinydsm.toolchain.verify import HOST, Diverged, assert_identical, image_divergence, locate, lockstep

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
DOC = ROOT / "docs" / "verify.md"

needs_gxx = pytest.mark.skipif(shutil.which("g++") is None, reason="g++ is not installed (scripts/toolchain)")


def _padding_byte(agent: Agent) -> int:
    return next(off for off in range(len(agent.memory.sram))
                if (w := locate(agent.memory, off)) is not None and w.ctype is None)


def test_a_difference_in_padding_reports_the_bytes_not_none():
    """No field holds a padding byte, so its values are the byte's (they read "None" before)."""
    py = Agent(load_robot(), 1)
    off = _padding_byte(py)
    image = bytearray(py.memory.sram)
    image[off] ^= 0xAB
    d = image_divergence(7, py, image)
    assert d is not None and d.offset == off and d.where.field.endswith("(padding)")
    assert (d.python, d.native) == (py.memory.sram[off], image[off])
    assert d.line() == (f"diverged at step 7: image byte {off:#x} in {d.where.tag} ({d.where.layout}).(padding)"
                        f": Python {py.memory.sram[off]}, {HOST} {image[off]}")


def _failing_at(monkeypatch, step: int, code: int) -> None:
    """The C++ agent's ``step``-th replay returns ``code`` (as a runtime that refuses it would)."""
    calls = {"n": 0}
    advance = native.NativeAgent.advance

    def failing(self, poses, scalars=()):
        calls["n"] += 1
        if calls["n"] == step + 1:
            raise native.NativeError(code, "dsm_replay_step")
        return advance(self, poses, scalars)

    monkeypatch.setattr(native.NativeAgent, "advance", failing)


@needs_gxx
def test_a_cpp_step_that_returns_a_code_is_a_divergence_at_its_step(monkeypatch):
    """It raised NativeError out of lockstep before: no step, and a traceback from verify."""
    _failing_at(monkeypatch, 3, 74)
    run = lockstep(load_robot(), 1, 1.0)
    d = run.divergence
    assert d is not None and (d.step, d.what, d.side) == (3, "result", HOST) and run.steps == 4
    assert d.line() == ("diverged at step 3: result the C++ step failed: dsm_replay_step: runtime code 74 "
                        "(BOOKKEEPING)")


@needs_gxx
def test_verify_reports_a_cpp_step_s_code_in_one_line_and_exits_1(monkeypatch, capsys, tmp_path):
    _failing_at(monkeypatch, 2, 72)
    assert main(["verify", "--minutes", "1", "--out", str(tmp_path / "v")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["seed 1: diverged at step 2: result the C++ step failed: dsm_replay_step: runtime code 72 "
                   "(CORRUPT)"]
    assert '"identical": false' in (tmp_path / "v" / "report.json").read_text()


# --- the entry point of a user's own tests (docs/verify.md) --------------------------------


@needs_gxx
def test_assert_identical_returns_the_run_of_a_config_or_its_file():
    run = assert_identical(EXAMPLES / "millirobot-written.toml", 2, 0.5)
    assert run.divergence is None and run.steps > 10 and run.sides == (HOST,)
    assert assert_identical(load_robot(), 2, 0.5).steps > 10


@needs_gxx
def test_assert_identical_raises_an_assertion_naming_the_robot_seed_and_step(monkeypatch):
    _failing_at(monkeypatch, 3, 74)
    with pytest.raises(Diverged) as exc:
        assert_identical(load_robot(), 5, 1.0)
    assert isinstance(exc.value, AssertionError) and exc.value.divergence.step == 3 and exc.value.run.seed == 5
    assert str(exc.value) == ("millirobot, seed 5: diverged at step 3: result the C++ step failed: dsm_replay_step: "
                              "runtime code 74 (BOOKKEEPING)")


def _blocks(kind: str) -> list[str]:
    return re.findall(rf"```{kind}\n(.*?)```", DOC.read_text(), re.S)


@pytest.mark.slow
@needs_gxx
def test_the_doc_s_example_runs_as_written_from_a_folder_outside_the_checkout(tmp_path):
    """docs/verify.md's robot and test file, written into a fresh folder and run by pytest there
    (against this checkout: PYTHONPATH); it builds three runtimes the first time (some 20 s)."""
    (toml,), (test,) = _blocks("toml"), _blocks("python")
    (tmp_path / "myrobot.toml").write_text(toml)
    (tmp_path / "test_myrobot.py").write_text(test)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("HYPOTHESIS_PROFILE", None)  # the example's own settings, as a user runs it
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "test_myrobot.py"],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert "4 passed" in done.stdout


@pytest.mark.parametrize("minutes, problem", [(float("nan"), "must be finite"), (-1.0, "must be in (0, 1440]"),
                                              (0.0, "must be in (0, 1440]"),
                                              (1e-7, "is under a millisecond of simulated time")])
def test_a_run_of_no_step_is_refused_not_identical(minutes, problem):
    """It was 'identical' over no step (or a ValueError of round(nan)): a draw of a test that
    proved nothing."""
    with pytest.raises(ConfigError, match=re.escape(f"minutes = {minutes!r}: {problem}")):
        assert_identical(load_robot(), 1, minutes)


def test_verify_s_help_says_what_its_seeds_are(capsys):
    """It said "runs per group", the experiments' words: verify has no groups."""
    with pytest.raises(SystemExit):
        main(["verify", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--seeds N seeds, one lockstep run each, stopping at the first that diverges (default: 1)" in text
