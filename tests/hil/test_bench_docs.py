"""Every row docs/hil.md and docs/target.md quote from bench/bench_hil.py is the row of the
JSON that run wrote (docs/results/hil/bench_hil.json), cell for cell: measured, not typed."""

from __future__ import annotations

import json
from pathlib import Path

from tests.bench_module import load_bench

ROOT = Path(__file__).resolve().parents[2]
RUNS = ROOT / "docs" / "results" / "hil" / "bench_hil.json"
#: The lighting robots' runs (bench_hil.py --configs examples/led-robot.toml,examples/millirobot-led.toml).
LIGHT_RUNS = ROOT / "docs" / "results" / "hil" / "bench_hil_light.json"


def _bench():
    return load_bench("bench_hil")


def _table(doc: str, header: str) -> list[str]:
    lines = (ROOT / "docs" / doc).read_text().splitlines()
    i = next(k for k, line in enumerate(lines) if line.startswith(header))
    rows = []
    for line in lines[i + 2:]:
        if not line.startswith("|"):
            break
        rows.append(line)
    return rows


def test_the_hil_table_is_the_bench_s_runs():
    runs = json.loads(RUNS.read_text())
    assert _table("hil.md", "| run | steps | identical |") == [_bench().run_row(r) for r in runs]
    assert "docs/results/hil/bench_hil.json" in (ROOT / "docs" / "hil.md").read_text()


def test_the_loop_time_table_is_the_bench_s_runs():
    """Its last column, the DSM step alone, is bench_target_step's, not this bench's."""
    runs = json.loads(RUNS.read_text())
    quoted = [row.rsplit(" | ", 1)[0] + " |" for row in _table("target.md", "| learner | skill | steps | awake ms")]
    assert quoted == _bench().loop_rows(runs)
    steps = sum(r["steps"] for r in runs)
    assert f"{steps:,} steps" in (ROOT / "docs" / "target.md").read_text()
    assert f"{steps:,} steps" in (ROOT / "docs" / "hil.md").read_text()


def test_the_lighting_robots_table_is_the_bench_s_runs():
    runs = json.loads(LIGHT_RUNS.read_text())
    assert _table("hil.md", "| robot, run | steps | identical |") == [_bench().light_row(r) for r in runs]
    text = (ROOT / "docs" / "hil.md").read_text()
    assert "docs/results/hil/bench_hil_light.json" in text
    assert f"{sum(r['steps'] for r in runs):,} steps" in text and all(r["identical"] for r in runs)


def test_the_lighting_robots_awake_medians_are_the_bench_s():
    """The medians docs/hil.md quotes for led-robot: every seed's steps of a skill merged per learner."""
    import statistics

    runs = [r for r in json.loads(LIGHT_RUNS.read_text()) if r["robot"] == "led_robot"]
    median = {}
    for lr in ("sa", "q"):
        for skill in ("LB", "SHORT", "LONG", "SOS"):
            median[lr, skill] = statistics.median([v for r in runs if r["learner"] == lr for v in r["awake_ms"][skill]])
    pulses = [median[k] for k in median if k[1] != "SOS"]
    text = " ".join((ROOT / "docs" / "hil.md").read_text().split())
    assert (f"a median of {min(pulses):.3f} to {max(pulses):.3f} ms for LB, SHORT and LONG, and "
            f"{median['sa', 'SOS']:.3f} ms (SA) and {median['q', 'SOS']:.3f} ms (Q) for SOS") in text
    steps = [r["steps"] for r in runs]
    assert f"makes {min(steps):,} to {max(steps):,} steps in 15 minutes" in text


def test_the_loop_time_table_s_dsm_step_is_the_step_table_s():
    """Its last column quotes bench_target_step's sdk medians: the step table's of the same doc."""
    step = {}
    for row in _table("target.md", "| learner | skill | kind | steps | libgcc"):
        cells = [c.strip() for c in row.strip("|").split("|")]
        step[cells[0], cells[1]] = int(cells[5].split(" / ")[1].replace(",", ""))
    assert len(step) == 10
    for row in _table("target.md", "| learner | skill | steps | awake ms"):
        cells = [c.strip() for c in row.strip("|").split("|")]
        cycles, ms = cells[4].split(" → ")
        assert int(cycles.replace(",", "")) == step[cells[0], cells[1]]
        assert ms == f"{step[cells[0], cells[1]] / 125_000:.3f}"  # rp2040js's 125 MHz


def _medians(rows: list[str]) -> dict[tuple[str, str], float]:
    """(learner, skill) -> the awake median of docs/target.md's loop-time rows (or loop_rows')."""
    out = {}
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        out[cells[0], cells[1]] = float(cells[3].split(" / ")[1])
    return out


def test_the_loop_time_prose_is_the_tables():
    """The figures docs/target.md reads off its loop-time table and docs/hil.md's runs, and the
    log lines' cost: against the runs of the firmware whose pose line the SDK's printf formatted,
    and theirs against the runs of the one before, which printed the act and step lines in parts."""
    text = " ".join((ROOT / "docs" / "target.md").read_text().split())
    rows = _table("target.md", "| learner | skill | steps | awake ms")
    awake, dsm, lo, hi = _medians(rows), {}, [], []
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        dsm[cells[0], cells[1]] = float(cells[4].split(" → ")[1])
        lo.append(float(cells[3].split(" / ")[0]))
        hi.append(float(cells[3].split(" / ")[2]))
    share = [dsm[k] / awake[k] * 100 for k in awake]
    assert f"The DSM step is {min(share):.0f} to {max(share):.0f} % of the firmware's loop time" in text
    # MOVE SQUARE against the one-action skills: 7 more actions and readings
    single = [k for k in awake if k[1] != "MS"]
    more = {lr: (awake[lr, "MS"] - sum(awake[k] for k in single if k[0] == lr) / 4,
                 dsm[lr, "MS"] - sum(dsm[k] for k in single if k[0] == lr) / 4) for lr in ("SA", "Q")}
    loop_more = _about([loop for loop, _ in more.values()], ".1f")
    each = _about([(loop - d) / 7 for loop, d in more.values()], ".2f")
    assert (f"costs about {loop_more} ms more, while its DSM step costs only about "
            f"{_about([d for _, d in more.values()], '.1f')} ms more: about {each} ms") in text
    assert f"a step's {min(lo):.1f} to {max(hi):.1f} ms of computing" in text
    asleep = [100 * r["asleep"] for r in json.loads(RUNS.read_text())]
    assert f"the core sleeps {min(asleep):.2f} % to {max(asleep):.2f} % of the time" in text
    # the pose line through the SDK's printf: the runs of the firmware before log_lines.cpp formatted it
    printf_pose = _medians(_bench().loop_rows(json.loads((RUNS.parent / "bench_hil_pose_printf.json").read_text())))
    gain = {k: printf_pose[k] - awake[k] for k in awake}
    one = [abs(gain[k]) for k in single]
    ms = [gain[k] for k in gain if k[1] == "MS"]
    per_line = [(gain[lr, "MS"] - sum(gain[k] for k in single if k[0] == lr) / 4) / 7 * 1000 for lr in ("SA", "Q")]
    assert (f"moved by {max(one):.3f} ms at most either way, and MOVE SQUARE's (nine) were {min(ms):.3f} to "
            f"{max(ms):.3f} ms longer: about {_about(per_line, '.0f')} µs for each of its seven "
            f"extra pose lines") in text
    # the act and step lines in parts, against those same runs (the act and step lines then written at once)
    parts = _medians(_bench().loop_rows(json.loads((RUNS.parent / "bench_hil_lines_in_parts.json").read_text())))
    gain = {k: parts[k] - printf_pose[k] for k in awake}
    one = [gain[k] for k in single]
    ms = [gain[k] for k in gain if k[1] == "MS"]
    assert (f"made the medians {min(one):.3f} to {max(one):.3f} ms longer for the atomic and move skills "
            f"(one act and one step line) and {min(ms):.3f} to {max(ms):.3f} ms longer for MOVE SQUARE") in text


def _about(values: list[float], spec: str) -> str:
    """The figures as the prose rounds them: one, or the lowest to the highest."""
    lo, hi = format(min(values), spec), format(max(values), spec)
    return lo if lo == hi else f"{lo} to {hi}"


def test_the_sdk_tests_docs_hil_counts_are_the_ones_that_skip_without_the_sdk():
    """"The five that run the Pico SDK firmware ... need PICO_SDK_PATH and RP2040_BOOTROM":
    test_hil.py's tests that skip without them."""
    import re

    numbers = {"three": 3, "four": 4, "five": 5, "six": 6, "seven": 7, "eight": 8}
    text = " ".join((ROOT / "docs" / "hil.md").read_text().split())
    (word,) = re.findall(r"The (\w+) that run the Pico SDK firmware", text)
    source = (ROOT / "tests" / "hil" / "test_hil.py").read_text()
    assert source.count('reason="PICO_SDK_PATH and RP2040_BOOTROM are not both set') == numbers[word]


def test_the_hil_prose_is_the_bench_s_runs():
    """docs/hil.md's figures read off the millirobot's runs and the lighting robots': the ranges of
    wall and CPU time and of steps, the link timeouts, and the ADC reads."""
    from tinydsm.model.params import FirmwareConfig

    words = {6: "six", 12: "12"}
    runs, light = json.loads(RUNS.read_text()), json.loads(LIGHT_RUNS.read_text())
    text = " ".join((ROOT / "docs" / "hil.md").read_text().split())

    def span(key, rs=runs, fmt=".0f"):
        return f"{min(r[key] for r in rs):{fmt}} to {max(r[key] for r in rs):{fmt}}"

    assert f"The {words[len(runs)]} runs took" in text and all(r["E"] == r["skills"] for r in runs)
    assert (f"A 15-minute development in the loop took {span('wall_s')} s of wall time on the unloaded machine"
            in text and f"the CPU time was {span('cpu_s')} s" in text)
    steps = span("steps", fmt=",")
    assert f"the developments ({steps} steps here," in text and f"where the millirobot makes {steps}" in text
    timeouts = sum(r["link"]["timeouts"] for r in runs)
    assert (f"The {timeouts} link timeouts came from motions whose push and settle ran past the firmware's "
            f"{FirmwareConfig().link_timeout_ms:,} ms `link_timeout_ms`") in text
    adc = sum(r["link"]["adc_reads"] for r in light)
    assert (f"{words[len(light)]} runs, {sum(r['steps'] for r in light):,} steps, every one identical, "
            f"{adc:,} ADC reads answered by the light world") in text
    assert f"all {words[len(light)]} runs in" in text and all(r["identical"] for r in runs + light)
