"""The DSM agent on the Cortex-M0+: the bare target image's mailbox, stepped in unicorn.

``TargetAgent(robot, seed)`` builds (or takes from the cache) the target image of
``robot`` (tinydsm/toolchain/target_build.py), loads it into a ``Target`` and runs
``dsm_target_init`` on its static ``dsm_image``. ``replay(poses)`` writes a step's
packets into the mailbox (``tdsm_poses``, ``tdsm_n_poses``), calls
``dsm_target_replay_step`` (the runtime's own ``dsm_replay_step``) and reads back the
step info, the actions and the whole image; ``target.last`` then holds the step's
instructions, cycles and stack high-water mark. The mailbox's sizes are read from the
ELF's symbols, so they are defined once (tinydsm/codegen/render.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from tinydsm.model.params import RobotConfig
from tinydsm.model.sas import Command, PosePacket, ScalarPacket

from .structs import c_struct, pack, unpack
from .target import CallStats, Target

__all__ = ["TargetStep", "TargetAgent", "TargetStepError", "target_for"]


class TargetStepError(RuntimeError):
    """The target's step returned a code."""

    def __init__(self, code: int, what: str) -> None:
        from tinydsm.toolchain.native import STEP_CODES

        self.code = code
        super().__init__(f"{what}: target code {code} ({STEP_CODES.get(code, 'allocator or spec')})")


@dataclass(frozen=True, kw_only=True)
class TargetStep:
    """What one step did on the target, as dsm_step_info says it, and what it cost."""

    step: int
    selected: int
    f_new: int
    learning: bool
    accepted: bool
    codes: list[tuple[int, int]]  #: the events (code, skill), at most 64
    n_events: int
    n_poses: int
    pool_count: int
    actions: list[tuple[Command, ...]]
    n_scalars: int = 0
    cost: CallStats


_TARGETS: dict[tuple[RobotConfig, str], Target] = {}


def target_for(robot: RobotConfig, *, divider: str = "libgcc") -> Target:
    """The loaded target image of ``robot``, built once and loaded once per process. Raises
    BuildError (one line) when it cannot be built: no ARM compiler, or a source it refuses."""
    key = (robot, divider)
    if key not in _TARGETS:
        from tinydsm.toolchain import target_build
        from tinydsm.toolchain.native_build import build_errors

        with build_errors():
            elf = target_build.build(robot).elf
        _TARGETS[key] = Target(elf, divider=divider)
    return _TARGETS[key]


class TargetAgent:
    """The C++ agent of ``robot`` on the Cortex-M0+ image, seeded. Not thread-safe: one
    per Target at a time (the image is the target's static array)."""

    def __init__(self, robot: RobotConfig, seed: int, *, target: Target | None = None) -> None:
        self.target = target or target_for(robot)
        t = self.target
        self._image_at, self.image_bytes = t.symbols["dsm_image"], t.sizes["dsm_image"]
        self._poses_at, self._n_poses_at = t.symbols["tdsm_poses"], t.symbols["tdsm_n_poses"]
        self.max_poses = t.sizes["tdsm_poses"] // c_struct("dsm_pose").size
        self.max_scalars = t.sizes["tdsm_scalars"] // c_struct("dsm_scalar").size
        self._actions_at, self._info_at = t.symbols["tdsm_actions"], t.symbols["tdsm_info"]
        self._scalars_at, self._n_scalars_at = t.symbols["tdsm_scalars"], t.symbols["tdsm_n_scalars"]
        self._n = len(robot.sas_actuators)  # the commands of one action (DSM_N_ACTUATORS)
        self._info_bytes = c_struct("dsm_step_info").size
        code, _ = t.call("dsm_target_init", seed & 0xFFFF_FFFF, seed >> 32)
        if code & 0xFF:
            raise TargetStepError(code & 0xFF, "dsm_target_init")

    @property
    def image(self) -> bytes:
        """The whole DSM image in target SRAM, read now. O(image)."""
        return self.target.read(self._image_at, self.image_bytes)

    def replay(self, poses: Sequence[PosePacket], scalars: Sequence[ScalarPacket] = (), *,
               entry: str = "dsm_target_replay_step") -> TargetStep:
        """One step on recorded packets. Raises TargetStepError on a code (ValueError when
        the step has more packets than the mailbox holds), TargetFault when the code faults."""
        if len(poses) > self.max_poses or len(scalars) > self.max_scalars:
            raise ValueError(f"{len(poses)} pose and {len(scalars)} scalar packets: the target mailbox holds "
                             f"{self.max_poses} and {self.max_scalars}")
        t = self.target
        t.write(self._poses_at, b"".join(pack("dsm_pose", x=p.x, y=p.y, psi=p.psi, seq=p.seq) for p in poses))
        t.write(self._n_poses_at, len(poses).to_bytes(4, "little"))
        t.write(self._scalars_at, b"".join(pack("dsm_scalar", value=p.value, seq=p.seq) for p in scalars))
        t.write(self._n_scalars_at, len(scalars).to_bytes(4, "little"))
        code, _ = t.call(entry)
        cost = t.last
        if code & 0xFF:
            raise TargetStepError(code & 0xFF, entry)
        info = unpack("dsm_step_info", t.read(self._info_at, self._info_bytes))
        n = self._n
        raw = t.read(self._actions_at, 8 * n * info["n_actions"])
        cmds = [unpack("dsm_command", raw[8 * j:8 * j + 8]) for j in range(n * info["n_actions"])]
        acts = [tuple(Command(cmds[n * j + i]["value"], cmds[n * j + i]["tau_ms"]) for i in range(n))
                for j in range(info["n_actions"])]
        events = [(e["code"], e["skill"]) for e in info["events"][:min(info["n_events"], 64)]]
        return TargetStep(step=info["step"], selected=info["selected"], f_new=info["f_new"],
                          learning=bool(info["learning"]), accepted=bool(info["accepted"]), codes=events,
                          n_events=info["n_events"], n_poses=info["n_poses"], pool_count=info["pool_count"],
                          actions=acts, cost=cost, n_scalars=info["n_scalars"])
