"""The snapshot store of the C++ runtime on the Cortex-M0+ (unicorn) behind the model's ``Store``
interface, on the target's own flash; the host's is tinydsm.toolchain.native_store.NativeStore.

``boot()`` returns the model's ``Boot``; ``save(image)`` returns the slot or raises
``PowerLost`` when the flash's armed cut stopped it (code FLASH), ``RuntimeError`` on any
other code. ``newest`` and ``generation`` are read from the store's RAM (dsm_persist).
"""

from __future__ import annotations

import functools

from tinydsm.config import rp2040
from tinydsm.config.robot import load_robot
from tinydsm.model.persist import BOOT_RESTORED, Boot, Flash, PowerLost, StoreGeometry
from tinydsm.toolchain.native_store import FLASH_CODE, NativeStore

__all__ = ["NativeStore", "TargetStore", "FLASH_CODE", "ROBOT", "images", "accepts"]

#: The robot the store tests run: the built-in millirobot.
ROBOT = load_robot()


class _Sides:
    geo: StoreGeometry
    newest: int
    generation: int

    def _boot(self, rc: int, st: dict, image: bytes) -> Boot:
        if rc:
            raise RuntimeError(f"dsm_persist_boot: code {rc}")
        self.newest, self.generation = st["newest"], st["generation"]
        if st["outcome"] != BOOT_RESTORED:
            return Boot(st["outcome"], -1, 0, None)
        gen = int.from_bytes(self.flash.read(self.geo.slot_offset(st["restored"]) + 12, 4), "little")
        return Boot(BOOT_RESTORED, st["restored"], gen, image, self.geo.slot_name(st["restored"]))

    def _saved(self, rc: int, st: dict) -> int:
        if rc == FLASH_CODE:
            raise PowerLost("the flash callback failed")
        if rc:
            raise RuntimeError(f"dsm_persist_save: code {rc}")
        self.newest, self.generation = st["newest"], st["generation"]
        return self.newest


class TargetStore(_Sides):
    """dsm_persist_* of the Cortex-M0+ image, on the target's own flash (``target.flash()``)."""

    def __init__(self, target, geo: StoreGeometry) -> None:
        from tinydsm.toolchain.structs import pack
        from tinydsm.toolchain.target import FLASH_ERASE, FLASH_PROGRAM

        self.target, self.geo, self.flash = target, geo, target.flash()
        self._flash = pack("dsm_flash", ctx=0, xip=rp2040.FLASH_BASE, offset=geo.offset,
                           sectors=geo.store_bytes // 4096, erase=FLASH_ERASE | 1, program=FLASH_PROGRAM | 1)
        self.newest, self.generation = -1, 0

    def _st(self, **kw) -> bytearray:
        from tinydsm.toolchain.structs import pack

        return bytearray(pack("dsm_persist", newest=kw.get("newest", -1), generation=kw.get("generation", 0),
                              restored=-1, outcome=0, reserved=[0, 0, 0]))

    def boot(self) -> Boot:
        from tinydsm.toolchain.structs import unpack

        image, st = bytearray(self.geo.image_bytes), self._st()
        rc = self.target.lib.dsm_persist_boot(bytearray(self._flash), image, len(image), st)
        return self._boot(rc, unpack("dsm_persist", bytes(st)), bytes(image))

    def save(self, image: bytes) -> int:
        from tinydsm.toolchain.structs import unpack

        st = self._st(newest=self.newest, generation=self.generation)
        rc = self.target.lib.dsm_persist_save(bytearray(self._flash), bytearray(image), len(image), st)
        return self._saved(rc, unpack("dsm_persist", bytes(st)))


# --- the scenarios the tests share -----------------------------------------------------------


def run_images(robot, n: int, every: int = 4, seed: int = 5) -> list[bytes]:
    """``n`` images of a development of ``robot``, one every ``every`` steps (the first fresh)."""
    from tinydsm.experiments.store_lockstep import snapshots

    return snapshots(robot, n, seed, every)


def recorder(flash: Flash, geo: StoreGeometry) -> list[bytes]:
    """The store's bytes after every operation of ``flash`` from now on, as a growing list."""
    seen: list[bytes] = []
    flash.on_op = lambda _kind, _offset: seen.append(flash.read(geo.offset, geo.store_bytes))
    return seen


def load_region(store, data: bytes) -> None:
    """Put ``data`` into the store's region of its flash (a test's starting state)."""
    store.flash.mem[store.geo.offset:store.geo.offset + len(data)] = data


@functools.cache
def images() -> tuple[bytes, ...]:
    """Ten images of a run of ROBOT, the snapshots the store tests write."""
    return tuple(run_images(ROBOT, 10))


@functools.lru_cache(maxsize=256)
def accepts(image: bytes) -> bool:
    """Whether ROBOT's image check accepts ``image`` (the store's snapshot condition)."""
    from tinydsm.experiments.power_cuts import accepts_image

    return accepts_image(ROBOT, image)
