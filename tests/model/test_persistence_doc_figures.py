"""The figures docs/persistence.md quotes of the snapshot's format, the flash, the store's defaults,
the power cuts swept and the other robots' slots, each read from the one definition it quotes.
(The built-in robot's slots and the largest store: test_persist.py; the costs:
tests/toolchain/test_persist_costs.py.)"""

from __future__ import annotations

from pathlib import Path

from tinydsm.config.robot import load_robot
from tinydsm.model import persist
from tinydsm.model.agent import memory_map
from tinydsm.model.params import FLASH_BYTES, FLASH_SECTOR, PERSIST_SECTORS, PersistConfig

ROOT = Path(__file__).resolve().parents[2]
TEXT = " ".join((ROOT / "docs" / "persistence.md").read_text().split())
WORDS = {1: "one", 2: "two", 3: "three", 4: "four", 5: "five", 6: "six"}


def _geometry(robot):
    return persist.robot_geometry(robot, len(memory_map(robot).sram))


def test_the_header_is_the_model_s():
    h = persist.SNAPSHOT_HEADER
    words = h.size // 4
    assert all(f.type.name == "uint32_t" for f in h) and len(list(h)) == words
    assert f"A `SnapshotHeader` ({WORDS[words]} uint32, {h.size} bytes," in TEXT
    assert persist.SNAPSHOT_MAGIC.to_bytes(4, "little") == b"TDSS"
    assert f'| `magic` | `0x{persist.SNAPSHOT_MAGIC:08X}`, "TDSS" in memory |' in TEXT
    assert f"| `version` | the snapshot format, {persist.SNAPSHOT_VERSION} |" in TEXT
    assert f"of the {WORDS[words - 1]} words above and of the image |" in TEXT


def test_the_flash_and_the_store_s_defaults_are_the_model_s():
    assert (f"RP2040 flash (W25Q16JV, {FLASH_BYTES >> 20} MiB) erases {FLASH_SECTOR // 1024} KiB sectors to 0xFF "
            f"and programs {persist.PAGE}-byte pages") in TEXT
    d = PersistConfig()
    assert d.sectors == PERSIST_SECTORS and d.offset == FLASH_BYTES - d.sectors * FLASH_SECTOR
    assert f"The store is `[persist] sectors` sectors (default {d.sectors}, sized for the wear goal below" in TEXT
    assert f"refuses an offset that is not a multiple of {FLASH_SECTOR} or a store that ends past the 2 MiB" in TEXT
    assert f"once `[persist] every_steps` steps (default {d.every_steps}, about a minute)" in TEXT


def test_every_steps_is_about_a_minute_of_the_built_in_robot():
    """The built-in robot's steps over a 15-minute development (tinydsm run's, seed 1)."""
    from tinydsm.config.experiment import ExperimentConfig
    from tinydsm.experiments.development import Development

    minutes = 15.0
    steps = sum(1 for _ in Development(load_robot(), ExperimentConfig(minutes=minutes, seed=1)).rows())
    every_s = PersistConfig().every_steps * minutes * 60 / steps
    assert 45 <= every_s <= 75, every_s  # "about a minute"


def test_a_refused_save_s_code_is_the_runtime_s():
    header = (ROOT / "csrc" / "include" / "tinydsm.h").read_text()
    code = int(header.split("DSM_E_IMAGE_REFUSED = ", 1)[1].split(",", 1)[0])
    assert f"`dsm_persist_save` refuses such an image with {code} IMAGE_REFUSED and writes nothing" in TEXT


def test_the_cuts_swept_are_the_save_points_of_the_built_in_store():
    g = _geometry(load_robot())
    pages = persist.SECTOR // persist.PAGE
    assert persist.ERASE_POINTS == pages + 1
    assert f"**An erase** is cut after `point` of its {pages} pages were erased ({persist.ERASE_POINTS} points)" in TEXT
    blank, erasing = g.pages * persist.PAGE, persist.ERASE_POINTS + g.pages * persist.PAGE
    assert (f"every erase point and every programmed byte of one write into a blank slot ({blank:,} cuts) and "
            f"of one write that erases ({erasing:,} cuts)") in TEXT


def test_the_other_robots_slots_are_their_geometry_s():
    from tinydsm.plan.scale import with_copies

    examples = ROOT / "examples"
    g = _geometry(load_robot(examples / "led-and-motors.toml"))
    unused = persist.SECTOR - g.per_group * g.slot_bytes
    assert (f"`examples/led-and-motors.toml` ({g.slot_bytes:,} B, {WORDS[g.per_group]} a sector, the sector's last "
            f"{unused} bytes unused)") in TEXT
    g = _geometry(load_robot(examples / "millirobot-led.toml"))
    assert f"`examples/millirobot-led.toml` ({g.slot_bytes:,} B, {WORDS[g.per_group]} a sector)" in TEXT
    copies = 40
    g = _geometry(with_copies(load_robot(), "ML", copies))
    assert f"the built-in robot with {copies} copies of ML (a slot of {WORDS[g.group_bytes // persist.SECTOR]} sectors)" in TEXT
    g = _geometry(load_robot())
    assert f"the built-in robot's {WORDS[g.per_group]} {g.slot_bytes:,}-byte slots a sector" in TEXT
