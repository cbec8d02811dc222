"""Shared test setup: hypothesis profiles.

``HYPOTHESIS_PROFILE=ci`` is derandomized (every run draws the same examples)
and prints the reproduction blob on failure; ``dev`` (the default) is quicker.
"""

from __future__ import annotations

import os
import warnings

from hypothesis import settings

settings.register_profile("ci", derandomize=True, max_examples=200, deadline=None, print_blob=True)
settings.register_profile("dev", max_examples=50, deadline=None)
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
