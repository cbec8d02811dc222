"""The figures docs/architecture.md quotes, read from their one definition. (The code spaces:
tests/csrc/test_codes.py; the build times: bench/bench_build.py prints them.)"""

from __future__ import annotations

from pathlib import Path

import pytest

from tinydsm.model.errors import SHOWN_ARG_CHARS, SHOWN_CHARS, ConfigError, UsageError

ROOT = Path(__file__).resolve().parents[1]
TEXT = " ".join((ROOT / "docs" / "architecture.md").read_text().split())


def test_an_error_s_value_is_cut_where_the_text_says():
    assert (f"naming the key and the value (a file's value cut to {SHOWN_CHARS} characters, "
            f"a command-line argument's to {SHOWN_ARG_CHARS:,};") in TEXT


@pytest.mark.parametrize("error, key, limit", [(ConfigError, "world.mass_g", SHOWN_CHARS),
                                               (UsageError, "--config", SHOWN_ARG_CHARS)])
def test_a_long_value_is_shown_to_its_limit(error, key, limit):
    shown = str(error(key, "x" * 5000, "problem")).removeprefix(f"{key} = ").removesuffix(": problem")
    assert len(shown) == limit and shown.endswith("...")
    assert len(str(error(key, "x" * (limit - 2), "problem")).removeprefix(f"{key} = ").removesuffix(": problem")) == limit


def test_the_exit_statuses_of_a_stop_are_the_commands():
    from tinydsm.cli.commands.stops import INTERRUPTED, TERMINATED

    assert f"and exit status {INTERRUPTED}, SIGTERM with one line and {TERMINATED};" in TEXT


def test_the_learner_records_are_declared_for_the_shapes_the_text_names():
    from tinydsm.codegen.layouts import LEARNER_SHAPES

    ks = ", ".join(map(str, LEARNER_SHAPES))
    assert f"the generator declares these records for k = {ks} whatever the robot's learners" in TEXT
