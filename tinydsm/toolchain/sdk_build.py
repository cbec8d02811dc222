"""Build the generated Pico SDK firmware for the HIL, cached by the project's content.

The project is ``tinydsm generate``'s (tinydsm.codegen.pico.render_project) for the robot and the
run's seed, with its log on the link's TX (``[firmware] log = "link"``), so the HIL reads the
budget, boot, act and step lines where a base station would. It is configured with the SDK at
``PICO_SDK_PATH`` (offline: ``-DPICO_NO_PICOTOOL=1`` when no picotool is installed) and built
into ``build/hil-sdk/<key>/`` (or the user's cache: tinydsm.config.build_cache), the key
hashing every file of the project, the SDK's path and version and the compiler's and cmake's
versions, so an unchanged project is reused (a build takes about a minute; a cached one
nothing) and an updated SDK or toolchain builds afresh.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import shutil
import subprocess
from pathlib import Path

from tinydsm.codegen.pico import render_project
from tinydsm.model.errors import UsageError
from tinydsm.model.params import RobotConfig

from tinydsm.config import build_cache
from tinydsm.toolchain.native_build import first_error

__all__ = ["build", "hil_robot", "BUILD_ROOT"]

BUILD_ROOT = Path(__file__).resolve().parent.parent.parent / "build" / "hil-sdk"


def hil_robot(robot: RobotConfig) -> RobotConfig:
    """The robot as the HIL builds it: the same, with its log on the link."""
    return dataclasses.replace(robot, firmware=dataclasses.replace(robot.firmware, log="link"))


def _key(files: dict[str, bytes], sdk: str, defines: dict[str, str]) -> str:
    """16 hex digits over the project's files, the -D options, the SDK (its path and its
    version file, so an SDK updated in place is a new build) and the tools' versions."""
    version = Path(sdk, "pico_sdk_version.cmake")
    h = hashlib.sha256(str(Path(sdk).resolve()).encode() + repr(defines).encode())
    for name, data in files.items():
        h.update(name.encode() + b"\0" + len(data).to_bytes(8, "little") + data)
    for label, data in (("sdk version", version.read_bytes() if version.exists() else b""),
                        ("tools", "\0".join(build_cache.tool_id(t) for t in ("arm-none-eabi-gcc", "cmake")).encode())):
        h.update(label.encode() + b"\0" + len(data).to_bytes(8, "little") + data)
    return h.hexdigest()[:16]


def build(robot: RobotConfig, seed: int, sdk: str | None = None, *, root: Path | None = None,
          defines: dict[str, str] | None = None) -> Path:
    """The firmware's ELF for ``robot`` seeded with ``seed``; ``defines`` are cmake -D options
    (the test build's ``TINYDSM_HANG_AT_STEP``). Raises UsageError without an SDK or a
    toolchain, and naming PICO_SDK_PATH with cmake's first error when the build fails (the
    user's SDK: one of 1.x, or for another chip, or with a broken toolchain)."""
    sdk = sdk or os.environ.get("PICO_SDK_PATH")
    if not sdk or not Path(sdk, "external", "pico_sdk_import.cmake").exists():
        raise UsageError("PICO_SDK_PATH", sdk, "is not a Pico SDK 2.x checkout: set it, or give --firmware "
                                               "(a built firmware) or --test-firmware")
    for tool in ("cmake", "arm-none-eabi-gcc"):
        if shutil.which(tool) is None:
            raise UsageError("--firmware", None, f"{tool} is not installed: the firmware cannot be built")
    files = render_project(hil_robot(robot), seed)
    defines = dict(sorted((defines or {}).items()))
    key, entry = _key(files, sdk, defines), f"build/{robot.name}_firmware.elf"
    root = build_cache.root_for("hil-sdk", BUILD_ROOT, f"{key}/{entry}") if root is None else root
    out = root / key
    elf = out / entry

    def make(tmp: Path) -> None:
        for name, data in files.items():
            (tmp / "project" / name).parent.mkdir(parents=True, exist_ok=True)
            (tmp / "project" / name).write_bytes(data)
        picotool = [] if shutil.which("picotool") else ["-DPICO_NO_PICOTOOL=1"]
        env = {**os.environ, "PICO_SDK_PATH": sdk}
        for stage, cmd in (("configure", ["cmake", "-S", str(tmp / "project"), "-B", str(tmp / "build"), *picotool,
                                          *(f"-D{k}={v}" for k, v in defines.items())]),
                           ("build", ["cmake", "--build", str(tmp / "build"), "-j2"])):
            r = subprocess.run(cmd, capture_output=True, text=True, env=env)
            if r.returncode != 0:
                raise UsageError("PICO_SDK_PATH", sdk, f"the firmware's cmake {stage} failed (exit "
                                                       f"{r.returncode}): {first_error(r.stderr + r.stdout)}")
        # only the ELF is used from here on (a changed project is a new key, built afresh)

    build_cache.build_once(out, entry, make)
    return elf
