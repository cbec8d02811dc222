"""tinydsm/toolchain/verify.py's reports: where the first difference lies, and what it says.

The lockstep's identity on whole runs is in tests/cli/test_verify.py (two ways) and
test_verify_target.py (three ways); here, the report of a difference the runs never make."""

from __future__ import annotations

import shutil

import pytest

from tinydsm.cli import main
from tinydsm.config.robot import load_robot
from tinydsm.model.agent import Agent
from tinydsm.toolchain import native
from tinydsm.toolchain.verify import HOST, image_divergence, locate, lockstep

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
