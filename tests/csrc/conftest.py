"""The built runtime for the equality tests, once per session.

``native`` is the plain cffi module of the built-in robot, built (or taken from the
cache) on first use. When ``TINYDSM_NATIVE_SO`` names a module, that one is loaded
instead: test_sanitized.py runs these tests again in a subprocess on the sanitizer
build that way.
"""

from __future__ import annotations

import os
import shutil

import pytest

from tinydsm.config.robot import load_robot

#: Set by test_sanitized.py for its subprocess: the module to test.
NATIVE_SO = "TINYDSM_NATIVE_SO"


@pytest.fixture(scope="session")
def native():
    from tinydsm.toolchain import native_build

    path = os.environ.get(NATIVE_SO)
    if path:
        return native_build.load_path(path)
    if shutil.which("g++") is None:
        pytest.skip("g++ is not installed (scripts/toolchain installs it)")
    return native_build.load(load_robot())
