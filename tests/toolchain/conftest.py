"""The target image and its emulator, once per session, and the host build beside them.

``target_build`` is the bare test image of the built-in robot (cached in build/target/);
``target`` is one unicorn Target loaded from it, shared by the tests (each call starts from
fresh registers; a test that keeps state in target SRAM allocates it and releases it, see
``scratch``).
"""

from __future__ import annotations

import pytest

from tests.csrc.conftest import native  # noqa: F401  (the host build, for the three-way checks)
from tinydsm.config.robot import load_robot


@pytest.fixture(scope="session")
def target_build():
    from tinydsm.toolchain import target_build as tb

    if not tb.available():
        pytest.skip(f"{tb.CXX} is not installed (scripts/toolchain installs it)")
    return tb.build(load_robot())


@pytest.fixture(scope="session")
def target(target_build):
    from tinydsm.toolchain.target import Target

    return Target(target_build.elf)
