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
            f"a command-line argument's to {SHOWN_ARG_CHARS:,} (its key is the option alone, `--out` or `-o`; "
            "`--file F, line N, packets` names a value in a file);") in TEXT


# an argument is a key that is exactly an option name; a key naming a place in a file is a file's value
@pytest.mark.parametrize("error, key, limit", [(ConfigError, "world.mass_g", SHOWN_CHARS),
                                               (UsageError, "--config", SHOWN_ARG_CHARS),
                                               (UsageError, "-o", SHOWN_ARG_CHARS),
                                               (UsageError, "--file t.jsonl, line 3, packets", SHOWN_CHARS),
                                               (UsageError, "--calibration camera.json: format", SHOWN_CHARS)])
def test_a_long_value_is_shown_to_its_limit(error, key, limit):
    shown = str(error(key, "x" * 5000, "problem")).removeprefix(f"{key} = ").removesuffix(": problem")
    assert len(shown) == limit and shown.endswith("...")
    assert len(str(error(key, "x" * (limit - 2), "problem")).removeprefix(f"{key} = ").removesuffix(": problem")) == limit


def test_a_long_out_path_is_echoed_whole(tmp_path, capsys):
    from tinydsm.cli import main

    out = tmp_path / ("d" * 200) / "robot.toml"  # its folder does not exist
    assert main(["scale", "--skills", "2", "-o", str(out)]) == 2
    assert f"-o = {str(out)!r}: " in capsys.readouterr().err


def test_the_exit_statuses_of_a_stop_are_the_commands():
    from tinydsm.cli.commands.stops import INTERRUPTED, TERMINATED

    assert f"and exit status {INTERRUPTED}, SIGTERM with one line and {TERMINATED};" in TEXT


def test_the_learner_records_are_declared_for_the_shapes_the_text_names():
    from tinydsm.codegen.layouts import LEARNER_SHAPES

    ks = ", ".join(map(str, LEARNER_SHAPES))
    assert f"the generator declares these records for k = {ks} whatever the robot's learners" in TEXT
