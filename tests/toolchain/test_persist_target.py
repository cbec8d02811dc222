"""The snapshot store on the Cortex-M0+ (unicorn): the target image's dsm_persist_* on the
target's flash chip (tinydsm/toolchain/target.py) leave the flash bytes of the model and of the host
build after every operation, and boot alike after a cut and on a corrupt store.

The target costs about 10 ms per write, so the cuts swept here are every erase point and
the first, last and every 32nd byte of each page (the model and the host sweep every byte,
tests/model/test_persist.py, tests/csrc/test_persist_equality.py), and drawn ones.
"""

from __future__ import annotations


import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.csrc.persist_sides import ROBOT, NativeStore, TargetStore, accepts, images, load_region, recorder
from tinydsm.model.agent import Agent
from tinydsm.model.persist import PAGE, Flash, PowerCut, PowerLost, Store, robot_geometry, save_points
from tinydsm.protocol.log import boot_line


def make_sides(native, target):
    geo = robot_geometry(ROBOT, len(images()[0]))
    py = Store(Flash(), geo, Agent(ROBOT, 1).state.get("plan_hash"), accepts)
    tg = TargetStore(target, geo)
    load_region(tg, b"\xff" * geo.store_bytes)
    return py, NativeStore(native, Flash(), geo), tg


@pytest.fixture
def sides(native, target):
    return make_sides(native, target)


def region(s) -> bytes:
    return s.flash.read(s.geo.offset, s.geo.store_bytes)


def boots(sides) -> None:
    got = []
    for s in sides:
        b = s.boot()
        got.append((b.outcome, b.slot, b.generation, b.image, s.newest, s.generation))
    assert got[0] == got[1] == got[2]


def test_three_sides_write_the_same_flash_after_every_operation(sides):
    seen = [recorder(s.flash, s.geo) for s in sides]
    boots(sides)
    for img in images():
        assert len({s.save(img) for s in sides}) == 1
    assert seen[0] == seen[1] == seen[2] and len(seen[0]) == 3 + 10 * 4  # three erases: A, B, A again
    boots(sides)


def _cut_all(sides, k: int, op: int, point: int, start: bytes) -> None:
    for s in sides:
        load_region(s, start)
        s.boot()
        s.flash.arm(PowerCut(op, point, seed=point + 1))
        with pytest.raises(PowerLost):
            s.save(images()[k])
        s.flash.arm(None)
    assert region(sides[0]) == region(sides[1]) == region(sides[2]), (op, point)
    b = sides[0].boot()
    assert b.image == images()[k - (b.generation == k)]  # the last complete snapshot
    boots(sides)


def _prepared(sides, k: int) -> bytes:
    for img in images()[:k]:
        for s in sides:
            s.save(img)
    return region(sides[0])


def test_cuts_across_a_write_that_erases(sides):
    k = 4  # slot B opens its sector
    start = _prepared(sides, k)
    points = [(op, p) for op, p in save_points(sides[0])
              if op == 0 or p in (0, 1, PAGE - 2, PAGE - 1) or p % 32 == 0]
    for op, point in points:
        _cut_all(sides, k, op, point, start)


@settings(max_examples=10)
@given(data=st.data())
def test_drawn_cuts(native, target, data):
    sides = make_sides(native, target)
    k = data.draw(st.integers(1, 9))
    start = _prepared(sides, k)
    op, point = data.draw(st.sampled_from(save_points(sides[0])))
    _cut_all(sides, k, op, point, start)


def test_a_corrupt_store_boots_alike_and_never_faults(sides):
    start = _prepared(sides, 6)
    for at, v in ((0, 0), (20, 1), (16, 0xFF), (4096 + 30, 0), (1024 + 12, 0x7F)):
        for s in sides:
            s.flash.mem[s.geo.offset + at:s.geo.offset + at + 1] = bytes([v])
        boots(sides)
    for s in sides:
        load_region(s, b"\x00" * len(start))  # both sectors bad
    boots(sides)
    assert boot_line(sides[2].boot()).startswith("clean start")


@settings(max_examples=25)
@given(data=st.binary(max_size=600), crc=st.integers(0, 2**32 - 1))
def test_the_targets_crc32_is_the_models_and_the_hosts(native, target, data, crc):
    import zlib

    want = zlib.crc32(data, crc)
    assert native.lib.dsm_crc32(data, len(data), crc) == want
    assert target.lib.dsm_crc32(bytearray(data), len(data), crc) == want


def test_the_targets_slot_count_is_the_models(native, target):
    py, host, tg = make_sides(native, target)
    assert target.lib.dsm_persist_slots(bytearray(tg._flash)) == native.lib.dsm_persist_slots(host.spec) \
        == py.geo.slots
