"""tinydsm/experiments/store_lockstep.py: the model's snapshot store against the host build's, on
a robot's own slot geometry; identical where they are, and the first difference named where
they are not (a C++ store that programs one wrong byte, or boots otherwise)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from tinydsm.config.robot import load_robot
from tinydsm.model.errors import ConfigError
from tinydsm.model.persist import BOOT_EMPTY, Boot, Flash, Store, robot_geometry, save_points
from tinydsm.experiments.store_lockstep import StoreDiverged, assert_store_identical, snapshots
from tinydsm.toolchain import native_store

pytestmark = pytest.mark.skipif(shutil.which("g++") is None, reason="g++ is not installed (scripts/toolchain)")

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: 768-byte slots, five to a sector: the last 256 bytes of each sector are never written.
ROBOT = EXAMPLES / "led-and-motors.toml"


def test_every_cut_of_a_write_that_erases_is_identical():
    robot = load_robot(ROBOT)
    geo = robot_geometry(robot, len(snapshots(robot, 1)[0]))
    assert (geo.slot_bytes, geo.per_group) == (768, 5)
    store = Store(Flash(), geo, 0)
    for _ in range(geo.per_group):
        store.save(b"\0" * geo.image_bytes)
    points = save_points(store)  # the next write opens sector B
    for op, point in points[::97] + points[:17]:
        assert assert_store_identical(robot, geo.per_group, (op, point)) > 0
    assert assert_store_identical(robot, 3 * geo.slots + 1) > 3 * geo.slots  # round the store three times


def test_a_cut_past_the_write_s_last_operation_is_no_cut():
    assert assert_store_identical(ROBOT, 2, (999, 0)) == assert_store_identical(ROBOT, 3)  # the write completes


@pytest.mark.parametrize("writes, cut, key", [(-1, None, "writes"), (5000, None, "writes"), (1, (0, 256), "cut"),
                                              (1, (-1, 0), "cut")])
def test_out_of_range_writes_and_cuts_are_refused(writes, cut, key):
    with pytest.raises(ConfigError, match=f"^{key} = "):
        assert_store_identical(ROBOT, writes, cut)


def test_a_store_that_programs_one_wrong_byte_is_named_at_its_operation(monkeypatch):
    init = native_store.NativeStore.__init__

    def wrong_third_page(self, module, flash, geo):
        program, calls = flash.program, []

        def mutant(offset, data):
            calls.append(offset)
            if len(calls) == 3:
                data = bytes([data[0] ^ 0x10]) + data[1:]
            program(offset, data)

        flash.program = mutant
        init(self, module, flash, geo)

    monkeypatch.setattr(native_store.NativeStore, "__init__", wrong_third_page)
    with pytest.raises(StoreDiverged) as exc:
        assert_store_identical(ROBOT, 2)
    message = str(exc.value)
    assert message.startswith("store of led_and_motors: write 0: after operation 3 (program at 0x1fc000): "
                              "flash byte 0x1fc000: Python ")
    assert isinstance(exc.value, AssertionError)


def test_a_store_that_boots_otherwise_is_named_with_both_boots(monkeypatch):
    boot = native_store.NativeStore.boot
    calls = []

    def forgetful(self):
        calls.append(1)
        b = boot(self)
        return b if len(calls) == 1 else Boot(BOOT_EMPTY, -1, 0, None)

    monkeypatch.setattr(native_store.NativeStore, "boot", forgetful)
    with pytest.raises(StoreDiverged, match=r"^store of led_and_motors: the boot: Python outcome 0, slot A1, "
                                            r"generation 2; C\+\+ outcome 1, slot -1, generation 0$"):
        assert_store_identical(ROBOT, 2)
