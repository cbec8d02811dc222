"""The C++ snapshot store (csrc/src/persist.cpp) writes the model's bytes in the model's
operations: the flash is identical after every erase and program, boots agree on every
outcome, and a cut at every erase point and programmed byte of a write recovers the same
snapshot on both sides.
"""

from __future__ import annotations

import zlib

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tests.csrc.persist_sides import ROBOT, NativeStore, accepts, images, load_region, recorder
from tinydsm.model.agent import Agent
from tinydsm.model.persist import Flash, PowerCut, PowerLost, Store, robot_geometry, save_points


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


def test_the_flash_is_identical_after_every_operation(native):
    py, cc = pair(native)
    seen_py, seen_cc = recorder(py.flash, py.geo), recorder(cc.flash, cc.geo)
    same_boot(py, cc)
    for img in images() + images()[:4]:
        assert py.save(img) == cc.save(img)
    assert len(seen_py) == len(seen_cc) > 0 and seen_py == seen_cc
    assert native.lib.dsm_persist_slots(cc._flash) == py.geo.slots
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


def test_a_refused_image_writes_nothing(native):
    py, cc = pair(native)
    bad = bytearray(images()[2])
    bad[0] ^= 1
    buf = bytearray(bad)
    assert native.lib.dsm_persist_save(cc._flash, native.ffi.from_buffer("uint8_t[]", buf), len(buf), cc._st) == 98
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
