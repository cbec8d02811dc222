"""Flash snapshots of the image (tinydsm/model/persist.py): the format, the store, every power cut.

A cut at every erase point and every programmed byte of a snapshot write, then a boot, gives
the last complete snapshot, never a corrupt one; a bad store of any kind gives a clean start,
reported; ``tinydsm run --power-cuts`` completes with what was kept.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import zlib

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tinydsm.sim.world import World
from tests.csrc.persist_sides import run_images
from tinydsm.model.agent import Agent
from tinydsm.model.params import (
    DESIGN_SNAPSHOTS_PER_HOUR,
    ERASE_CYCLES,
    FLASH_BYTES,
    PERSIST_SECTORS,
    WEAR_GOAL_YEARS,
    PersistConfig,
)
from tinydsm.config.robot import load_robot, parse_robot
from tinydsm.config.tables import read_toml
from tinydsm.model.errors import ConfigError, ImageError
from tinydsm.protocol.log import boot_line
from tinydsm.model.persist import (
    BOOT_CORRUPT,
    BOOT_EMPTY,
    BOOT_IMAGE,
    BOOT_PLAN_HASH,
    BOOT_RESTORED,
    ERASE_POINTS,
    PAGE,
    SECTOR,
    SNAPSHOT_HEADER,
    Flash,
    PowerCut,
    PowerLost,
    SnapshotPolicy,
    Store,
    crc32,
    encode,
    geometry,
    parse,
    robot_geometry,
    save_points,
)
from tinydsm.experiments.power_cuts import PowerCutRun, accepts_image, format_cuts
from tinydsm.experiments.replay import digest

ROBOT = load_robot()


@functools.cache
def images() -> tuple[bytes, ...]:
    return tuple(run_images(ROBOT, 12))


@functools.cache
def plan_hash() -> int:
    return Agent(ROBOT, 1).state.get("plan_hash")


@functools.lru_cache(maxsize=256)
def accepts(image: bytes) -> bool:
    return accepts_image(ROBOT, image)


def store(flash: Flash | None = None) -> Store:
    return Store(flash or Flash(), robot_geometry(ROBOT, len(images()[0])), plan_hash(), accepts)


def filled(k: int) -> Store:
    """A store after k snapshots of images()[0..k), booted again (its RAM from flash)."""
    s = store()
    for img in images()[:k]:
        s.save(img)
    s.boot()
    return s


# --- format and geometry ---------------------------------------------------------------------


def test_header_is_six_words_and_crc_is_zlibs():
    assert SNAPSHOT_HEADER.size == 24 and SNAPSHOT_HEADER.offset("crc") == 20
    rec = encode(b"abc", 7, 3)
    assert crc32(rec[:20] + rec[24:]) == zlib.crc32(rec[:20] + b"abc") == int.from_bytes(rec[20:24], "little")
    assert parse(rec, 3).ok and not parse(rec, 4).ok


@pytest.mark.parametrize("point", [0, 1, ERASE_POINTS - 2, ERASE_POINTS - 1])
def test_an_erase_cut_after_k_pages_leaves_those_erased_and_the_rest_part_way(point):
    flash = Flash(3 * SECTOR)
    flash.mem[:] = bytes(3 * SECTOR)  # every bit programmed: what is 1 afterwards the erase set
    cut = PowerCut(0, point, seed=7)
    flash.arm(cut)
    with pytest.raises(PowerLost):
        flash.erase(SECTOR)
    done = point * PAGE  # the last point: all 16 pages, the whole sector erased
    assert flash.read(SECTOR, done) == b"\xff" * done
    assert flash.read(SECTOR + done, SECTOR - done) == cut.noise(SECTOR - done)  # 0 | noise
    assert flash.read(0, SECTOR) == flash.read(2 * SECTOR, SECTOR) == bytes(SECTOR)  # its neighbours untouched


def test_geometry_packs_small_snapshots_and_gives_large_ones_whole_sectors():
    g = geometry(0x1F_E000, 2 * SECTOR, 840)
    assert (g.slot_bytes, g.per_group, g.slots, g.pages) == (1024, 4, 8, 4)
    assert [g.slot_name(i) for i in range(g.slots)] == ["A", "A1", "A2", "A3", "B", "B1", "B2", "B3"]
    big = geometry(0, 4 * SECTOR, 5000)
    assert (big.slot_bytes, big.group_bytes, big.slots) == (2 * SECTOR, 2 * SECTOR, 2)
    with pytest.raises(ValueError, match="needs two"):
        geometry(0, 2 * SECTOR, 5000)


@pytest.mark.parametrize("table, key", [
    ("offset = 4097", "persist.offset"), (f"offset = {FLASH_BYTES - SECTOR}", "persist.offset"),
    ("sectors = 1", "persist.sectors"), ("every_steps = 0", "persist.every_steps"), ("slots = 2", "persist.slots")])
def test_persist_table_is_validated(table, key):
    data = read_toml(None, "config")
    import tomllib

    data["persist"] = tomllib.loads(table)
    with pytest.raises(ConfigError) as exc:
        parse_robot(data)
    assert exc.value.key == key


def test_the_persist_table_docs_persistence_md_shows_is_the_defaults_with_the_parser_s_ranges():
    """docs/persistence.md's [persist] block: its values are the defaults, and each range in its
    comments is what the parser admits (each end taken, one past it refused naming the key)."""
    import re
    import tomllib
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[2] / "docs" / "persistence.md").read_text()
    block = re.search(r"```toml\n(\[persist\]\n.*?)```", doc, re.S).group(1)
    data = read_toml(None, "config")
    data["persist"] = tomllib.loads(block)["persist"]
    assert parse_robot(data).persist == ROBOT.persist
    ranges = {k: (int(lo), int(hi)) for k, lo, hi in re.findall(r"^(\w+) = .*# (\d+)\.\.(\d+)", block, re.M)}
    assert set(ranges) == {"sectors", "every_steps"}
    for key, (lo, hi) in ranges.items():
        for v, ok in ((lo, True), (hi, True), (lo - 1, False), (hi + 1, False)):
            data["persist"] = {key: v}
            if ok:
                assert getattr(parse_robot(data).persist, key) == v
            else:
                with pytest.raises(ConfigError) as exc:
                    parse_robot(data)
                assert (exc.value.key, exc.value.value) == (f"persist.{key}", v)


def test_persist_defaults_are_the_last_sectors_sized_for_the_wear_goal():
    assert ROBOT.persist == PersistConfig(offset=FLASH_BYTES - PERSIST_SECTORS * SECTOR, sectors=PERSIST_SECTORS,
                                          every_steps=20)
    # the fewest sectors that carry the design rate for the goal's years (docs/persistence.md)
    per_sector = robot_geometry(ROBOT, len(images()[0])).per_group
    allowed = ERASE_CYCLES / (WEAR_GOAL_YEARS * 365)  # erases of one sector an hour
    fits = [s for s in range(2, 65) if DESIGN_SNAPSHOTS_PER_HOUR / (per_sector * s) <= allowed]
    assert PERSIST_SECTORS == fits[0] == 4


# --- the store ----------------------------------------------------------------------------------


def test_ring_order_and_newest_wins():
    s = store()
    assert s.boot().outcome == BOOT_EMPTY
    n = s.geo.slots + 2  # round the ring and on
    slots = [s.save(images()[k % len(images())]) for k in range(n)]
    assert slots == [*range(s.geo.slots), 0, 1]
    b = s.boot()
    assert (b.outcome, b.slot, b.generation, b.image) == (BOOT_RESTORED, 1, n, images()[(n - 1) % len(images())])
    assert boot_line(b) == f"restored generation {n} from slot A1"


def test_a_refused_image_is_never_written():
    s = store()
    bad = bytearray(images()[1])
    bad[0] ^= 1  # the image's magic
    with pytest.raises(ImageError):
        s.save(bytes(bad))
    assert s.flash.read(s.geo.offset, s.geo.store_bytes) == b"\xff" * s.geo.store_bytes


def _sweep(k: int) -> int:
    """Cut the (k+1)-th snapshot at every point; each boot gives snapshot k, then a new save works."""
    base = filled(k)
    region = base.flash.read(base.geo.offset, base.geo.store_bytes)
    points = save_points(base)
    for op, point in points:
        s = store()
        s.flash.mem[s.geo.offset:s.geo.offset + len(region)] = region
        s.boot()
        s.flash.arm(PowerCut(op, point, seed=op * 31 + point))
        with pytest.raises(PowerLost):
            s.save(images()[k])
        s.flash.arm(None)
        b = s.boot()
        if b.generation == k + 1:  # the bytes the cut left unwritten already held the record's values
            assert b.image == images()[k], (op, point)
        else:
            assert (b.outcome, b.generation, b.image) == (BOOT_RESTORED, k, images()[k - 1]), (op, point)
        s.save(images()[k])
        assert s.boot().image == images()[k]
    return len(points)


def test_every_cut_of_a_write_into_a_blank_slot_recovers_the_last_snapshot():
    assert _sweep(2) == 4 * PAGE  # no erase: four pages


def test_every_cut_of_a_write_that_erases_recovers_the_last_snapshot():
    assert _sweep(4) == ERASE_POINTS + 4 * PAGE  # slot B opens its sector


def test_a_cut_first_write_is_a_clean_start_and_a_torn_slot_is_passed_over():
    s = store()
    s.flash.arm(PowerCut(2, 10))  # page 2: the header's page is not written yet
    with pytest.raises(PowerLost):
        s.save(images()[0])
    assert s.boot().outcome == BOOT_EMPTY
    s.flash.arm(PowerCut(4, 10))  # the header's page, torn
    with pytest.raises(PowerLost):
        s.save(images()[0])
    assert s.boot().outcome == BOOT_CORRUPT
    s.flash.arm(None)
    assert s.save(images()[0]) == 0
    s.flash.arm(PowerCut(3, 10))  # slot A1's header page, torn
    with pytest.raises(PowerLost):
        s.save(images()[1])
    s.flash.arm(None)
    assert s.boot().slot == 0
    assert s.save(images()[1]) == 2  # A1 is not blank: passed over
    b = s.boot()
    assert (b.slot, b.generation, b.image) == (2, 2, images()[1])


def test_resumed_from_the_booted_snapshot_the_trace_is_the_uninterrupted_one():
    s = filled(6)
    s.flash.arm(PowerCut(1, 77, seed=9))
    with pytest.raises(PowerLost):
        s.save(images()[6])
    s.flash.arm(None)
    booted = Agent.from_image(ROBOT, s.boot().image)
    direct = Agent.from_image(ROBOT, images()[5])
    w1, w2 = World(ROBOT.world, 11), World(ROBOT.world, 11)
    for _ in range(30):
        assert digest(booted, booted.step(w1)) == digest(direct, direct.step(w2))


# --- bad snapshots --------------------------------------------------------------------------------


def _corrupt(s: Store, slot: int, at: int, value: bytes) -> None:
    off = s.geo.slot_offset(slot) + at
    s.flash.mem[off:off + len(value)] = value


def _flip(s: Store, slot: int, at: int) -> None:
    off = s.geo.slot_offset(slot) + at
    s.flash.mem[off] ^= 0x10


def _resealed(s: Store, slot: int, **fields) -> None:
    """Rewrite slot's header fields and a CRC that matches them: only the field is wrong."""
    raw = bytearray(s.flash.read(s.geo.slot_offset(slot), s.geo.slot_bytes))
    for name, v in fields.items():
        at = SNAPSHOT_HEADER.offset(name)
        raw[at:at + 4] = v.to_bytes(4, "little")
    n = int.from_bytes(raw[16:20], "little")
    raw[20:24] = crc32(raw[24:24 + min(n, len(raw) - 24)], crc32(raw[:20])).to_bytes(4, "little")
    _corrupt(s, slot, 0, bytes(raw))


@pytest.mark.parametrize("field, value, outcome", [
    ("magic", 0x1234_5678, BOOT_CORRUPT), ("version", 2, BOOT_CORRUPT), ("plan_hash", 0xDEAD_BEEF, BOOT_PLAN_HASH),
    ("length", 4000, BOOT_CORRUPT), ("length", 0xFFFF_FFF0, BOOT_CORRUPT)])
def test_a_wrong_header_field_in_the_only_slot_is_a_clean_start(field, value, outcome):
    s = filled(1)
    _resealed(s, 0, **{field: value})
    b = s.boot()
    assert (b.outcome, b.image) == (outcome, None) and boot_line(b).startswith("clean start: ")


def test_a_bad_crc_falls_back_to_the_other_slot_then_to_a_clean_start():
    s = filled(2)
    _flip(s, 1, 100)
    b = s.boot()
    assert (b.outcome, b.generation, b.image) == (BOOT_RESTORED, 1, images()[0])
    _flip(s, 0, 30)
    assert s.boot().outcome == BOOT_CORRUPT


def test_an_image_the_check_refuses_is_a_clean_start():
    s = filled(1)
    raw = bytearray(images()[0])
    raw[4] ^= 0xFF  # the image's own version: a whole snapshot of an image no run writes
    _corrupt(s, 0, 0, encode(bytes(raw), plan_hash(), 5))
    assert s.boot().outcome == BOOT_IMAGE


def mixed(s: Store, newest_other_plan: bool) -> Store:
    """Two valid snapshots neither of which restores: one of another plan, one of this plan whose
    image the check refuses; the newer (generation 7 against 6) is the other plan's if asked."""
    refused = bytearray(images()[0])
    refused[4] ^= 0xFF  # the image's own version: a whole snapshot of an image no run writes
    other, mine = (7, 6) if newest_other_plan else (6, 7)
    _corrupt(s, 0, 0, encode(images()[0], plan_hash() ^ 1, other))
    _corrupt(s, 1, 0, encode(bytes(refused), plan_hash(), mine))
    return s


@pytest.mark.parametrize("newest_other_plan, outcome", [(True, BOOT_PLAN_HASH), (False, BOOT_IMAGE)])
def test_a_clean_start_gives_the_newest_snapshot_s_reason(newest_other_plan, outcome):
    """docs/persistence.md: "the newest valid snapshot's plan hash is not this firmware's", not any
    snapshot's: an older one of another plan does not hide that the newest was refused."""
    b = mixed(filled(2), newest_other_plan).boot()
    assert (b.outcome, b.image) == (outcome, None)


@given(st.lists(st.tuples(st.integers(0, 2 * SECTOR - 1), st.integers(0, 255)), min_size=1, max_size=40))
def test_drawn_corruptions_never_crash_and_never_restore_a_corrupt_image(writes):
    s = filled(6)
    for at, v in writes:
        s.flash.mem[s.geo.offset + at] = v
    b = s.boot()
    assert b.outcome in (BOOT_RESTORED, BOOT_EMPTY, BOOT_CORRUPT, BOOT_PLAN_HASH, BOOT_IMAGE)
    if b.image is not None:
        assert b.image in images()[:6]


# --- the policy and the run -------------------------------------------------------------------------


def test_policy_snapshots_on_learning_events_and_every_k_steps():
    p = SnapshotPolicy(3)
    assert [p.due([]), p.due(["released:AML"]), p.due(["learned:AMA"])] == [False, False, True]
    p.saved()
    assert [p.due([]), p.due([]), p.due([])] == [False, False, True]
    assert p.due(["regressed:ML"]) and p.due(["discovered:MS"])


def test_a_run_with_power_cuts_reports_each_cut_and_keeps_learning():
    exp = dataclasses.replace(__import__("tinydsm.config.experiment", fromlist=["x"]).load_experiment(minutes=3.0, seed=4))
    run = PowerCutRun(ROBOT, exp, cuts=4)
    rows = run.rows()
    assert len(run.done) == 4 and run.saved == run.writes - 4
    for c in run.done:
        assert c.steps_lost == c.step - c.restored_step >= 0
        assert c.boot.startswith(("restored generation", "clean start"))
    assert rows[-1]["E"] >= 1


def test_the_cut_table_names_the_page_of_a_programmed_byte_and_no_negative_zero():
    """"program page P byte B": P is the slot's page the cut write was programming, in the store's
    order (1, 2, ..., then the header's page 0), counted from the writes the flash logged."""
    from tinydsm.config.experiment import ExperimentConfig

    run = PowerCutRun(ROBOT, ExperimentConfig(minutes=3.0, seed=4), cuts=8)
    logs, boot = [], run.store.boot
    run.store.boot = lambda: (logs.append(list(run.flash.log)), boot())[1]  # the cut write's operations
    rows = run.rows()
    assert len(logs) == len(run.done) == 8
    order = [*range(1, run.store.geo.pages), 0]
    programs = [sum(op == "program" for op, _ in log) for log in logs]
    assert [c.page for c in run.done if c.op == "program"] == [order[n - 1] for c, n in zip(run.done, programs)
                                                             if c.op == "program"]
    assert {c.page for c in run.done if c.op == "program"} - {0}  # not only the header's page
    text = format_cuts(run, rows)
    assert all(f"program page {c.page} byte {c.point} " in text for c in run.done if c.op == "program")
    run.done[:] = [dataclasses.replace(run.done[0], fitness_lost=-0.0004)]
    line = format_cuts(run, rows).splitlines()[2]
    assert line.endswith(" 0.000") and "-0.000" not in line


def test_a_run_goes_past_its_minutes_until_every_cut_is_made_and_development_completes():
    from tinydsm.config.experiment import ExperimentConfig

    exp = ExperimentConfig(minutes=1.0, seed=5)
    run = PowerCutRun(ROBOT, exp, cuts=6)
    rows = run.rows()
    assert len(run.done) == 6 and rows[-1]["E"] == len(ROBOT.skills)
    assert run.overtime_ms == rows[-1]["t_end_ms"] - exp.duration_ms > 0
    assert "past its 1 min, until every cut was made and E = 5" in format_cuts(run, rows)


def test_a_run_done_by_its_minutes_says_its_overtime_is_only_the_step_under_way():
    """Every cut made and E complete long before the minutes: the last step still ends past them,
    as a run without cuts does, and the report does not put it down to the cuts."""
    from pathlib import Path

    from tinydsm.config.experiment import ExperimentConfig
    from tinydsm.experiments.development import Development

    robot = load_robot(Path(__file__).resolve().parents[2] / "examples" / "led-robot.toml")
    exp = ExperimentConfig(minutes=2.0, seed=1)
    run = PowerCutRun(robot, exp, cuts=3)
    rows = run.rows()
    assert len(run.done) == 3 and run.done[-1].at_ms < exp.duration_ms and rows[-1]["E"] == len(robot.skills)
    plain = list(Development(robot, exp).rows())
    assert 0 < run.overtime_ms and plain[-1]["t_end_ms"] > exp.duration_ms  # both end in the step under way
    text = format_cuts(run, rows)
    assert "past its 2 min, in the step under way at them, as a run without cuts does (every cut made and E = 5" \
        in text and "until" not in text


def test_cli_power_cuts(tmp_path, capsys):
    from tinydsm.cli import main

    assert main(["run", "--minutes", "2", "--seed", "3", "--power-cuts", "2", "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "power cuts: 2 of 2" in out
    report = json.loads((tmp_path / "o" / "power_cuts.json").read_text())
    assert len(report["cuts"]) == 2
    assert report["minutes"] == 2 and 0 <= report["overtime_min"] <= report["overtime_cap_min"]
    # the run went on until E = 5 (seed 3 has not learned every skill in 2 min), and says so
    assert report["overtime_min"] > 0 and "past its 2 min, until every cut was made and E = 5" in out
    trace = (tmp_path / "o" / "trace.jsonl").read_text().splitlines()
    assert json.loads(trace[-1])["E"] == 5
    assert main(["run", "--power-cuts", "-1", "--out", str(tmp_path / "p")]) == 2
    assert "--power-cuts = -1" in capsys.readouterr().err


def test_the_built_in_store_docs_persistence_md_describes_is_the_robots():
    """docs/persistence.md: "The built-in robot's 864-byte snapshot takes 1,024 bytes, four to a
    sector: ... 16 slots"; the built-in robot's geometry, measured."""
    from pathlib import Path

    from tinydsm.model.agent import memory_map

    g = robot_geometry(ROBOT, len(memory_map(ROBOT).sram))
    text = " ".join((Path(__file__).resolve().parents[2] / "docs" / "persistence.md").read_text().split())
    assert (f"The built-in robot's {g.record_bytes:,}-byte snapshot takes {g.slot_bytes:,} bytes, "
            f"{['one', 'two', 'three', 'four'][g.per_group - 1]} to a sector") in text
    assert f"in the {['one', 'two', 'three', 'four'][g.groups - 1]} sectors, {g.slots} slots" in text


def test_the_largest_store_docs_persistence_md_sizes_is_half_the_flash_and_holds_two_largest_slots():
    """docs/persistence.md: "at most 256, half the flash, ...: two slots of the largest image the
    RP2040's RAM can hold take 130"; an image of the 256 KiB main SRAM, measured."""
    from pathlib import Path

    from tinydsm.model.params import PERSIST_MAX_SECTORS

    largest = geometry(0, PERSIST_MAX_SECTORS * SECTOR, 256 << 10)
    two = 2 * largest.group_bytes // SECTOR
    text = " ".join((Path(__file__).resolve().parents[2] / "docs" / "persistence.md").read_text().split())
    assert f"at most {PERSIST_MAX_SECTORS}, half the flash" in text and PERSIST_MAX_SECTORS * SECTOR * 2 == FLASH_BYTES
    assert f"two slots of the largest image the RP2040's RAM can hold take {two})" in text and two == 130
