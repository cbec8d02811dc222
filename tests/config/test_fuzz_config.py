"""Fuzzing the built-in config: every mutation is a robot (exit 0 and a result) or one line,
exit 2, naming the key; never a traceback, a hang or a file written for a refused input.

The mutations are enumerated, not drawn, so the suite replays the same cases: each leaf
key deleted, given the wrong type, out of range, not finite or too large for the machine;
each name hyphenated, reserved or no identifier at all; each [world] and [memory] field
pushed beyond its bounds; the file in other encodings, truncated, with duplicate tables, a
KG cycle and unknown references, nested 50,000 levels deep, a number of 5,000 digits; and
paths that are no config file (a FIFO, /dev/zero, a folder, a component over 255 bytes).
The skill language's tables are fuzzed alike on the written millirobot
(examples/millirobot-written.toml), and the [pins] of a body with an LED and a brightness
sensor (tests/codegen/led-robot.toml, and the millirobot with both) through generate too. Each case runs ``tinydsm budget`` and a 0.05-minute ``tinydsm run`` in-process under a
time limit.
"""

from __future__ import annotations

import copy
import math
import os
import re
import signal
import tomllib
from dataclasses import fields
from pathlib import Path
from typing import Any, Iterator

import pytest

from tinydsm.config.world import BOUNDS, WorldParams
from tinydsm.cli import main
from tinydsm.cli.commands.common import RESULTS_MANIFEST
from tinydsm.config.robot import MEMORY_INT_MAX

from tests.test_cli_errors import BUILTIN, BUILTIN_TEXT, to_toml

SECONDS = 20  #: per command; a hang fails the case, not the suite
#: A key path as the errors spell it: --config, name, im.beta, skills[2].requires[0], kg.sensors.pose.
_KEY = re.compile(r"^tinydsm (budget|run): error: (--[a-z-]+|[A-Za-z_][\w-]*(\[\d+\])?(\.[A-Za-z_-][\w-]*(\[\d+\])?)*)"
                  r"( = .+)?: \S")


def _walk(d: Any, path: str = "", acc: tuple = ()) -> Iterator[tuple[str, tuple, Any]]:
    """Every leaf with its full access path (keys and list indices)."""
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _walk(v, f"{path}.{k}" if path else k, acc + (k,))
    elif isinstance(d, list) and d and isinstance(d[0], dict):
        for i, v in enumerate(d):
            yield from _walk(v, f"{path}[{i}]", acc + (i,))
    else:
        yield path, acc, d


def _set(d: dict, acc: tuple, value: Any) -> None:
    for a in acc[:-1]:
        d = d.setdefault(a, {}) if isinstance(d, dict) else d[a]
    if value is _DELETE:
        del d[acc[-1]]
    else:
        d[acc[-1]] = value


_DELETE = object()
HUGE = 2**70


def _doc_cases() -> list[tuple[str, str | None, Any]]:
    """(case id, the key the refusal must name or None, mutated document)."""
    cases = []

    def add(cid: str, key: str | None, acc: tuple, value: Any) -> None:
        d = copy.deepcopy(BUILTIN)
        _set(d, acc, value)
        cases.append((cid, key, d))

    for key, acc, v in _walk(BUILTIN):
        add(f"delete {key}", None, acc, _DELETE)
        add(f"{key} wrong type", key, acc, {"a": 1} if isinstance(v, list) else [1])
        if isinstance(v, bool):
            add(f"{key} = 1", key, acc, 1)
        elif isinstance(v, (int, float)):
            for bad in (-1.0, 0, 1e308, math.inf, -math.inf, math.nan, HUGE, -HUGE, 1e-300):
                add(f"{key} = {bad!r}", key, acc, bad)  # in range, or refused naming it
        elif isinstance(v, str):
            for bad in ("", "x" * 300, "bad name", "\u202eRLO", f"{v}-x", "x--y"):
                add(f"{key} = {bad[:12]!r}", None, acc, bad)
        elif isinstance(v, list):
            add(f"{key} = []", None, acc, [])
            add(f"{key} unknown reference", None, acc, list(v) + ["nowhere"])
            add(f"{key} duplicate", None, acc, list(v) + list(v[:1]) if v else ["pose", "pose"])
    for f in fields(WorldParams):
        lo, _, hi = BOUNDS[f.name]
        # beyond the bounds (refused), and at them (a robot, or refused naming the key)
        for bad in (hi * 10 + 1, lo - 1, HUGE, math.nan, "1", lo + 1e-300, hi):
            add(f"world.{f.name} = {bad!r}", f"world.{f.name}", ("world", f.name), bad)
    for k, hi in MEMORY_INT_MAX.items():
        for bad in (hi + 1, HUGE, -1, 3):
            add(f"memory.{k} = {bad}", None, ("memory", k), bad)
    # KG structure: a cycle, a self-reference, an unknown step, a duplicate skill name
    add("cycle", None, ("skills", 0, "requires"), ["MS"])  # named where it closes
    add("self reference", "skills[2].requires", ("skills", 2, "requires"), ["ML"])
    add("unknown step", "skills[4].steps", ("skills", 4, "steps"), ["ML", "FLY"])
    add("duplicate skill name", None, ("skills", 1, "name"), "AML")
    add("33 skills", "skills", ("skills",), [copy.deepcopy(BUILTIN["skills"][0]) for _ in range(33)])
    # names a person chooses: every name hyphenated (a robot), two whose C identifiers are equal
    # (a robot to the model: only generate refuses them), nesting at and past the bound
    cases.append(("every name hyphenated", None, _renamed(BUILTIN, HYPHENATED)))
    add("skills ML-1 and ML_1", None, ("skills",), BUILTIN["skills"] + [
        dict(copy.deepcopy(BUILTIN["skills"][2]), name=n) for n in ("ML-1", "ML_1")])
    add("value nested 4 deep", "im.beta", ("im", "beta"), [[[[0.1]]]])
    nested: Any = 0.1
    for _ in range(40):
        nested = [nested]
    add("value nested 41 deep", "--config", ("im", "beta"), nested)
    return cases


#: Every name of the built-in robot, hyphenated (its KG types stay: they are the KG's words).
HYPHENATED = {"millirobot": "milli-robot", "AML": "atomic-ml", "AMA": "atomic-ma", "ML": "move-linear",
              "MA": "move-angular", "MS": "move-square", "pose": "pose-cam", "m1": "motor-1", "m2": "motor-2"}


def _renamed(d: Any, names: dict[str, str], path: str = "") -> Any:
    """``d`` with every name in ``names`` replaced: values, list items and the KG's keys."""
    if isinstance(d, dict):
        entity = path in ("kg.sensors", "kg.actuators")  # name = "type": rename the key only
        return {names.get(k, k) if entity or path == "pins" else k:
                v if entity else _renamed(v, names, f"{path}.{k}" if path else k) for k, v in d.items()}
    if isinstance(d, list):
        return [_renamed(v, names, path) for v in d]
    return names.get(d, d) if isinstance(d, str) else d


def _text_cases() -> list[tuple[str, bytes]]:
    """Whole files: encodings, truncations, duplicate tables."""
    raw = BUILTIN_TEXT.encode()
    cases = [("utf-16", BUILTIN_TEXT.encode("utf-16")), ("utf-16-le", BUILTIN_TEXT.encode("utf-16-le")),
             ("latin-1 byte", raw.replace(b"millirobot", b"millirob\xf6t", 1)), ("nul bytes", b"\x00" * 64),
             ("junk", bytes((i * 7919) % 256 for i in range(2048))), ("utf-8 bom", b"\xef\xbb\xbf" + raw),
             ("duplicate [sas]", raw + b'\n[sas]\nsensors = ["pose"]\nactuators = []\n'),
             ("duplicate [im]", raw.replace(b"[learner]", b"[im]\nbeta = 0.2\n\n[learner]")),
             ("duplicate key", raw.replace(b'name = "millirobot"', b'name = "millirobot"\nname = "again"')),
             ("empty", b""), ("comments only", b"# nothing\n# at all\n")]
    for frac in range(1, 20):
        cut = len(raw) * frac // 20
        cases.append((f"truncated at {frac * 5} %", raw[:cut]))
    for depth in (33, 50_000):  # past the nesting bound; 50,000 levels overflowed the parser's stack
        cases += [(f"array nested {depth} deep", b"x = " + b"[" * depth + b"]" * depth + b"\n"),
                  (f"inline table nested {depth} deep", b"x = " + b"{a = " * depth + b"1" + b"}" * depth + b"\n"),
                  (f"dotted key {depth} long", b".".join([b"a"] * depth) + b" = 1\n"),
                  (f"table header {depth} long", raw + b"\n[" + b".".join([b"a"] * depth) + b"]\n")]
    cases.append(("number of 5,000 digits", raw.replace(b"N_init = 50.0", b"N_init = " + b"9" * 5000)))
    return cases


class _Hang(BaseException):
    pass


def _limited(argv: list[str]) -> int:
    def hang(*_: Any) -> None:
        raise _Hang(f"{' '.join(argv[:1])} ran longer than {SECONDS} s")

    old = signal.signal(signal.SIGALRM, hang)
    signal.alarm(SECONDS)
    try:
        return main(argv)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def _check(path: Path, tmp_path: Path, capsys, must_name: str | None, *, run: bool = True) -> None:
    out = tmp_path / "out"
    rcs = []
    for argv in (["budget", "--config", str(path)],
                 ["run", "--minutes", "0.05", "--config", str(path), "--out", str(out)])[:2 if run else 1]:
        rc = _limited(argv)
        stdout, err = capsys.readouterr()
        assert "Traceback" not in err
        assert rc in (0, 2), (argv[0], rc, err)
        if rc == 2:
            assert len(err.splitlines()) == 1, err
            m = _KEY.match(err)
            assert m, err
            if must_name is not None:
                assert m.group(2) == must_name, (must_name, err)
        else:
            assert err == "" or argv[0] == "budget", err
        rcs.append(rc)
        if argv[0] == "run":
            if rc == 2:
                assert not out.exists()
            elif "no masterable skills" not in stdout:
                assert sorted(p.name for p in out.iterdir()) == [RESULTS_MANIFEST, "development.png", "image.bin",
                                                                 "summary.json", "trace.jsonl"]
    # budget refuses over-budget plans with 2 after its report; the config itself is read alike
    assert rcs[-1] == 2 or rcs[0] in (0, 2)


@pytest.fixture(autouse=True)
def _no_drawing(monkeypatch):
    """The run's figure is written as an empty file: drawing it costs more than the run, and
    tests/cli/test_plots.py checks the drawing. Everything else runs as the CLI does."""
    monkeypatch.setattr("tinydsm.cli.commands.run.plot_development", lambda rows, names, path, *a, **k: path.touch())


DOC_CASES = _doc_cases()
TEXT_CASES = _text_cases()


@pytest.mark.parametrize("cid", [c[0] for c in DOC_CASES])
def test_mutated_document(cid, tmp_path, capsys):
    _, must_name, doc = next(c for c in DOC_CASES if c[0] == cid)
    path = tmp_path / "robot.toml"
    path.write_text(to_toml(doc))
    _check(path, tmp_path, capsys, must_name)


@pytest.mark.parametrize("cid", [c[0] for c in TEXT_CASES])
def test_mutated_file(cid, tmp_path, capsys):
    data = next(c[1] for c in TEXT_CASES if c[0] == cid)
    path = tmp_path / "robot.toml"
    path.write_bytes(data)
    _check(path, tmp_path, capsys, None)


def _special_paths(tmp_path: Path) -> dict[str, Path]:
    """Paths that are no config file: a FIFO (its open or read blocked forever), devices (an
    endless read), a folder, a link to /dev/zero, a component over 255 bytes."""
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    (tmp_path / "zero.toml").symlink_to("/dev/zero")
    return {"fifo": fifo, "/dev/zero": Path("/dev/zero"), "/dev/null": Path("/dev/null"),
            "/dev/urandom": Path("/dev/urandom"), "folder": tmp_path, "link to /dev/zero": tmp_path / "zero.toml",
            "component of 256 bytes": tmp_path / ("x" * 256) / "robot.toml",
            "file name of 256 bytes": tmp_path / ("x" * 251 + ".toml")}


SPECIAL = ("fifo", "/dev/zero", "/dev/null", "/dev/urandom", "folder", "link to /dev/zero",
           "component of 256 bytes", "file name of 256 bytes")


@pytest.mark.parametrize("kind", SPECIAL)
def test_a_path_that_is_no_config_file(kind, tmp_path, capsys):
    _check(_special_paths(tmp_path)[kind], tmp_path, capsys, "--config")


def test_the_hyphenated_robot_is_a_robot(tmp_path, capsys):
    path = tmp_path / "robot.toml"
    path.write_text(to_toml(_renamed(BUILTIN, HYPHENATED)))
    assert main(["budget", "--config", str(path)]) == 0
    assert "milli-robot" in capsys.readouterr().out


def test_the_enumeration_covers_every_kind_of_mutation():
    ids = " ".join(c[0] for c in DOC_CASES) + " " + " ".join(c[0] for c in TEXT_CASES) + " " + " ".join(SPECIAL)
    for kind in ("delete", "wrong type", "inf", "nan", str(HUGE), "truncated", "utf-16", "duplicate",
                 "cycle", "unknown reference", "world.", "memory.", "hyphenated", "nested 50000 deep",
                 "dotted key", "fifo", "/dev/zero", "256 bytes", "-x'"):
        assert kind in ids, kind
    assert len(DOC_CASES) + len(TEXT_CASES) > 300


#: The millirobot written in the skill language (examples/millirobot-written.toml): its new tables.
WRITTEN_DOC = tomllib.loads((Path(__file__).resolve().parents[2] / "examples" / "millirobot-written.toml").read_text())


def _written_cases() -> list[tuple[str, Any]]:
    """Each leaf of a written atomic, move and sequence skill deleted, of the wrong type, or
    given a term or number that is malformed, unknown, unbounded or beyond Q16.16."""
    cases = []
    for key, acc, v in _walk({"skills": WRITTEN_DOC["skills"]}):
        if acc[1] not in (0, 2, 4) or acc[2] == "name":
            continue
        bads: list[Any] = [_DELETE, {"a": 1} if isinstance(v, list) else [1]]
        if isinstance(v, str):
            bads += ["", "dx * dy", "dx << 31", "nowhere", "AML.nothing", "max(dx,", "1e9"]
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            bads += [-1, HUGE, math.nan, 1e308, 0.3]
        elif isinstance(v, list):
            bads += [[], list(v) + ["dx << 30"], list(v)[:1]]
        for bad in bads:
            d = copy.deepcopy(WRITTEN_DOC)
            _set(d, acc, bad)
            cases.append((f"{key} = {'deleted' if bad is _DELETE else repr(bad)[:20]}", d))
    return cases


WRITTEN_CASES = _written_cases()


@pytest.mark.parametrize("cid", [c[0] for c in WRITTEN_CASES])
def test_mutated_written_skill(cid, tmp_path, capsys):
    doc = next(c[1] for c in WRITTEN_CASES if c[0] == cid)
    path = tmp_path / "robot.toml"
    path.write_text(to_toml(doc))
    _check(path, tmp_path, capsys, None)


#: A body with an LED on PWM and a brightness sensor on the ADC (tests/codegen/led-robot.toml),
#: and the millirobot with both beside its motors: their [pins] tables.
LED_DOC = tomllib.loads((Path(__file__).resolve().parents[1] / "codegen" / "led-robot.toml").read_text())
MOTORS_LED_DOC = copy.deepcopy(BUILTIN)
MOTORS_LED_DOC["sas"] = dict(BUILTIN["sas"], sensors=["pose", "light"], actuators=["m1", "m2", "led"])
MOTORS_LED_DOC["kg"]["sensors"]["light"] = "brightness"
MOTORS_LED_DOC["kg"]["actuators"]["led"] = "led"
MOTORS_LED_DOC["pins"] = {"m1": {"pwm": 2, "dir": 3}, "m2": {"pwm": 4, "dir": 5}, "led": {"pwm": 6}, "light": {"adc": 26}}
_GENERATE_KEY = re.compile(r"^tinydsm generate: error: (--[a-z-]+|[A-Za-z_][\w-]*(\[\d+\])?(\.[A-Za-z_-][\w-]*)*)"
                           r"( = .+)?: \S")


#: The GPIOs the LED's PWM may not take on each body (the link's 0 and 1; the motors' pins; 18
#: and 20, PWM outputs 1A and 2A, which m1's and m2's GPIO 2 and 4 drive) and the one the
#: brightness sensor then names (GPIO 26, its ADC input).
_LED_REFUSED = {"led": {0, 1}, "motors+led": {0, 1, 2, 3, 4, 5, 18, 20}}


def _pins_cases() -> list[tuple[str, str | None, Any]]:
    """(case id, the key a refusal must name, "ok" for a robot, or None for either; document):
    each [pins] leaf of both bodies deleted, of the wrong type or out of range; every GPIO for
    the LED's PWM and the sensor's ADC input; entries for no actuator, for the link's sensor
    and with unknown keys."""
    cases = []
    for label, doc in (("led", LED_DOC), ("motors+led", MOTORS_LED_DOC)):
        def add(cid: str, expect: str | None, acc: tuple, value: Any) -> None:
            d = copy.deepcopy(doc)
            _set(d, ("pins", *acc), value)
            cases.append((f"{label}: {cid}", expect, d))

        for key, acc, v in _walk({"pins": doc["pins"]}):
            for bad in (_DELETE, [1], "26", -1, 30, HUGE, math.nan, 2.5, True):
                add(f"{key} = {'deleted' if bad is _DELETE else repr(bad)}", None if bad is _DELETE else key, acc[1:], bad)
        for gpio in range(30):
            led = "pins.led.pwm" if gpio in _LED_REFUSED[label] else "pins.light.adc" if gpio == 26 else "ok"
            add(f"pins.led.pwm = {gpio}", led, ("led", "pwm"), gpio)
            add(f"pins.light.adc = {gpio}", "ok" if gpio >= 26 else "pins.light.adc", ("light", "adc"), gpio)
        add("pins.led = 6", "pins.led", ("led",), 6)
        add("pins.led.dir", "pins.led.dir", ("led", "dir"), 7)
        add("pins.light.pwm", "pins.light.pwm", ("light", "pwm"), 7)
        add("pins.nothing", "pins.nothing", ("nothing",), {"pwm": 7})
        if label == "motors+led":
            add("pins.pose", "pins.pose", ("pose",), {"adc": 27})
    return cases


PINS_CASES = _pins_cases()


@pytest.mark.parametrize("cid", [c[0] for c in PINS_CASES])
def test_mutated_pins(cid, tmp_path, capsys):
    """budget and run as every case, and generate too: a robot or one line naming a key."""
    _, expect, doc = next(c for c in PINS_CASES if c[0] == cid)
    path = tmp_path / "robot.toml"
    path.write_text(to_toml(doc))
    _check(path, tmp_path, capsys, None if expect == "ok" else expect)
    out = tmp_path / "fw"
    rc = _limited(["generate", "--config", str(path), "-o", str(out)])
    _, err = capsys.readouterr()
    assert rc in (0, 2) and "Traceback" not in err, (rc, err)
    if rc == 2:
        m = _GENERATE_KEY.match(err)
        assert len(err.splitlines()) == 1 and m, err
        assert expect in (None, m.group(1)), (expect, err)
        assert not out.exists()
    else:
        assert expect in (None, "ok"), (expect, "generated")
        assert (out / "generated" / "dsm_firmware.hpp").is_file()


#: The lighting robot (examples/led-robot.toml): a brightness sensor, a latched LED, LB, the
#: pulses and SOS, and the types' own tables ([types]) a user may add.
LIGHTING_DOC = tomllib.loads((Path(__file__).resolve().parents[2] / "examples" / "led-robot.toml").read_text())
LIGHTING_DOC["types"] = {"sensors": {"thermo": {"source": "adc", "reasoner": "scalar",
                                                "packet": {"c": {"format": "q16", "range": [-40.0, 125.0]}}}},
                         "actuators": {"buzzer": {"hold": "latch", "command": {
                             "tone": {"format": "q16", "range": [0.0, 1.0]},
                             "tau_ms": {"format": "int", "range": [0, 2000]}}}}}


def _lighting_cases() -> list[tuple[str, Any]]:
    """Each leaf of the lighting robot's skills and types deleted, of the wrong type, or given a
    term or number that is malformed, unknown (a motion field on a scalar), unbounded or beyond
    its range; and the bad specs of acceptance: a sequence containing itself, an actuator of an
    undeclared type, a sensor type with no source."""
    cases = []
    for key, acc, v in _walk({"skills": LIGHTING_DOC["skills"], "types": LIGHTING_DOC["types"]}):
        if acc[0] == "skills" and acc[2] == "name":
            continue
        bads: list[Any] = [_DELETE, {"a": 1} if isinstance(v, list) else [1]]
        if isinstance(v, str):
            bads += ["", "dx", "b * db", "b << 4", "LB.nothing", "min(b,", "pulse-ish"]
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            bads += [-1, HUGE, math.nan, 1e308, 9000.0]
        elif isinstance(v, list):
            bads += [[], list(v) + ["b << 8"], list(v)[:1]]
        for bad in bads:
            d = copy.deepcopy(LIGHTING_DOC)
            _set(d, acc, bad)
            cases.append((f"{key} = {'deleted' if bad is _DELETE else repr(bad)[:20]}", d))
    for cid, mutate in (("SOS contains itself", lambda d: d["skills"][4]["steps"].append("SOS")),
                        ("an actuator of an undeclared type", lambda d: d["kg"]["actuators"].update(led="laser")),
                        ("a sensor type with no source", lambda d: d["types"]["sensors"]["thermo"].pop("source")),
                        ("LB learns duty with no range", lambda d: d["skills"][0].pop("learn"))):
        d = copy.deepcopy(LIGHTING_DOC)
        mutate(d)
        cases.append((cid, d))
    return cases


LIGHTING_CASES = _lighting_cases()


@pytest.mark.parametrize("cid", [c[0] for c in LIGHTING_CASES])
def test_mutated_lighting_skill(cid, tmp_path, capsys):
    """Read by ``tinydsm budget`` (a run needs the world's light model, tinydsm/sim)."""
    doc = next(c[1] for c in LIGHTING_CASES if c[0] == cid)
    path = tmp_path / "robot.toml"
    path.write_text(to_toml(doc))
    _check(path, tmp_path, capsys, None, run=False)


def test_the_lighting_robot_loads_with_the_fuzzed_types(tmp_path, capsys):
    path = tmp_path / "robot.toml"
    path.write_text(to_toml(LIGHTING_DOC))
    assert main(["budget", "--config", str(path)]) == 0
    assert "led_robot" in capsys.readouterr().out
