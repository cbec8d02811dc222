"""The figures the docs quote for the link: the README's wiring and settings (from the
firmware's own context) and docs/link.md's accuracy tables (from the bench)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tinydsm.codegen.pico import firmware_context
from tinydsm.config.robot import load_robot

from tests.bench_module import load_bench

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text()
LINK_MD = (ROOT / "docs" / "link.md").read_text()


def _section(text: str, heading: str) -> str:
    start = text.index(heading)
    end = text.find("\n## ", start + len(heading))
    return text[start:end]


def test_the_readme_names_every_wire_and_setting_the_firmware_s_readme_does():
    c = firmware_context(load_robot())
    section = _section(README, "## With a real robot")
    rows = []
    for m in c["motors"]:
        rows += [f"| motor `{m['name']}` PWM (duty) | {m['pwm']} |",
                 f"| motor `{m['name']}` direction (high: negative force) | {m['dir']} |"]
    rows += [f"| link UART{c['uart']} TX (to the radio's RX) | {c['uart_tx']} |",
             f"| link UART{c['uart']} RX (from the radio's TX) | {c['uart_rx']} |",
             f"| link baud (8N1), both radios | {c['baud']} |",
             f"| motor PWM frequency | {c['pwm_hz']} Hz (at the default {c['pwm_clock_hz'] // 1_000_000} MHz clk_sys: "
             f"divider {c['pwm_div']}, {c['pwm_top']} duty steps) |",
             f"| link timeout: the motors stop and the step is retried | {c['link_timeout_ms']} ms |",
             f"| hardware watchdog | {c['watchdog_ms']} ms |",
             f"| log | `{c['log']}`: the board's USB serial port, waited for {c['usb_connect_wait_ms']} ms at boot |"]
    for row in rows:
        assert row in section, row
    assert f"waits up to\n   {c['usb_connect_wait_ms']} ms for the host" in section
    for name in ("PICO_SDK_PATH", "PICO_BOARD", "PICO_NO_PICOTOOL", "TINYDSM_WERROR", "BOOTSEL", "RPI-RP2",
                 "picotool load", f"{c['robot']}_firmware.uf2", "tinydsm generate", "tinydsm link calibrate",
                 "tinydsm link --port"):
        assert name in section, name


def _tables(text: str) -> str:
    start = text.index("<!-- bench_aruco:")
    start = text.index("\n", start) + 1
    end = text.index("\n\n![", start)
    return text[start:end]


def test_the_prose_quotes_what_the_accuracy_table_holds():
    world = [r for r in _tables(LINK_MD).splitlines() if "| world marker |" in r]
    assert len(world) == 3
    for r in world:
        pos, head = r.split("|")[5:7]
        assert float(pos.split("/")[2]) <= 0.4 and float(head.split("/")[2]) <= 0.4
    assert "every frame is within 0.4 mm and 0.4°" in LINK_MD
    bias = next(r for r in _tables(LINK_MD).splitlines()  # the second table's rows have two cells
                if r.startswith("| blur 0.7 px, noise 2 |") and r.count("|") == 3)
    opencv, edges = (abs(float(v)) for v in bias.split("|")[2].split("/"))
    assert f"by {opencv:.2f} px at 0.7 px blur" in LINK_MD and f"does not move ({edges:.3f} px)" in LINK_MD


@pytest.mark.slow
def test_the_accuracy_tables_are_the_bench_s():
    """Both tables hold a row of every condition and world frame, in the bench's order, and the
    rows of the sharp and the slightly blurred conditions (whose bias the prose quotes) are the
    bench's, measured again. The heavy blur's rows, the costliest to measure (22 s of the
    three conditions' 36), are held by the prose's bounds above and test_aruco.py's short run."""
    cv2 = pytest.importorskip("cv2", reason="OpenCV (the [camera] extra) is not installed")
    version = re.search(r"measured with\s+OpenCV (\S+?):", LINK_MD).group(1)
    if cv2.__version__ != version:
        pytest.skip(f"docs/link.md was measured with OpenCV {version}; this is {cv2.__version__}")
    bench = load_bench("bench_aruco")
    frames = int(re.search(r"--frames (\d+)", LINK_MD).group(1))
    docs = _tables(LINK_MD).splitlines()
    names = [name for name, _, _ in bench.CONDITIONS]
    cells = [r.split(" | ")[:3] for r in docs if r.startswith("| ") and r.count("|") == 7 and "| condition |" not in r]
    assert cells == [[f"| {n}", mode, str(frames)] for n in names for mode in ("world marker", "first pose")]
    assert [r.split(" | ")[0] for r in docs if r.startswith("| ") and r.count("|") == 3] == [
        "| condition", *(f"| {n}" for n in names)]
    measured = bench.CONDITIONS[:2]
    again = bench.table(frames, conditions=measured)[0]
    heavy = tuple(f"| {n} |" for n in names[2:])
    assert "\n".join(r for r in docs if not r.startswith(heavy)) == again


def test_docs_name_every_way_a_session_ends():
    """docs/link.md's list of summary.json's ``link.end`` values holds every SessionEnded's
    ``end`` (and those ``FirmwareStopped`` is raised with), and no other."""
    from tinydsm.link import session

    src = (ROOT / "tinydsm" / "link" / "session.py").read_text()
    ends = {c.end for c in vars(session).values()
            if isinstance(c, type) and issubclass(c, session.SessionEnded) and c is not session.SessionEnded
            and c is not session.FirmwareStopped}
    ends |= set(re.findall(r'FirmwareStopped\("([a-z-]+)"', src))
    listed = re.search(r"`link\.end` says how the session ended: (.*?); `link\.why`", LINK_MD, re.S).group(1)
    documented = set(re.findall(r"`([a-z-]+)`", listed))
    assert documented == ends | {"time", "ended", "diverged"}
