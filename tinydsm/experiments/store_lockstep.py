"""The model's snapshot store against the C++ runtime's, for one robot config (docs/persistence.md).

``assert_store_identical(robot, writes, cut)`` writes ``writes`` snapshots of a development of
``robot`` into two simulated flashes, one through the model's ``Store`` and one through the
host build's ``dsm_persist_save`` (tinydsm/toolchain/native_store.py), then one more cut by
the power at ``cut`` (the op-th flash operation of that write, at its point), and boots both.
After every flash operation the two stores' bytes must be equal, and so must the slots each
write chose and what each boot found (outcome, slot, generation, image). The first difference
raises ``StoreDiverged``, an AssertionError naming the write, the operation, the flash byte
and both values. It is the entry point of a user's own tests of the store on their robot,
whose slots may lie otherwise than the built-in robot's (docs/verify.md).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from tinydsm.config.robot import load_robot
from tinydsm.model.agent import Agent
from tinydsm.model.errors import ConfigError
from tinydsm.model.params import RobotConfig
from tinydsm.model.persist import Boot, Flash, PowerCut, PowerLost, Store, StoreGeometry, robot_geometry
from tinydsm.sim.world import World

from .power_cuts import accepts_image

__all__ = ["StoreDiverged", "assert_store_identical", "snapshots", "MAX_WRITES"]

#: The most snapshots one check writes before its cut (a store of 64 sectors has at most 1,024 slots).
MAX_WRITES = 4096


class StoreDiverged(AssertionError):
    """The C++ store left the model's; the message says where."""


def snapshots(robot: RobotConfig, n: int, seed: int = 1, every: int = 2, world: Any = None) -> list[bytes]:
    """``n`` images of a development of ``robot`` in ``world`` (default: the simulated one), one
    every ``every`` steps, the first the fresh image. O(n * every) steps."""
    agent = Agent(robot, seed)
    world = world if world is not None else World.for_robot(robot, seed)
    out = [bytes(agent.memory.sram)]
    while len(out) < n:
        for _ in range(every):
            agent.step(world)
            world.reset_if_near_wall()
        out.append(bytes(agent.memory.sram))
    return out


def _boot_of(b: Boot) -> tuple:
    return b.outcome, b.slot, b.generation, b.image


def _first_byte(a: bytes, b: bytes, base: int, what: str = "flash") -> str:
    off = next(i for i in range(len(a)) if a[i] != b[i])
    return f"{what} byte {base + off:#x}: Python {a[off]:#04x}, C++ {b[off]:#04x}"


def assert_store_identical(robot: RobotConfig | str | Path, writes: int, cut: tuple[int, int] | None = None, *,
                           seed: int = 1, module: Any = None, world: Any = None) -> int:
    """Write ``writes`` snapshots on both stores, then one more cut at ``cut`` = (op, point)
    (pages erased 0..16 of an erase, bytes programmed 0..255 of a program; an op past the
    write's last is no cut), boot, then write and boot once more (the store works after the
    cut); returns the flash operations compared. ``robot``: a config or its TOML's path;
    ``seed``: the development's the snapshots come from, and the cut's half-written bits;
    ``module``: its built runtime (default: built, then cached); ``world``: the world the
    snapshots' development runs in (default: the simulated one; a robot with a type of its own
    needs its own, as verify.assert_identical does). Raises StoreDiverged at the
    first difference, ConfigError for a ``writes`` or ``cut`` out of range."""
    from tinydsm.toolchain.native import module_for
    from tinydsm.toolchain.native_store import NativeStore

    if not isinstance(robot, RobotConfig):
        robot = load_robot(robot)
    if not 0 <= writes <= MAX_WRITES:
        raise ConfigError("writes", writes, f"must be in [0, {MAX_WRITES}]")
    if cut is not None and (cut[0] < 0 or not 0 <= cut[1] <= 255):
        raise ConfigError("cut", cut, "must be (op >= 0, point in [0, 255])")
    images = snapshots(robot, min(writes, 16) + 2, seed, world=world)  # the writes cycle through a few images
    geo = robot_geometry(robot, len(images[0]))
    module = module or module_for(robot)
    plan_hash = Agent(robot, seed).state.get("plan_hash")
    py = Store(Flash(), geo, plan_hash, lambda im: accepts_image(robot, im))
    cc = NativeStore(module, Flash(), geo)
    if cc.slots() != geo.slots:
        raise StoreDiverged(f"store of {robot.name}: slots: Python {geo.slots}, C++ {cc.slots()}")
    ops = _Ops(robot.name, py.flash, cc.flash, geo)
    ops.same_boot("the first boot", py.boot(), cc.boot(), py, cc)
    for i in range(writes):
        ops.write(f"write {i}", py, cc, images[i % (len(images) - 1)])
    if cut is not None:
        py.flash.arm(PowerCut(cut[0], cut[1], seed=seed))
        cc.flash.arm(PowerCut(cut[0], cut[1], seed=seed))
        ops.write(f"write {writes}, cut at operation {cut[0]} point {cut[1]}", py, cc, images[-1])
        py.flash.arm(None)
        cc.flash.arm(None)
    what = "the boot after the cut" if cut is not None else "the boot"
    ops.same_boot(what, py.boot(), cc.boot(), py, cc)
    ops.write(f"the write after {what}", py, cc, images[0])
    ops.same_boot("the boot after that write", py.boot(), cc.boot(), py, cc)
    return ops.count


class _Ops:
    """The two flashes' store bytes after every operation, compared as they come."""

    def __init__(self, name: str, a: Flash, b: Flash, geo: StoreGeometry) -> None:
        self.name, self.geo, self.count = name, geo, 0
        self.seen: tuple[list[tuple[str, int, bytes]], list[tuple[str, int, bytes]]] = ([], [])
        for flash, seen in zip((a, b), self.seen):
            flash.on_op = lambda kind, at, f=flash, s=seen: s.append((kind, at, f.read(geo.offset, geo.store_bytes)))

    def _fail(self, what: str) -> None:
        raise StoreDiverged(f"store of {self.name}: {what}")

    def write(self, what: str, py: Store, cc: Any, image: bytes) -> None:
        outcome = []
        for store in (py, cc):
            try:
                outcome.append(store.save(image))
            except PowerLost:
                outcome.append("cut")
        a, b = self.seen
        for k, (x, y) in enumerate(zip(a, b)):
            if x[:2] != y[:2]:
                self._fail(f"{what}: operation {k}: Python {x[0]} at {x[1]:#x}, C++ {y[0]} at {y[1]:#x}")
            if x[2] != y[2]:
                self._fail(f"{what}: after operation {k} ({x[0]} at {x[1]:#x}): "
                           f"{_first_byte(x[2], y[2], self.geo.offset)}")
        if len(a) != len(b):
            self._fail(f"{what}: flash operations: Python {len(a)}, C++ {len(b)}")
        if outcome[0] != outcome[1]:
            self._fail(f"{what}: Python {outcome[0]}, C++ {outcome[1]} (the slot written, or the cut)")
        self.count += len(a)
        a.clear()
        b.clear()

    def same_boot(self, what: str, x: Boot, y: Boot, py: Store, cc: Any) -> None:
        if _boot_of(x) != _boot_of(y):
            show = lambda v: f"outcome {v.outcome}, slot {v.slot_name or v.slot}, generation {v.generation}"  # noqa: E731
            if (x.outcome, x.slot, x.generation) == (y.outcome, y.slot, y.generation):
                self._fail(f"{what}: the restored images differ: {_first_byte(x.image, y.image, 0, 'image')}")
            self._fail(f"{what}: Python {show(x)}; C++ {show(y)}")
        if (py.newest, py.generation) != (cc.newest, cc.generation):
            self._fail(f"{what}: the store's newest slot and generation: Python {py.newest}, {py.generation}; "
                       f"C++ {cc.newest}, {cc.generation}")
