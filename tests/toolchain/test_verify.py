"""tinydsm/toolchain/verify.py's reports: where the first difference lies, and what it says.

The lockstep's identity on whole runs is in tests/cli/test_verify.py (two ways) and
test_verify_target.py (three ways); here, the report of a difference the runs never make."""

from __future__ import annotations

import pytest

from tinydsm.config.robot import load_robot
from tinydsm.model.agent import Agent
from tinydsm.toolchain.verify import HOST, image_divergence, locate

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
