"""Shared test setup: hypothesis profiles, and no user environment that changes behaviour.

``HYPOTHESIS_PROFILE=ci`` is derandomized (every run draws the same examples)
and prints the reproduction blob on failure; ``dev`` (the default) is quicker;
``sanitized`` is the sanitizer build's rerun of the equality tests.
"""

from __future__ import annotations

import os
import warnings

from hypothesis import settings

# A user's TINYDSM_SCHEDULER would send every sweep of the tests to their cluster (the tests
# that want one set it themselves). Cleared for the session and every subprocess it starts.
# Kept: TINYDSM_CACHE, TINYDSM_NODE and TINYDSM_RP2040JS say only where the build cache and
# the emulator's tools are, and TINYDSM_NATIVE_SO is how test_sanitized.py's rerun picks its
# build (tests/csrc/conftest.py).
for _name in ("TINYDSM_SCHEDULER",):
    os.environ.pop(_name, None)

settings.register_profile("ci", derandomize=True, max_examples=200, deadline=None, print_blob=True)
settings.register_profile("dev", max_examples=50, deadline=None)
# The equality tests' second run, on the sanitizer build (tests/csrc/test_sanitized.py):
# derandomized like ci, with fewer examples, since the plain run already covers equality.
settings.register_profile("sanitized", derandomize=True, max_examples=50, deadline=None, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "dev"))

# On a failing property, hypothesis' pytest plugin imports libcst to suggest an
# @example patch; libcst's import emits a DeprecationWarning (from mypy_extensions),
# which filterwarnings = error turns into an INTERNALERROR that hides the real
# failure. Import it once here, with that warning silenced, so it is cached.
with warnings.catch_warnings():
    warnings.simplefilter("ignore", DeprecationWarning)
    try:
        import libcst  # noqa: F401
    except ImportError:  # pragma: no cover - libcst is optional
        pass
