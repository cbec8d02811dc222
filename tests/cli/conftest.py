"""Fixtures the command tests share."""

from __future__ import annotations

import pytest

from tests.cli.unprivileged import Nobody


@pytest.fixture(scope="module")
def nobody():
    """The unprivileged user the permission cases run as (tests/cli/unprivileged.py);
    skips, saying why, where there is none."""
    found = Nobody.find()
    if isinstance(found, str):
        pytest.skip(found)
    yield found
    found.clean()
