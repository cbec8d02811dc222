"""The C++ snapshot store (``dsm_persist_*`` of the host build) behind the model's ``Store`` interface.

``NativeStore(module, flash, geo)`` runs the runtime's store (csrc/src/persist.cpp) on a
``tinydsm.model.persist.Flash``: the flash is read through its bytes (the store's ``xip``) and
written only through two cffi callbacks, the flash's ``erase`` and ``program``, so a power
cut armed on the flash stops the C++ store where it stops the model's. ``boot()`` returns the
model's ``Boot``; ``save(image)`` returns the slot, or raises ``PowerLost`` when the armed cut
stopped it (DSM_E_FLASH) and ``NativeError`` on any other code. ``newest`` and
``generation`` are the store's RAM (``dsm_persist``), as the model's ``Store`` keeps them.
"""

from __future__ import annotations

from typing import Any

from tinydsm.model.persist import BOOT_RESTORED, PAGE, SECTOR, SNAPSHOT_HEADER, Boot, Flash, PowerLost, StoreGeometry

from .native import NativeError

__all__ = ["NativeStore", "FLASH_CODE"]

#: dsm_persist_save's code for a failed flash callback (DSM_E_FLASH, csrc/src/persist.hpp).
FLASH_CODE = 96


class NativeStore:
    """The host build's ``dsm_persist_*`` on ``flash``, a bytearray-backed Flash."""

    def __init__(self, module: Any, flash: Flash, geo: StoreGeometry) -> None:
        ffi, lib = module.ffi, module.lib
        self.ffi, self.lib, self.flash, self.geo = ffi, lib, flash, geo
        self._xip = ffi.from_buffer("uint8_t[]", flash.mem)

        @ffi.callback("uint8_t(void *, uint32_t)")
        def erase(_ctx: Any, offset: int) -> int:
            try:
                flash.erase(offset)
            except PowerLost:
                return 1
            return 0

        @ffi.callback("uint8_t(void *, uint32_t, const uint8_t *)")
        def program(_ctx: Any, offset: int, page: Any) -> int:
            try:
                flash.program(offset, bytes(ffi.buffer(page, PAGE)))
            except PowerLost:
                return 1
            return 0

        self._callbacks = (erase, program)  # kept alive as long as the store
        self.spec = ffi.new("dsm_flash *", {"ctx": ffi.NULL, "xip": self._xip, "offset": geo.offset,
                                            "sectors": geo.store_bytes // SECTOR, "erase": erase, "program": program})
        self.st = ffi.new("dsm_persist *")
        self.newest, self.generation = -1, 0

    def slots(self) -> int:
        """The slots the runtime's geometry gives this image (``dsm_persist_slots``)."""
        return self.lib.dsm_persist_slots(self.spec)

    def boot(self) -> Boot:
        image = bytearray(self.geo.image_bytes)
        code = self.lib.dsm_persist_boot(self.spec, self.ffi.from_buffer("uint8_t[]", image), len(image), self.st)
        if code:
            raise NativeError(code, "dsm_persist_boot")
        self.newest, self.generation = self.st.newest, self.st.generation
        if self.st.outcome != BOOT_RESTORED:
            return Boot(self.st.outcome, -1, 0, None)
        slot = self.st.restored
        at = self.geo.slot_offset(slot) + SNAPSHOT_HEADER.offset("generation")  # the restored header's
        generation = int.from_bytes(self.flash.read(at, 4), "little")
        return Boot(BOOT_RESTORED, slot, generation, bytes(image), self.geo.slot_name(slot))

    def save(self, image: bytes) -> int:
        self.st.newest, self.st.generation = self.newest, self.generation
        buf = bytearray(image)
        code = self.lib.dsm_persist_save(self.spec, self.ffi.from_buffer("uint8_t[]", buf), len(buf), self.st)
        if code == FLASH_CODE:
            raise PowerLost("the flash callback failed")
        if code:
            raise NativeError(code, "dsm_persist_save")
        self.newest, self.generation = self.st.newest, self.st.generation
        return self.newest
