"""The link against the real firmware: ``tinydsm link --source sim --emulator`` over a
pseudo-terminal into the HIL's emulated board (tinydsm/hil/board.py) develops the built-in
robot with the generated Pico SDK firmware, and its trace is ``tinydsm hil``'s of the same
seed: every row byte for byte, once the HIL's ``firmware`` field (what only the emulator
sees: pins, awake time, emulated ns) is dropped (docs/link.md, "Against the real firmware").

The SDK firmware's tests need the Pico SDK (PICO_SDK_PATH), the RP2040 B1 bootrom
(RP2040_BOOTROM) and rp2040js, and skip without them, saying which is missing; the bare test
firmware's (tinydsm/toolchain/testfw/: the same runtime, frame parser and log lines, no SDK) needs
rp2040js and arm-none-eabi-g++ only, so CI runs the same comparison. Builds are cached."""

from __future__ import annotations

import json
import os
import re
import time
from pathlib import Path

import pytest

from tinydsm.hil import bridge
from tinydsm.cli import main
from tinydsm.config.robot import load_robot

ROBOT = load_robot(None)
LINK_MD = (Path(__file__).resolve().parents[2] / "docs" / "link.md").read_text()


def _testfw_available() -> bool:
    from tinydsm.toolchain import testfw

    return testfw.available()
#: The field of a HIL row the link has no counterpart of: the emulator's own measurements.
HIL_ONLY = ("firmware",)


def _missing() -> str | None:
    if not os.environ.get("PICO_SDK_PATH"):
        return "PICO_SDK_PATH is not set: no Pico SDK to build the firmware with (docs/hil.md)"
    if not os.environ.get("RP2040_BOOTROM"):
        return "RP2040_BOOTROM is not set: rp2040js needs the RP2040 B1 bootrom to boot an SDK build (docs/hil.md)"
    return bridge.why_unavailable()


sdk = pytest.mark.skipif(_missing() is not None, reason=_missing() or "")


def hil_rows_as_link(path) -> list[str]:
    """The HIL trace's lines with HIL_ONLY dropped, written as trace.jsonl writes a row."""
    out = []
    for line in path.read_text().splitlines():
        row = json.loads(line)
        for key in HIL_ONLY:
            row.pop(key, None)
        out.append(json.dumps(row, separators=(",", ":")))
    return out


def _both(tmp_path, minutes: float, seed: int = 1, test_firmware: bool = False,
          config: str | None = None) -> tuple[dict, dict, float]:
    """``tinydsm hil`` and ``tinydsm link --source sim --emulator`` of the same firmware and
    seed: their traces (the HIL's as the link writes a row) and summaries, each with its
    wall s (``wall``; the builds are done first, so neither side's counts them)."""
    from tinydsm.toolchain import testfw
    from tinydsm.hil.board import EmulatedBoard
    from tinydsm.toolchain.sdk_build import build

    robot = load_robot(config)
    hil, link = tmp_path / "hil", tmp_path / "link"
    common = ["--minutes", str(minutes), "--seed", str(seed), *(["--config", config] if config else [])]
    if test_firmware:
        elf, rom, entry, fw = testfw.build(robot, seed), None, "vectors", ["--test-firmware"]
    else:
        elf, entry = build(robot, seed), "boot2"
        rom, fw = bridge.load_bootrom(os.environ["RP2040_BOOTROM"]), ["--firmware", str(elf)]
    t0 = time.perf_counter()
    assert main(["hil", *common, *fw, "--model-only", "--out", str(hil)]) == 0
    hil_wall = time.perf_counter() - t0
    t0 = time.perf_counter()
    with EmulatedBoard(elf, robot, rom, entry=entry) as board:
        rc = main(["link", "--port", board.path, "--emulator", board.socket_path, "--source", "sim", *common,
                   "--out", str(link)])
    wall = time.perf_counter() - t0
    assert rc == 0
    return ({"rows": hil_rows_as_link(hil / "trace.jsonl"), "wall": hil_wall,
             **json.loads((hil / "summary.json").read_text())["hil"]},
            {"rows": (link / "trace.jsonl").read_text().splitlines(), "wall": wall,
             **json.loads((link / "summary.json").read_text())["link"]}, wall)


def _documented(test: str) -> tuple[int, int, int]:
    """docs/link.md's table row of ``test`` (its first cell's name, as the table shortens it):
    the rows equal, the steps among them and the link timeouts. The emulated clock makes
    them exact; the wall times beside them are a measurement, printed by the test."""
    for row in LINK_MD.splitlines():
        cells = [c.strip() for c in row.strip("|").split("|")]
        if len(cells) == 7 and cells[0].startswith(f"`{test}`"):
            rows, steps = re.fullmatch(r"(\d+) \((\d+) steps\)", cells[3]).groups()
            return int(rows), int(steps), int(cells[4])
    raise AssertionError(f"docs/link.md has no row for {test}")


def _counts(link: dict) -> tuple[int, int, int]:
    steps = sum('"selected"' in r for r in link["rows"])
    return len(link["rows"]), steps, link["timeouts"]


def _report(capsys, what: str, hil: dict, link: dict) -> None:
    rows, steps, timeouts = _counts(link)
    with capsys.disabled():
        print(f"\n{what}: {rows} rows equal ({steps} steps), {timeouts} link timeouts, link {link['wall']:.1f} s "
              f"wall, the HIL {hil['wall']:.1f} s wall")


def _assert_same(hil: dict, link: dict) -> None:
    first = next((i for i, (a, b) in enumerate(zip(hil["rows"], link["rows"])) if a != b), None)
    assert first is None, f"row {first}: HIL {hil['rows'][first][:400]}\nlink {link['rows'][first][:400]}"
    assert len(link["rows"]) == len(hil["rows"])
    assert link["end"] == "time" and link["frames_rejected"] == 0
    for key in ("frames_sent", "frames_accepted", "timeouts"):
        assert link[key] == hil["link"][key], key


def test_the_board_without_a_bootrom_is_one_line(tmp_path, capsys, monkeypatch):
    from tinydsm.hil.board import main as board

    monkeypatch.delenv("RP2040_BOOTROM", raising=False)
    assert board([]) == 2
    assert capsys.readouterr().err.splitlines() == [
        "python -m tinydsm.hil.board: error: --bootrom: the SDK firmware needs the RP2040 B1 bootrom: give "
        "--bootrom F or set RP2040_BOOTROM"]
    assert board(["--bootrom", str(tmp_path)]) == 2
    assert len(capsys.readouterr().err.splitlines()) == 1


def test_the_board_prints_a_link_command_a_shell_runs_as_is(tmp_path):
    """What python -m tinydsm.hil.board prints is for the user to paste: a config path with a
    space in it must reach tinydsm link whole."""
    import shlex

    from tinydsm.cli import build_parser
    from tinydsm.hil.board import link_command

    config = str(tmp_path / "my robots" / "r.toml")
    words = shlex.split(link_command(config, "/dev/pts/7", "/tmp/b/clock", 3))
    assert words[:2] == ["tinydsm", "link"]
    args, extra = build_parser(["link"]).parse_known_args(words[1:])
    assert not extra and (args.config, args.port, args.emulator, args.source, args.seed) == \
        (config, "/dev/pts/7", "/tmp/b/clock", "sim", 3)
    assert "--config" not in link_command(None, "/dev/pts/7", "/tmp/b/clock", 1)


@pytest.mark.skipif(bridge.why_unavailable() is not None, reason=bridge.why_unavailable() or "")
@pytest.mark.skipif(not _testfw_available(), reason="no arm-none-eabi-g++ for the test firmware (scripts/toolchain)")
def test_link_on_the_emulated_test_firmware_writes_the_hil_trace(tmp_path, capsys):
    """The bare test firmware, half a simulated minute: what CI shows of the comparison."""
    hil, link, wall = _both(tmp_path, 0.5, test_firmware=True)
    _assert_same(hil, link)
    assert hil["identical"] and _counts(link) == _documented("test_link_on_the_emulated_test_firmware_...")
    _report(capsys, "test firmware, 0.5 simulated minutes", hil, link)


@pytest.mark.skipif(bridge.why_unavailable() is not None, reason=bridge.why_unavailable() or "")
@pytest.mark.skipif(not _testfw_available(), reason="no arm-none-eabi-g++ for the test firmware (scripts/toolchain)")
def test_a_board_lost_mid_session_keeps_the_steps_made(tmp_path, capsys, monkeypatch):
    """The emulated board's process killed after step 2: the steps so far are written, one
    line names the cause, exit 1, as for a port lost on a real robot."""
    from tinydsm.hil.board import EmulatedBoard
    from tinydsm.link.session import LinkSession
    from tinydsm.toolchain import testfw

    elf, out = testfw.build(ROBOT, 1), tmp_path / "link"
    with EmulatedBoard(elf, ROBOT, None, entry="vectors") as board:
        on_step = LinkSession._on_step

        def dies_after_step_2(self, line, attempt):
            row = on_step(self, line, attempt)
            if row["step"] == 2:
                board.bridge.process.kill()
                board.bridge.process.wait()
            return row

        monkeypatch.setattr(LinkSession, "_on_step", dies_after_step_2)
        rc = main(["link", "--port", board.path, "--emulator", board.socket_path, "--source", "sim",
                   "--minutes", "0.5", "--seed", "1", "--out", str(out)])
    out_text = capsys.readouterr().out
    assert rc == 1 and "tinydsm link: the emulated board was lost after step 2" in out_text
    link = json.loads((out / "summary.json").read_text())["link"]
    assert link["end"] == "board-lost" and link["why"].startswith("the emulated board was lost after step 2")
    assert [json.loads(r)["step"] for r in (out / "trace.jsonl").read_text().splitlines()] == [0, 1, 2]


@pytest.mark.skipif(bridge.why_unavailable() is not None, reason=bridge.why_unavailable() or "")
@pytest.mark.skipif(not _testfw_available(), reason="no arm-none-eabi-g++ for the test firmware (scripts/toolchain)")
def test_a_core_fault_mid_session_keeps_the_steps_made(tmp_path, capsys, monkeypatch):
    """The emulated core stopping at a fault after step 2 (as rp2040js reports a HardFault):
    the steps so far are written, ``link.end`` "faulted", exit 1."""
    from tinydsm.hil.board import EmulatedBoard
    from tinydsm.link.emulated import BoardClock
    from tinydsm.link.session import LinkSession
    from tinydsm.toolchain import testfw

    elf, out = testfw.build(ROBOT, 1), tmp_path / "link"
    steps, run = [], BoardClock.run
    on_step = LinkSession._on_step
    monkeypatch.setattr(LinkSession, "_on_step", lambda self, *a: steps.append(1) or on_step(self, *a))
    cause = "a BKPT or UDF instruction (code 0) at pc 0x20000100"  # as the board words it (stop_cause)
    monkeypatch.setattr(BoardClock, "run", lambda self, *a: {**run(self, *a), "stop": "fault", "cause": cause}
                        if len(steps) == 3 else run(self, *a))
    with EmulatedBoard(elf, ROBOT, None, entry="vectors") as board:
        rc = main(["link", "--port", board.path, "--emulator", board.socket_path, "--source", "sim",
                   "--minutes", "0.5", "--seed", "1", "--out", str(out)])
    said = next(line for line in capsys.readouterr().out.splitlines() if "emulated core stopped" in line)
    assert rc == 1 and said.startswith("tinydsm link: the emulated core stopped at ") and f"s: {cause} after" in said
    link = json.loads((out / "summary.json").read_text())["link"]
    assert link["end"] == "faulted" and link["why"].endswith("after step 2")
    assert len((out / "trace.jsonl").read_text().splitlines()) == 3


@sdk
@pytest.mark.slow
def test_link_sim_on_the_emulated_board_writes_the_hil_trace_for_2_minutes(tmp_path, capsys):
    hil, link, wall = _both(tmp_path, 2)
    _assert_same(hil, link)
    assert hil["identical"] and _counts(link) == _documented("..._for_2_minutes")
    _report(capsys, "2 simulated minutes", hil, link)


@sdk
@pytest.mark.slow
def test_link_timeouts_are_the_hils_rows_too(tmp_path, capsys):
    """Seed 3's first minute has motions whose push and settle outlast the firmware's link
    timeout: the timeout rows are equal too (if the world changes, pick a seed that has some)."""
    hil, link, wall = _both(tmp_path, 1, seed=3)
    _assert_same(hil, link)
    assert link["timeouts"] > 0 and sum('"link-timeout:' in r for r in link["rows"]) == link["timeouts"]
    assert _counts(link) == _documented("test_link_timeouts_are_the_hils_rows_too")
    _report(capsys, "seed 3, 1 simulated minute", hil, link)


@sdk
@pytest.mark.slow
def test_link_sim_on_the_emulated_board_writes_the_hil_trace_for_15_minutes(tmp_path, capsys):
    """Acceptance: 15 simulated minutes, the link's trace is the HIL's of the same seed."""
    hil, link, wall = _both(tmp_path, 15)
    _assert_same(hil, link)
    assert hil["identical"] and hil["emulated_s"] >= 900
    assert _counts(link) == _documented("..._for_15_minutes")
    # the bench's SA seed 1 of docs/hil.md, as the prose below the table says
    steps, accepted = re.search(r"SA seed 1 of docs/hil.md \(([\d,]+) steps, ([\d,]+) frames accepted\)",
                                LINK_MD.replace("\n", " ")).groups()
    assert (_counts(link)[1], link["frames_accepted"]) == (int(steps.replace(",", "")), int(accepted.replace(",", "")))
    _report(capsys, "15 simulated minutes", hil, link)


@sdk
@pytest.mark.parametrize("config", ["examples/led-robot.toml", "examples/millirobot-led.toml"])
def test_the_lighting_robots_link_on_the_emulated_board_writes_the_hil_trace(tmp_path, capsys, config):
    """The board answers each ADC conversion with the host's world reading and shows the host
    its LEDs' levels: the link's trace is the HIL's, scalar packets included."""
    hil, link, wall = _both(tmp_path, 1, config=config)
    _assert_same(hil, link)
    assert hil["identical"] and len(link["rows"]) > 40
    rows = [json.loads(r) for r in link["rows"]]
    assert sum(len(r.get("scalars", ())) for r in rows) >= 2 * len(rows) // (1 if "led-robot" in config else 4)
    led, both = re.search(r"measured here: (\d+) rows for `led-robot`, (\d+) for `millirobot-led`",
                          LINK_MD.replace("\n", " ")).groups()
    assert len(rows) == int(led if "led-robot" in config else both)
    _report(capsys, f"{config}, 1 simulated minute", hil, link)
