"""Shared test setup: hypothesis profiles.

``HYPOTHESIS_PROFILE=ci`` is derandomized (every run draws the same examples)
and prints the reproduction blob on failure; ``dev`` (the default) is quicker;
``sanitized`` is the sanitizer build's rerun of the equality tests.
"""

from __future__ import annotations

import os
import warnings

from hypothesis import settings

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
