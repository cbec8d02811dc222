"""The C++ snapshot store (csrc/src/persist.cpp) writes the model's bytes in the model's
operations: the flash is identical after every erase and program, boots agree on every
outcome, and a cut at every erase point and programmed byte of a write recovers the same
snapshot on both sides.
"""

from __future__ import annotations

import zlib

import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from tests.csrc import c_models as cm
from tests.csrc.persist_sides import ROBOT, NativeStore, accepts, images, load_region, recorder
from tinydsm.model.agent import Agent
from tinydsm.model.errors import ImageError
from tinydsm.model.persist import BOOT_CORRUPT, BOOT_IMAGE, BOOT_PLAN_HASH, SECTOR, Flash, PowerCut, PowerLost, Store, encode, geometry, robot_geometry, save_points
from tinydsm.toolchain.native_store import NativeError


def pair(native):
    geo = robot_geometry(ROBOT, len(images()[0]))
    py = Store(Flash(), geo, Agent(ROBOT, 1).state.get("plan_hash"), accepts)
    return py, NativeStore(native, Flash(), geo)


def region(s) -> bytes:
    return s.flash.read(s.geo.offset, s.geo.store_bytes)


def same_boot(py, cc) -> None:
    a, b = py.boot(), cc.boot()
    assert (a.outcome, a.slot, a.generation, a.image) == (b.outcome, b.slot, b.generation, b.image)
    assert (py.newest, py.generation) == (cc.newest, cc.generation)


@given(st.binary(max_size=600), st.integers(0, 2**32 - 1))
def test_crc32_is_zlibs(native, data, crc):
    assert native.lib.dsm_crc32(data, len(data), crc) == zlib.crc32(data, crc)


#: Store geometries: sector-aligned offsets and a few stores of sectors, images whose record
#: (header + image) is a whole number of pages or one byte past, and any words at all.
GEO_OFFSETS = st.integers(0, 511).map(lambda k: k * SECTOR) | st.integers(0, 2**32 - 1)
GEO_SECTORS = st.integers(0, 64) | st.sampled_from([0xFFFFF, 0x100000]) | st.integers(0, 2**32 - 1)
GEO_IMAGES = (st.integers(1, 48).map(lambda k: k * 256 - 24) | st.integers(1, 48).map(lambda k: k * 256 - 23)
              | st.integers(0, 20_000) | st.sampled_from([1 << 24, (1 << 24) + 1]) | st.integers(0, 2**32 - 1))


@example(0, 4, 232)
@example(0, 4, 233)
@example(0, 4, 744)
@example(0, 2, 4072)
@example(0, 2, 4073)
@example(0, 8, 8168)
@example(SECTOR, 0xFFFFF, 1 << 24)
@example(1, 4, 232)
@given(GEO_OFFSETS, GEO_SECTORS, GEO_IMAGES)
def test_the_store_s_geometry_is_the_model_s(native, offset, sectors, image_bytes):
    """Slots of a record that fills its pages exactly (232 B images: 256-B records) or spans
    sectors; the built-in robot's image never gives such a record, another robot's may."""
    out = native.ffi.new("uint32_t[7]", [7] * 7)
    rc = native.lib.dsm_persist_geometry(offset, sectors, image_bytes, out)
    want = cm.persist_geometry(offset, sectors, image_bytes)
    assert rc in (0, cm.GEOMETRY) and (tuple(out) if rc == 0 else None) == want
    if rc:
        assert tuple(out) == (7,) * 7


def test_the_flash_is_identical_after_every_operation(native):
    py, cc = pair(native)
    seen_py, seen_cc = recorder(py.flash, py.geo), recorder(cc.flash, cc.geo)
    same_boot(py, cc)
    for img in images() + images()[:4]:
        assert py.save(img) == cc.save(img)
    assert len(seen_py) == len(seen_cc) > 0 and seen_py == seen_cc
    assert native.lib.dsm_persist_slots(cc.spec) == py.geo.slots
    same_boot(py, cc)


@pytest.mark.parametrize("k", [3, 4])  # into a blank slot; into a slot that opens its sector
def test_every_cut_gives_the_same_flash_and_the_same_boot(native, k):
    py, cc = pair(native)
    for img in images()[:k]:
        py.save(img)
        cc.save(img)
    start = region(py)
    for op, point in save_points(py):
        for s in (py, cc):
            load_region(s, start)
            s.boot()
            s.flash.arm(PowerCut(op, point, seed=point))
            with pytest.raises(PowerLost):
                s.save(images()[k])
            s.flash.arm(None)
        assert region(py) == region(cc), (op, point)
        b = py.boot()
        assert b.generation in (k, k + 1) and b.image == images()[k - (b.generation == k)]
        same_boot(py, cc)


def test_a_store_of_fewer_than_two_erase_groups_is_refused_alike(native):
    # a snapshot could not be written without erasing the newest: the model's geometry raises,
    # the runtime's store has no slot (its flash comes as a dsm_flash at run time, not the config)
    _, cc = pair(native)
    for sectors in range(5):
        try:
            want = geometry(cc.geo.offset, sectors * SECTOR, cc.geo.image_bytes).slots
        except ValueError:
            want = 0
        cc.spec.sectors = sectors
        assert native.lib.dsm_persist_slots(cc.spec) == want == (0 if sectors < 2 else want), sectors


def test_the_spent_generation_counter_refuses_the_save_after_it_alike(native):
    py, cc = pair(native)
    for s in (py, cc):  # a snapshot two generations from the top, as a long life would leave it
        record = encode(images()[1], py.plan_hash, 0xFFFF_FFFE)
        s.flash.mem[s.geo.offset:s.geo.offset + len(record)] = record
    same_boot(py, cc)
    assert py.save(images()[2]) == cc.save(images()[2]) and py.generation == cc.generation == 0xFFFF_FFFF
    with pytest.raises(ImageError, match="generation"):
        py.save(images()[3])
    with pytest.raises(NativeError):
        cc.save(images()[3])
    assert region(py) == region(cc)
    same_boot(py, cc)


def test_a_refused_image_writes_nothing(native):
    py, cc = pair(native)
    bad = bytearray(images()[2])
    bad[0] ^= 1
    buf = bytearray(bad)
    assert native.lib.dsm_persist_save(cc.spec, native.ffi.from_buffer("uint8_t[]", buf), len(buf), cc.st) == 98
    assert region(cc) == b"\xff" * cc.geo.store_bytes


@given(st.lists(st.tuples(st.integers(0, 2 * 4096 - 1), st.integers(0, 255)), min_size=1, max_size=30),
       st.integers(0, 12))
def test_drawn_corruptions_boot_alike(native, writes, k):
    py, cc = pair(native)
    for img in images()[:k]:
        py.save(img)
        cc.save(img)
    for s in (py, cc):
        for at, v in writes:
            s.flash.mem[s.geo.offset + at] = v
    same_boot(py, cc)


@pytest.mark.parametrize("newest_other_plan", [True, False])
def test_a_clean_start_gives_the_newest_snapshot_s_reason_alike(native, newest_other_plan):
    """Neither snapshot restores (one of another plan, one whose image the check refuses): both
    sides give the newer one's reason."""
    py, cc = pair(native)
    refused = bytearray(images()[0])
    refused[4] ^= 0xFF  # the image's own version
    plan = py.plan_hash
    other, mine = (7, 6) if newest_other_plan else (6, 7)
    for s in (py, cc):
        for slot, record in ((0, encode(images()[0], plan ^ 1, other)), (1, encode(bytes(refused), plan, mine))):
            at = s.geo.slot_offset(slot)
            s.flash.mem[at:at + len(record)] = record
    same_boot(py, cc)
    assert py.boot().outcome == (BOOT_PLAN_HASH if newest_other_plan else BOOT_IMAGE)


@pytest.mark.parametrize("slots", [(0, 1), (1, 0), (0, 3)])
def test_two_snapshots_of_one_generation_boot_alike(native, slots):
    """Two whole snapshots of this plan with the same generation (a store no save writes, but a
    flash may hold): both sides take the first slot's, as newest and as restored."""
    py, cc = pair(native)
    plan = py.plan_hash
    for s in (py, cc):
        for slot, img in zip(slots, images()[:2]):
            record = encode(img, plan, 7)
            at = s.geo.slot_offset(slot)
            s.flash.mem[at:at + len(record)] = record
    same_boot(py, cc)
    assert py.boot().slot == min(slots)


def test_a_snapshot_of_another_length_is_no_valid_slot_alike(native):
    """A header whose length is not this config's image size (4 bytes short, 4 over), its CRC
    right for that length: both sides count the slot invalid (a clean start, CORRUPT)."""
    py, cc = pair(native)
    img = images()[0]
    for short in (True, False):
        for s in (py, cc):
            s.flash.mem[s.geo.offset:s.geo.offset + s.geo.store_bytes] = b"\xff" * s.geo.store_bytes
            record = encode(img[:-4] if short else img + bytes(4), py.plan_hash, 5)
            at = s.geo.slot_offset(0)
            s.flash.mem[at:at + len(record)] = record
        same_boot(py, cc)
        assert py.boot().outcome == BOOT_CORRUPT


def test_a_torn_slot_beside_the_newest_snapshot_gives_its_reason_alike(native):
    """A slot neither blank nor whole beside a snapshot of another plan: the boot's reason is
    the snapshot's (PLAN_HASH), not the torn slot's (CORRUPT), on both sides."""
    py, cc = pair(native)
    for s in (py, cc):
        record = encode(images()[0], py.plan_hash ^ 1, 3)
        at = s.geo.slot_offset(0)
        s.flash.mem[at:at + len(record)] = record
        s.flash.mem[s.geo.slot_offset(1)] = 0  # a header byte programmed, the rest erased
    same_boot(py, cc)
    assert py.boot().outcome == BOOT_PLAN_HASH


def test_a_store_not_at_a_sector_is_refused(native):
    """The config takes only a sector-aligned [persist] offset; a dsm_flash at another offset
    (a sector erase there would take bytes before the store) has no slot, and neither boot nor
    save touches it."""
    _, cc = pair(native)
    aligned = cc.spec.offset
    for offset in (aligned + 1, aligned + 256, aligned - 2048):
        cc.spec.offset = offset
        assert native.lib.dsm_persist_slots(cc.spec) == 0, offset
        with pytest.raises(NativeError):
            cc.boot()
    cc.spec.offset = aligned
    assert native.lib.dsm_persist_slots(cc.spec) == cc.geo.slots


# --- other robots: other slot geometries ------------------------------------------------------


def _other_robots() -> dict:
    from pathlib import Path

    from tinydsm.config.robot import load_robot
    from tinydsm.plan.scale import with_copies

    examples = Path(__file__).resolve().parents[2] / "examples"
    return {"led-and-motors": lambda: load_robot(examples / "led-and-motors.toml"),  # 768-B slots, 5 a sector
            "millirobot-led": lambda: load_robot(examples / "millirobot-led.toml"),  # 1,536-B slots, 2 a sector
            "40 copies of ML": lambda: with_copies(load_robot(), "ML", 40)}  # a slot of two sectors


@pytest.mark.slow
@pytest.mark.parametrize("name", list(_other_robots()))
def test_another_robot_s_geometry_writes_the_same_flash_and_every_cut_recovers_alike(name):
    """The built-in robot's slots are 1,024 B, four to a sector; a robot of your own has others
    (slots that leave the end of a sector unused, or span sectors): the store is the model's on
    them too (tinydsm/experiments/store_lockstep.py), after every operation once round the store
    and on, and at every erase point and every 61st byte of a cut write that erases."""
    import os
    import shutil

    from tests.csrc.conftest import NATIVE_SO
    from tinydsm.experiments.store_lockstep import assert_store_identical
    from tinydsm.toolchain import native_build

    if os.environ.get(NATIVE_SO):
        pytest.skip("the sanitizer rerun covers the built-in robot's build")
    if shutil.which("g++") is None:
        pytest.skip("g++ is not installed (scripts/toolchain installs it)")
    robot = _other_robots()[name]()
    module = native_build.load(robot)
    geo = robot_geometry(robot, len(Agent(robot, 1).memory.sram))
    assert assert_store_identical(robot, geo.slots + 2, module=module) > geo.slots
    k = geo.per_group  # the write into the first slot of the second erase group: it erases
    py = Store(Flash(), geo, 0)
    for _ in range(k):
        py.save(b"\0" * geo.image_bytes)
    assert geo.opens_group(py.target())
    points = [(op, p) for op, p in save_points(py) if op < geo.group_bytes // 4096 or p % 61 == 0]
    assert len(points) > 10
    for op, point in points:
        assert_store_identical(robot, k, (op, point), module=module)
