"""--help is plain text for a terminal: no RST markup, no LaTeX label in place of a reference."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from tinydsm.cli import COMMANDS, main
from tinydsm.experiments.paper import IM_CONFIG_NAMES

ROOT = Path(__file__).resolve().parents[2]


def _help(capsys, *argv: str) -> str:
    with pytest.raises(SystemExit):
        main([*argv, "--help"])
    return capsys.readouterr().out


@pytest.mark.parametrize("argv", [[]] + [[c] for c in COMMANDS])
def test_help_has_no_markup_and_no_latex_labels(argv, capsys):
    text = _help(capsys, *argv)
    assert "``" not in text and "$" not in text and "\\" not in text
    assert not re.search(r"(Table|Fig\.) [a-z]+_[a-z_]+", text), text  # e.g. "Table im_configs"


def test_sweep_help_lists_the_six_configurations(capsys):
    text = " ".join(_help(capsys, "sweep").split())
    assert all(name in text for name in IM_CONFIG_NAMES)


@pytest.mark.parametrize("command", [c for c in COMMANDS if c != "budget"])
def test_help_says_what_ctrl_c_leaves(command, capsys):
    text = " ".join(_help(capsys, command).split())
    assert "exit status 130 (SIGTERM: 143, the same way), and writes nothing" in text


def test_scale_help_speaks_of_the_file_it_writes_not_of_a_folder(capsys):
    text = " ".join(_help(capsys, "scale").split())
    assert "the -o file is left as it was" in text and "folder" not in text


def test_scale_help_names_every_kind_of_skill_it_copies(capsys):
    """--template takes a skill of any kind scale can copy, a written one too (docs/skills.md)."""
    from tinydsm.model.templates import TEMPLATES

    text = " ".join(_help(capsys, "scale").split())
    named = "atomic, move, sequence or written skill"
    assert named in text
    assert {kind.split("_")[0] for kind in TEMPLATES} | {"written"} == set(named.replace(",", "").split()) - {"or", "skill"}



@pytest.mark.parametrize(("argv", "absent"), [
    (["--help"], ("matplotlib", "numpy", "pymunk", "unicorn", "cffi")),
    (["budget"], ("matplotlib", "pymunk", "unicorn")),
    (["verify", "--help"], ("matplotlib", "unicorn", "cffi")),
    (["generate", "--help"], ("matplotlib", "pymunk", "unicorn")),
    (["run", "--help"], ("matplotlib", "unicorn")),
    # their defaults are the dataclasses' (tests/cli/test_defaults.py), read from modules that import none of these
    (["link", "--help"], ("numpy", "pymunk", "serial", "cv2", "matplotlib", "unicorn")),
    (["link", "calibrate", "--help"], ("numpy", "pymunk", "serial", "cv2", "matplotlib", "unicorn")),
    (["hil", "--help"], ("numpy", "pymunk", "serial", "matplotlib", "unicorn")),
])
def test_a_command_imports_only_what_it_uses(argv, absent):
    code = ("import sys\nfrom tinydsm.cli import main\ntry:\n    main(sys.argv[1:])\nexcept SystemExit:\n    pass\n"
            f"print('loaded:', *(m for m in {absent!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code, *argv], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.splitlines()[-1] == "loaded:", out.stdout


#: The README rows that show only some options: link's documents two commands (link, link calibrate)
#: in one row, and hil's the options docs/hil.md explains.
_README_SHOWS_SOME = {"link", "hil"}


def _readme_rows() -> dict[str, str]:
    """The command cell of each row of the README's table of commands, by command."""
    rows = {}
    for line in (ROOT / "README.md").read_text().splitlines():
        cells = re.split(r"(?<!\\)\|", line)  # a cell's own bars are escaped: sa\|q\|random
        m = re.match(r" `tinydsm (\w+)", cells[1]) if len(cells) > 2 else None
        if m:
            rows[m.group(1)] = cells[1]
    return rows


@pytest.mark.parametrize("command", list(COMMANDS))
def test_the_readme_table_shows_the_options_the_command_has(command):
    from tinydsm.cli import build_parser

    rows = _readme_rows()
    assert command in rows, f"the README's table has no row for {command}"
    sub = next(a for a in build_parser([command])._actions if a.dest == "command").choices[command]
    has = {a.option_strings[-1] for a in sub._actions if a.option_strings and a.option_strings[-1] != "--help"}
    shown = set(re.findall(r"(?<![\w-])--[a-z][a-z-]*", rows[command]))
    if re.search(r"(?<![\w-])-o ", rows[command]):  # scale, generate: -o FILE, i.e. --out
        shown.add("--out")
    if command != "link":  # link's row also shows `link calibrate`'s options
        assert shown <= has, f"the README shows options {command} does not have: {sorted(shown - has)}"
    if command not in _README_SHOWS_SOME:
        assert has <= shown, f"the README's row of {command} lacks {sorted(has - shown)}"


@pytest.mark.parametrize("argv, prog", [(["run", "--bogus"], "tinydsm run"), (["budget", "--json", "x"], "tinydsm budget"),
                                        (["--bogus"], "tinydsm")])
def test_an_unknown_argument_is_named_by_the_command_it_was_given_to(argv, prog, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert e.value.code == 2 and len(err) == 1 and err[0].startswith(f"{prog}: error: unrecognized arguments: ")


@pytest.mark.parametrize("argv, unknown", [(["link", "--learner", "sa"], "--learner sa"), (["link", "sa"], "sa"),
                                           (["link", "calibrate", "sa"], "sa")])
def test_a_word_that_names_no_subcommand_is_an_unrecognized_argument(argv, unknown, capsys):
    """Not argparse's "argument calibrate: invalid choice: 'sa'", which blames calibrate for the
    value of an unknown option or a stray word; a mistyped command keeps its list of commands."""
    with pytest.raises(SystemExit) as e:
        main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert e.value.code == 2 and err == [f"tinydsm link: error: unrecognized arguments: {unknown}"], err
    with pytest.raises(SystemExit) as e:
        main(["lnik"])
    assert e.value.code == 2 and "invalid choice: 'lnik' (choose from 'run', " in capsys.readouterr().err


@pytest.mark.parametrize("unit, shown", [("runs", "10/18 runs"), ("views", "10/18 views"), ("min", "10.0/18.0 min")])
def test_a_progress_bar_counts_runs_whole_and_minutes_to_a_tenth(unit, shown):
    from tqdm import tqdm

    from tinydsm.cli.commands.common import bar_format

    assert shown in tqdm.format_meter(10, 18, 1.0, bar_format=bar_format(unit), unit=unit)


@pytest.mark.parametrize("command, runs", [("learners", "one run of each learner per seed"),
                                           ("sweep", "one run of each IM configuration per seed"),
                                           ("envelope", "one run of each setting per seed"),
                                           ("adapt", "seeds, one run each")])
def test_seeds_says_what_each_seed_runs(command, runs, capsys):
    """--seeds counts seeds: an envelope group holds several settings, each run on every seed."""
    text = " ".join(_help(capsys, command).split())
    assert f"--seeds N seeds, {runs.removeprefix('seeds, ')}" in text, text


def _value_options():
    """(command, option, action) of every option that takes a value, of every command and subcommand."""
    import argparse

    from tinydsm.cli import build_parser

    def walk(name, parser):
        for a in parser._actions:
            if isinstance(a, argparse._SubParsersAction):
                for sub_name, sub in a.choices.items():
                    yield from walk(f"{name} {sub_name}".strip(), sub)
            elif a.option_strings and a.nargs != 0:
                yield name, a.option_strings[-1], a

    return list(walk("", build_parser()))


#: Options whose absence is not "nothing" but a value the help must name (the config's, say).
_MEANS_A_DEFAULT = {("verify", "--im-config"), ("verify", "--policy"), ("budget", "--policy"), ("run", "--seed"),
                    ("hil", "--seed"), ("hil", "--minutes"), ("run", "--minutes"), ("link", "--rate")}


def test_every_option_with_a_default_states_it_in_its_help():
    """A value taken when the option is not given is said in --help: an option with a default
    (--link-faults 0, link's --seed 1), and one whose absence means the config's value."""
    missing = [f"{command} {option}" for command, option, a in _value_options()
               if (a.default is not None or (command, option) in _MEANS_A_DEFAULT) and "default" not in (a.help or "")]
    assert not missing, f"--help states no default for {missing}"


def test_every_seed_option_states_its_range():
    seeds = [(c, o, a) for c, o, a in _value_options() if o == "--seed"]
    assert {c for c, _, _ in seeds} >= {"run", "square", "hil", "link"}
    assert all("0 to 2**64 - 1" in a.help for _, _, a in seeds), [(c, a.help) for c, _, a in seeds]


@pytest.mark.parametrize("argv, unknown", [(["verify", "--seed", "3"], "--seed 3"), (["learners", "--seed", "2"], "--seed 2"),
                                           (["run", "--min", "5"], "--min 5"), (["sweep", "--first", "4"], "--first 4")])
def test_an_option_is_taken_by_its_whole_name_only(argv, unknown, capsys):
    """argparse would take a prefix for the option it abbreviates: `verify --seed 3` as
    --seeds 3, three seeds where seed 3 was meant. Refused instead, naming it."""
    with pytest.raises(SystemExit) as e:
        main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert e.value.code == 2 and err == [f"tinydsm {argv[0]}: error: unrecognized arguments: {unknown}"], err


def test_a_value_that_starts_with_a_minus_sign_is_a_value():
    """argparse takes "-5,0,-90" for an option ("expected one argument"): a marker at x = -5 mm
    could not be given but as --world-marker-at=-5,0,-90. A negative number, one in e-notation
    and a list of numbers whose first is negative are values; a word after a minus is not."""
    from tinydsm.cli import build_parser

    parser = build_parser(["link", "hil", "run"])
    sub = next(a for a in parser._actions if a.dest == "command").choices
    assert sub["link"].parse_args(["--world-marker-at", "-5,0,-90"]).world_marker_at == "-5,0,-90"
    assert sub["hil"].parse_args(["--link-silence", "-1.5,2"]).link_silence == "-1.5,2"
    assert sub["run"].parse_args(["--minutes", "-1e-3"]).minutes == -0.001
    with pytest.raises(SystemExit):
        sub["run"].parse_args(["--minutes", "-x"])
