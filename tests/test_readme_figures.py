"""The figures README.md quotes, each read from the one definition it quotes: the defaults its
table of commands shows, the limits of names, files and parameters, the exit statuses and the
camera's markers. (The wiring and the firmware's settings: tests/link/test_link_docs.py.)"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import pytest

from tinydsm.cli import COMMANDS, build_parser

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
TEXT = " ".join(README.split())


def _parser(command: str) -> argparse.ArgumentParser:
    return next(a for a in build_parser([command])._actions if a.dest == "command").choices[command]


def _default(command: str, option: str):
    return next(a.default for a in _parser(command)._actions if option in a.option_strings)


def _row(command: str) -> str:
    return next(ln for ln in README.splitlines() if ln.startswith(f"| `tinydsm {command} "))


def _shown_defaults(command: str) -> list[tuple[str, str]]:
    """The `[--option VALUE]` pairs of a command's row whose VALUE is a literal, not a placeholder."""
    cell = re.split(r"(?<!\\)\|", _row(command))[1]  # a cell's own bars are escaped: sa\|q\|random
    return re.findall(r"\[(--[a-z-]+) ([0-9][\w.]*)\]", cell)


@pytest.mark.parametrize("command", list(COMMANDS))
def test_the_defaults_the_table_of_commands_shows_are_the_parser_s(command):
    for option, shown in _shown_defaults(command):
        assert shown == f"{_default(command, option):g}", f"tinydsm {command} {option}: README {shown}"


def test_the_table_shows_literal_defaults():
    """The parametrised test above reads something: the rows show a default for most experiment options."""
    assert sum(len(_shown_defaults(c)) for c in COMMANDS) >= 15


def test_scale_s_template_default_is_the_parser_s():
    assert f"[--template {_default('scale', '--template')}]" in _row("scale")


def test_the_prose_of_adapt_and_envelope_quotes_their_defaults():
    from tinydsm.cli.commands.envelope import EARLY_MIN

    grams, at = _default("adapt", "--grams"), _default("adapt", "--at")
    assert f"adds {grams:g} g at {at:g} min and measures the relearning" in _row("adapt")
    assert f"within {EARLY_MIN:g} and {_default('envelope', '--minutes'):g} minutes" in _row("envelope")


def test_sweep_runs_the_six_configurations_the_readme_counts():
    from tinydsm.experiments.paper import IM_CONFIG_NAMES

    words = {6: "six"}
    assert f"the {words[len(IM_CONFIG_NAMES)]} IM configurations of the paper's Table III" in _row("sweep")
    assert _default("sweep", "--configs").split(",") == list(IM_CONFIG_NAMES)


def test_the_rp2040_s_sram_is_the_budget_s():
    from tinydsm.model.memory.requests import MemoryConfig

    assert f"{MemoryConfig().sram_bytes // 1024} KB SRAM" in TEXT


def test_the_name_rule_quotes_the_length_limit():
    from tinydsm.config.naming import MAX_NAME_LEN

    assert f"`-` and `_`, at most {MAX_NAME_LEN} characters" in TEXT


def test_the_file_limits_are_the_readers():
    from tinydsm.cli.commands.budget import MAX_TRACE_BYTES
    from tinydsm.config.files import MAX_DEPTH, NAME_MAX
    from tinydsm.config.tables import MAX_CONFIG_BYTES
    from tinydsm.plan.diff import MAX_REPORT_BYTES

    mib = 1 << 20
    assert (f"a config {MAX_CONFIG_BYTES // mib} MiB, which `scale` never exceeds, an image the config's size, "
            f"a report {MAX_REPORT_BYTES // mib} MiB, a trace {MAX_TRACE_BYTES // mib} MiB") in TEXT
    assert (f"a document nested more than {MAX_DEPTH} levels, a number of more than "
            f"{sys.get_int_max_str_digits():,} digits or a path component over {NAME_MAX} bytes") in TEXT


def test_the_parameter_limits_are_the_config_s():
    from tinydsm.cli.commands.budget import MAX_BUDGET
    from tinydsm.config.experiment import MAX_MINUTES, MAX_PAYLOAD_G
    from tinydsm.config.robot import MEMORY_INT_MAX

    assert f"a run at most {MAX_MINUTES:g} simulated minutes (a day)" in TEXT and MAX_MINUTES == 24 * 60
    assert f"the payloads at most {MAX_PAYLOAD_G / 1000:g} kg in all" in TEXT
    assert "`[memory]` sizes and `--budget` at most 2^32 − 1" in TEXT
    assert MAX_BUDGET == (1 << 32) - 1 and max(MEMORY_INT_MAX.values()) == (1 << 32) - 1


def test_the_exit_statuses_of_a_stop_are_the_commands():
    from tinydsm.cli.commands.stops import INTERRUPTED, TERMINATED

    assert f"one line (`tinydsm sweep: interrupted; nothing written`) and exit status {INTERRUPTED}" in TEXT
    assert f"the same way, with `terminated` and {TERMINATED}." in TEXT


def test_the_markers_are_link_s_defaults():
    assert (f"(`{_default('link', '--dictionary')}` id {_default('link', '--marker-id')}, "
            f"{_default('link', '--marker-mm'):g} mm)") in TEXT
    assert f"a world marker (id 1, {_default('link', '--world-marker-mm'):g} mm)" in TEXT
    assert "--world-marker-id 1" in TEXT  # the id the command line gives it (no default)


def test_the_naming_rule_s_examples_are_the_rule_s():
    """The names the README gives for the rule: one's C identifier, three refused, two that collide."""
    from tinydsm.config.naming import c_identifier, c_identifiers
    from tinydsm.model.errors import ConfigError

    m = re.search(r"\(`([\w-]+)` becomes `(\w+)`\), so a name whose identifier would be a C keyword or "
                  r"reserved \(`([\w-]+)`, `([\w-]+)`, `([\w-]+)`\) is refused, and so are two skills whose "
                  r"identifiers are equal \(`([\w-]+)` and `([\w-]+)`\)", TEXT)
    assert m, "README.md no longer gives the naming rule's examples"
    name, ident, *refused, a, b = m.groups()
    assert c_identifier("name", name) == ident
    for bad in refused:
        with pytest.raises(ConfigError):
            c_identifier("name", bad)
    with pytest.raises(ConfigError, match="gives the C identifier"):
        c_identifiers([("skills[0].name", a), ("skills[1].name", b)])
