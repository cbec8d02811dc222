"""The lockstep check on every case of tinydsm.experiments.verify_cases, shortened for CI.

bench/bench_verify.py runs the same cases over 15-minute runs and 10 seeds.
"""

from __future__ import annotations

import dataclasses
import shutil

import pytest

from tinydsm.toolchain.native import module_for
from tinydsm.toolchain.verify import lockstep
from tinydsm.experiments.verify_cases import CASES

pytestmark = pytest.mark.skipif(shutil.which("g++") is None, reason="g++ is not installed (scripts/toolchain)")

MINUTES = 2.0


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_python_and_cpp_are_identical_step_for_step(case):
    robot = case.robot()
    events = tuple(dataclasses.replace(e, at_ms=e.at_ms * MINUTES // case.minutes) for e in case.events)
    run = lockstep(robot, 7, min(MINUTES, case.minutes), events, module=module_for(robot))
    assert run.divergence is None, run.divergence.line()
    assert run.steps > 20
