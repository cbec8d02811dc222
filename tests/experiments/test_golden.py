"""The golden runs (tests/golden/): every step of five short runs is pinned.

Regenerate after an intended change with ``scripts/golden`` and review the diff.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import tinydsm.model.motivation
from tinydsm.model.fixed import q16_sat
from tinydsm.experiments.golden import CASES, check, record

FOLDER = Path(__file__).parents[1] / "golden"


def golden(name: str) -> dict:
    return json.loads((FOLDER / f"{name}.json").read_text())


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_the_model_makes_the_pinned_decisions_and_leaves_the_pinned_images(case):
    assert check(case, golden(case.name)) is None


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_the_world_still_gives_the_pinned_packets(case):
    assert record(case) == golden(case.name)


def test_the_cases_cover_every_learner_both_policies_and_a_load_change():
    names = {c.name for c in CASES}
    assert {"sa_compact", "q_compact", "random_compact", "sa_paper"} <= names
    assert any(c.events for c in CASES)
    for c in CASES:
        assert len(golden(c.name)["steps"]) >= 60


def test_a_one_unit_change_in_a_rounding_is_caught(monkeypatch):
    # the scheduler's products rounded one unit (2^-16) high: novelty drifts by an ulp a step
    monkeypatch.setattr(tinydsm.model.motivation, "q16_mul", lambda a, b: q16_sat(((a * b + (1 << 15)) >> 16) + 1))
    found = [check(c, golden(c.name)) for c in CASES]
    assert all(found), found
    assert all("step" in f for f in found)
