"""Snapshots of the SRAM image in flash: learned skills survive a power cut (docs/persistence.md).

The agent's whole state is its image (docs/image.md), so keeping what a robot learned is a
matter of storage. A *snapshot* is a ``SnapshotHeader`` (magic, format version, the image's
plan hash, a generation counter, the image's length, a CRC-32 over the header's other fields
and the image) followed by the image. The *store* is ``[persist] sectors`` 4 KiB sectors of
the RP2040's 2 MiB flash, cut into *slots*: a snapshot rounded up to 256-byte pages, as many
to a sector as fit (a snapshot larger than a sector takes whole sectors). Slots are written
in ring order, always one older than the newest snapshot, so the newest is never touched; a
slot that opens an *erase group* (the sectors erased together) is erased first, and a slot
that is not blank (a cut write) is skipped. The header page is programmed last. At boot the
valid snapshot with the highest generation wins; anything else is a clean start, reported.

``Flash`` is the chip as the store sees it: erase sets a sector to 0xFF, a program of a page
can only clear bits. ``PowerCut`` stops the n-th operation at a chosen point and leaves what a
real cut leaves, deterministically from its seed: an erase cut after ``point`` pages leaves
them 0xFF and the rest partially erased (old bits OR noise); a program cut at byte ``point``
leaves the bytes before it programmed, that byte partially programmed, the rest as they were.
The C++ runtime (csrc/src/persist.cpp) writes the same bytes in the same operations; the
equality tests drive both, and the Cortex-M0+ target, against this ``Flash``.
"""

from __future__ import annotations

import random
import zlib
from dataclasses import dataclass
from typing import Callable, Iterable, Protocol

from .errors import ConfigError, ImageError
from .layout import UINT32, Layout, align_up
from .params import FLASH_BYTES, FLASH_SECTOR, RobotConfig

__all__ = ["SNAPSHOT_HEADER", "SNAPSHOT_MAGIC", "SNAPSHOT_VERSION", "PAGE", "SECTOR", "ERASE_POINTS",
           "Flash", "PowerCut", "PowerLost", "StoreGeometry", "geometry", "min_sectors", "robot_geometry", "encode", "parse", "crc32",
           "Snapshot", "Boot", "Store", "SnapshotPolicy", "BOOT_RESTORED", "BOOT_EMPTY", "BOOT_PLAN_HASH",
           "BOOT_CORRUPT", "BOOT_IMAGE", "BOOT_REASONS", "LEARNING_EVENTS", "save_points"]

#: "TDSS" in memory: a snapshot's first word; and the version of its format.
SNAPSHOT_MAGIC = 0x5353_4454
SNAPSHOT_VERSION = 1
#: The header before the image. ``crc`` covers the five words before it and the image.
SNAPSHOT_HEADER = Layout("SnapshotHeader", [
    ("magic", UINT32), ("version", UINT32), ("plan_hash", UINT32), ("generation", UINT32),
    ("length", UINT32), ("crc", UINT32),
])
_CRC_AT = SNAPSHOT_HEADER.offset("crc")

#: RP2040 flash: program in 256-byte pages (bits 1 -> 0 only), erase 4 KiB sectors to 0xFF.
PAGE = 256
SECTOR = FLASH_SECTOR
#: An erase is cut after 0 .. 16 of its sector's pages were erased: 17 points.
ERASE_POINTS = SECTOR // PAGE + 1

#: Boot outcomes (dsm_persist_boot's codes): restored, or why the start is clean.
BOOT_RESTORED, BOOT_EMPTY, BOOT_PLAN_HASH, BOOT_CORRUPT, BOOT_IMAGE = range(5)
BOOT_REASONS = {BOOT_RESTORED: "restored", BOOT_EMPTY: "no snapshot in flash",
                BOOT_PLAN_HASH: "the snapshot's plan hash is not this firmware's",
                BOOT_CORRUPT: "no slot holds a valid snapshot (magic, version, length or CRC)",
                BOOT_IMAGE: "the snapshot's image fails the image check"}
#: The step events after which a snapshot is due: a skill's learned state changed.
LEARNING_EVENTS = ("discovered", "learned", "regressed")


def crc32(data: bytes | bytearray | memoryview, crc: int = 0) -> int:
    """CRC-32 (IEEE 802.3, reflected, as zlib and csrc/src/persist.cpp compute it)."""
    return zlib.crc32(data, crc)


# --- the flash chip ---------------------------------------------------------------------------


class PowerLost(Exception):
    """The power was cut during a flash operation: the code that ran it stops here."""


@dataclass(frozen=True)
class PowerCut:
    """Cut the ``op``-th flash operation (0-based, counted from when it is armed) at ``point``:
    pages erased (0 .. 16) for an erase, bytes programmed (0 .. 255) for a program. ``seed``
    makes what the cut leaves in the half-done bytes."""

    op: int
    point: int
    seed: int = 0

    def noise(self, n: int) -> bytes:
        return random.Random(self.seed * 1_000_003 + self.op * 4099 + self.point).randbytes(n)


class Memory(Protocol):
    """Bytes by slice: a bytearray, or the target's flash mapping."""

    def __getitem__(self, s: slice) -> bytes: ...
    def __setitem__(self, s: slice, data: bytes) -> None: ...


class Flash:
    """A NOR flash of ``size`` bytes with the RP2040's granularity, on ``mem`` (erased by
    default). ``ops`` counts erases and programs; ``log`` (a list, if set) records them as
    ("erase", offset) and ("program", offset); ``cut`` is the next power cut."""

    def __init__(self, size: int = FLASH_BYTES, mem: Memory | None = None) -> None:
        self.size = size
        self.mem: Memory = bytearray(b"\xff" * size) if mem is None else mem
        self.ops = 0
        self.cut: PowerCut | None = None
        self.log: list[tuple[str, int]] | None = None
        self.on_op: Callable[[str, int], None] | None = None

    def read(self, offset: int, n: int) -> bytes:
        return bytes(self.mem[offset:offset + n])

    def arm(self, cut: PowerCut | None) -> None:
        """Cut the power at ``cut`` (op counted from now), or never (None)."""
        self.cut, self.ops = cut, 0

    def _cut_now(self) -> PowerCut | None:
        cut = self.cut
        hit = cut is not None and cut.op == self.ops
        self.ops += 1
        return cut if hit else None

    def erase(self, offset: int) -> None:
        """Erase the 4 KiB sector at ``offset`` to 0xFF. Raises PowerLost when cut."""
        if offset % SECTOR or not 0 <= offset < self.size:
            raise ValueError(f"erase at {offset:#x}: not a sector of the {self.size:#x}-byte flash")
        if self.log is not None:
            self.log.append(("erase", offset))
        cut = self._cut_now()
        if cut is None:
            self.mem[offset:offset + SECTOR] = b"\xff" * SECTOR
        else:
            done = min(max(cut.point, 0), SECTOR // PAGE) * PAGE
            old = self.read(offset + done, SECTOR - done)
            rest = bytes(o | n for o, n in zip(old, cut.noise(len(old))))  # bits part-way to 1
            self.mem[offset:offset + SECTOR] = b"\xff" * done + rest
        if self.on_op is not None:
            self.on_op("erase", offset)
        if cut is not None:
            raise PowerLost(f"erase of {offset:#x} cut after {cut.point} pages")

    def program(self, offset: int, data: bytes) -> None:
        """Program one 256-byte page at ``offset``: each bit can only go 1 -> 0. Raises
        PowerLost when cut."""
        if offset % PAGE or len(data) != PAGE or not 0 <= offset <= self.size - PAGE:
            raise ValueError(f"program at {offset:#x} of {len(data)} bytes: not a page of the flash")
        if self.log is not None:
            self.log.append(("program", offset))
        cut = self._cut_now()
        old = self.read(offset, PAGE)
        new = bytes(o & d for o, d in zip(old, data))
        if cut is not None:
            b = min(max(cut.point, 0), PAGE - 1)
            partial = old[b] & (data[b] | cut.noise(1)[0])  # some of the byte's bits cleared
            new = new[:b] + bytes([partial]) + old[b + 1:]
        self.mem[offset:offset + PAGE] = new
        if self.on_op is not None:
            self.on_op("program", offset)
        if cut is not None:
            raise PowerLost(f"program of {offset:#x} cut at byte {cut.point}")


# --- the store's geometry and the snapshot's bytes ----------------------------------------------


@dataclass(frozen=True, kw_only=True)
class StoreGeometry:
    """Where the slots are: ``groups`` erase groups of ``group_bytes`` (one sector, or a large
    slot's sectors) from flash ``offset``, each holding ``per_group`` slots of ``slot_bytes``."""

    offset: int
    image_bytes: int
    record_bytes: int  #: header + image
    slot_bytes: int  #: the record rounded up to pages (to sectors past one sector)
    group_bytes: int
    per_group: int
    groups: int

    @property
    def slots(self) -> int:
        return self.groups * self.per_group

    @property
    def store_bytes(self) -> int:
        return self.groups * self.group_bytes

    @property
    def pages(self) -> int:
        """Pages a snapshot programs."""
        return align_up(self.record_bytes, PAGE) // PAGE

    def slot_offset(self, i: int) -> int:
        group, place = divmod(i, self.per_group)
        return self.offset + group * self.group_bytes + place * self.slot_bytes

    def opens_group(self, i: int) -> bool:
        return i % self.per_group == 0

    def slot_name(self, i: int) -> str:
        """A, B, ... by erase group, then the slot's place in it: "A", "A1", "A2", "B", ..."""
        group, place = divmod(i, self.per_group)
        name = chr(ord("A") + group) if group < 26 else f"S{group}"
        return name if place == 0 else f"{name}{place}"


def geometry(offset: int, store_bytes: int, image_bytes: int) -> StoreGeometry:
    """The slots of a store of ``store_bytes`` at ``offset`` for images of ``image_bytes``.

    Raises ValueError when the store holds fewer than two erase groups (a snapshot could
    then not be written without erasing the newest one)."""
    record = SNAPSHOT_HEADER.size + image_bytes
    if record <= SECTOR:
        slot, group = align_up(record, PAGE), SECTOR
    else:
        slot = group = align_up(record, SECTOR)
    groups = store_bytes // group
    if groups < 2:
        raise ValueError(f"{store_bytes // SECTOR} sectors hold {groups} erase group of {group // SECTOR} "
                         f"sectors; a {record}-byte snapshot needs two: set [persist] sectors = "
                         f"{2 * group // SECTOR} or more")
    return StoreGeometry(offset=offset, image_bytes=image_bytes, record_bytes=record, slot_bytes=slot,
                         group_bytes=group, per_group=group // slot, groups=groups)


def min_sectors(image_bytes: int) -> int:
    """The fewest sectors whose store holds two snapshots of images of ``image_bytes``: two of
    geometry's erase groups (a store of two sectors per started sector of the record always
    holds them, so geometry does not raise here)."""
    record = SNAPSHOT_HEADER.size + image_bytes
    return 2 * geometry(0, 2 * align_up(record, SECTOR), image_bytes).group_bytes // SECTOR


def robot_geometry(robot: RobotConfig, image_bytes: int) -> StoreGeometry:
    """The store of ``robot``'s ``[persist]`` table for its image. Raises ConfigError when
    its sectors cannot hold two snapshots."""
    p = robot.persist
    try:
        return geometry(p.offset, p.sectors * SECTOR, image_bytes)
    except ValueError as exc:
        raise ConfigError("persist.sectors", p.sectors, str(exc)) from None


def encode(image: bytes, plan_hash: int, generation: int) -> bytes:
    """A snapshot's bytes: the header, then the image."""
    head = bytearray(SNAPSHOT_HEADER.size)
    for name, v in (("magic", SNAPSHOT_MAGIC), ("version", SNAPSHOT_VERSION), ("plan_hash", plan_hash),
                    ("generation", generation), ("length", len(image))):
        head[SNAPSHOT_HEADER.offset(name):SNAPSHOT_HEADER.offset(name) + 4] = v.to_bytes(4, "little")
    crc = crc32(image, crc32(head[:_CRC_AT]))
    head[_CRC_AT:_CRC_AT + 4] = crc.to_bytes(4, "little")
    return bytes(head) + bytes(image)


@dataclass(frozen=True)
class Snapshot:
    """A slot's header, and whether its bytes are a whole snapshot (``ok``)."""

    ok: bool
    plan_hash: int
    generation: int
    image: bytes


def _word(raw: bytes, name: str) -> int:
    at = SNAPSHOT_HEADER.offset(name)
    return int.from_bytes(raw[at:at + 4], "little")


def parse(raw: bytes, image_bytes: int) -> Snapshot:
    """The snapshot a slot's bytes ``raw`` hold: ``ok`` when magic, version, length (this
    config's image size, inside the slot) and CRC are right. Never raises."""
    h = SNAPSHOT_HEADER.size
    if len(raw) < h:
        return Snapshot(False, 0, 0, b"")
    length = _word(raw, "length")
    ok = (_word(raw, "magic") == SNAPSHOT_MAGIC and _word(raw, "version") == SNAPSHOT_VERSION
          and length == image_bytes and length <= len(raw) - h)
    image = raw[h:h + length] if ok else b""
    ok = ok and crc32(image, crc32(raw[:_CRC_AT])) == _word(raw, "crc")
    return Snapshot(ok, _word(raw, "plan_hash"), _word(raw, "generation"), image)


# --- the store ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Boot:
    """What a boot found: the outcome (BOOT_*), the slot and generation restored (-1, 0 for a
    clean start) and the image (None for a clean start)."""

    outcome: int
    slot: int
    generation: int
    image: bytes | None
    slot_name: str = ""


class Store:
    """The snapshot store on ``flash``: ``boot`` finds the newest valid snapshot, ``save``
    writes the next. ``check(image)`` is the image check (``Agent.from_image``'s refusal as
    False); its RAM is the newest slot and generation, as the C++ store's."""

    def __init__(self, flash: Flash, geo: StoreGeometry, plan_hash: int,
                 check: Callable[[bytes], bool] = lambda image: True) -> None:
        self.flash, self.geo, self.plan_hash, self.check = flash, geo, plan_hash, check
        self.newest = -1  #: the slot of the highest generation in the store (any plan), -1 for none
        self.generation = 0  #: that generation

    def _slot(self, i: int) -> bytes:
        return self.flash.read(self.geo.slot_offset(i), self.geo.slot_bytes)

    def boot(self) -> Boot:
        """Scan every slot; the valid snapshot of this plan with the highest generation that the
        image check accepts wins. Failing that, the reason is the newest valid snapshot's (another
        plan's, or refused by the check), else whether any slot holds more than a blank header.
        O(store)."""
        g = self.geo
        self.newest, self.generation = -1, 0
        best: tuple[int, int, bytes] | None = None
        newest_verdict, seen_bad = BOOT_EMPTY, False
        for i in range(g.slots):
            raw = self._slot(i)
            snap = parse(raw, g.image_bytes)
            if not snap.ok:
                seen_bad = seen_bad or raw[:SNAPSHOT_HEADER.size] != b"\xff" * SNAPSHOT_HEADER.size
                continue
            verdict = (BOOT_PLAN_HASH if snap.plan_hash != self.plan_hash
                       else BOOT_IMAGE if not self.check(snap.image) else BOOT_RESTORED)
            if self.newest < 0 or snap.generation > self.generation:
                self.newest, self.generation, newest_verdict = i, snap.generation, verdict
            if verdict == BOOT_RESTORED and (best is None or snap.generation > best[1]):
                best = (i, snap.generation, snap.image)
        if best is not None:
            return Boot(BOOT_RESTORED, best[0], best[1], best[2], g.slot_name(best[0]))
        outcome = newest_verdict if self.newest >= 0 else BOOT_CORRUPT if seen_bad else BOOT_EMPTY
        return Boot(outcome, -1, 0, None)

    def _blank(self, i: int) -> bool:
        return self._slot(i) == b"\xff" * self.geo.slot_bytes

    def target(self) -> int:
        """The slot the next snapshot goes to: after the newest, skipping any that is not blank,
        up to the next slot that opens an erase group (never the newest's group)."""
        g = self.geo
        i = (self.newest + 1) % g.slots
        while not g.opens_group(i) and not self._blank(i):
            i = (i + 1) % g.slots
        return i

    def save(self, image: bytes) -> int:
        """Write ``image`` as the next generation; return its slot. Raises PowerLost when the
        power is cut (the store's RAM is then lost with the rest: boot again)."""
        g = self.geo
        if len(image) != g.image_bytes:
            raise ImageError("image", f"{len(image)} B", f"the store holds {g.image_bytes}-byte images")
        if not self.check(image):  # a failed step's partial writes never persist
            raise ImageError("image", "refused", "the image check refuses it: no snapshot written")
        if self.generation == 0xFFFF_FFFF:
            raise ImageError("snapshot.generation", self.generation, "the counter is spent")
        i = self.target()
        at = g.slot_offset(i)
        if g.opens_group(i):
            for s in range(0, g.group_bytes, SECTOR):
                self.flash.erase(at + s)
        record = encode(image, self.plan_hash, self.generation + 1)
        record += b"\xff" * (g.pages * PAGE - len(record))
        for p in [*range(1, g.pages), 0]:  # the header's page last: a torn write never looks whole
            self.flash.program(at + p * PAGE, record[p * PAGE:(p + 1) * PAGE])
        self.newest, self.generation = i, self.generation + 1
        return i


def save_points(store: Store) -> list[tuple[int, int]]:
    """Every (op, point) at which the power can be cut during the store's next save: each
    erase point of each sector erased, each byte of each page programmed. O(ops)."""
    g = store.geo
    erases = g.group_bytes // SECTOR if g.opens_group(store.target()) else 0
    points = [(op, p) for op in range(erases) for p in range(ERASE_POINTS)]
    points += [(erases + k, b) for k in range(g.pages) for b in range(PAGE)]
    return points


# --- the policy -----------------------------------------------------------------------------------


class SnapshotPolicy:
    """When to snapshot (docs/persistence.md): after a step whose events changed a skill's
    learned state, else once ``every_steps`` steps passed since the last snapshot."""

    def __init__(self, every_steps: int) -> None:
        self.every_steps = every_steps
        self.since = 0

    def due(self, events: Iterable[str]) -> bool:
        """Count one successful step with ``events`` ("kind:skill"); True when a snapshot is due."""
        self.since += 1
        return self.since >= self.every_steps or any(e.split(":")[0] in LEARNING_EVENTS for e in events)

    def saved(self) -> None:
        self.since = 0
