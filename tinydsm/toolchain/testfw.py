"""Build the HIL test firmware: the DSM loop on bare registers, no SDK, no ROM call.

The image is the runtime (``csrc/``), the robot's generated tables, the generated firmware
headers and frame parser (``tinydsm.codegen.pico``: ``dsm_firmware.hpp``, ``uart_frame.*``, the very
files ``tinydsm generate`` writes) and ``testfw/startup.cpp`` + ``testfw/main.cpp``, compiled by
arm-none-eabi-g++ with the runtime's strict target flags and linked by the bare image's
linker script (``tinydsm/codegen/templates/target/link.ld.j2``). rp2040js starts it at its reset vector,
without the bootrom, so ``tinydsm hil``'s bridge, pacing, motor measurement and lockstep are
tested wherever the ARM compiler and node are. Cached in ``build/hil-testfw/<key>/`` (or the
user's cache: tinydsm.config.build_cache) by the hash of every input, like
tinydsm.toolchain.target_build.
"""

from __future__ import annotations

import hashlib
import subprocess
from pathlib import Path

from tinydsm.codegen import render_all, render_target
from tinydsm.codegen.pico import firmware_routes, render_project
from tinydsm.model.errors import ConfigError
from tinydsm.model.params import RobotConfig
from tinydsm.config import build_cache
from tinydsm.toolchain.elf import HEAP_FUNCTIONS
from tinydsm.toolchain.native_build import CSRC, include_flags
from tinydsm.toolchain.target_build import CXX, LINK_FLAGS, TARGET_CXXFLAGS, available

__all__ = ["build", "available", "SOURCES", "BUILD_ROOT"]

_HERE = Path(__file__).resolve().parent
#: The test firmware's own sources.
SOURCES = (_HERE / "testfw" / "startup.cpp", _HERE / "testfw" / "main.cpp")
#: The generated firmware files it shares with the Pico SDK project.
_SHARED = ("generated/dsm_firmware.hpp", "src/uart_frame.hpp", "src/uart_frame.cpp", "src/log_lines.hpp",
           "src/log_lines.cpp", "src/pwm.hpp", "src/link.hpp", "src/motors.hpp")
#: What log_lines.cpp writes its lines with; main.cpp implements it on the UART.
_STDIO = ("puts",)
BUILD_ROOT = _HERE.parent.parent / "build" / "hil-testfw"


def _run(cmd: list[str]) -> None:
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        raise subprocess.CalledProcessError(result.returncode, cmd, result.stdout, result.stderr)


def build(robot: RobotConfig, seed: int | None = None, *, root: Path | None = None) -> Path:
    """The test firmware's ELF for ``robot`` (its DSM seeded with ``seed``, default the
    experiments' default), from the cache or built (about 2 s). Raises FileNotFoundError
    without the compiler, subprocess.CalledProcessError with its output on a failure,
    ConfigError for a body with an LED or an ADC sensor (it drives motors and reads the pose
    link only: the Pico SDK firmware drives the rest)."""
    routes = firmware_routes(robot)
    extra = [f"LED {n}" for n, _ in routes.leds] + [f"ADC sensor {n}" for n, _ in routes.adcs]
    if extra:
        raise ConfigError("--test-firmware", robot.name, f"the bare test firmware drives motors and reads the pose "
                                                         f"link only, and this robot has {', '.join(extra)}: run "
                                                         f"the Pico SDK firmware (PICO_SDK_PATH, RP2040_BOOTROM)")
    if not available():
        raise FileNotFoundError(f"{CXX} is not installed (scripts/toolchain installs it)")
    project = render_project(robot, seed=seed)
    files = {f"gen/{n}": t.encode() for n, t in render_all(robot).items()}
    files |= {f"gen/{Path(p).name}": project[p] for p in _SHARED}
    files["gen/link.ld"] = render_target(robot)["link.ld"].encode()
    files |= {f"csrc/{p.relative_to(CSRC).as_posix()}": p.read_bytes()
              for p in sorted(CSRC.rglob("*")) if p.suffix in (".h", ".hpp", ".cpp")}
    files |= {f"testfw/{p.name}": p.read_bytes() for p in SOURCES}
    h = hashlib.sha256()
    for name, data in sorted(files.items()):
        h.update(name.encode() + b"\0" + len(data).to_bytes(8, "little") + data)
    h.update("\0".join(TARGET_CXXFLAGS + LINK_FLAGS).encode())
    h.update(build_cache.tool_id(CXX).encode())
    key = h.hexdigest()[:16]
    root = build_cache.root_for("hil-testfw", BUILD_ROOT, f"{key}/firmware.elf") if root is None else root
    out = root / key

    def make(tmp: Path) -> None:
        gen = tmp / "gen"
        gen.mkdir()
        for name, data in files.items():
            if name.startswith("gen/"):
                (tmp / name).write_bytes(data)
        sources = [*sorted(CSRC.rglob("*.cpp")), *sorted(gen.glob("*.cpp")), *SOURCES]
        objects = []
        for i, src in enumerate(sources):
            obj = tmp / f"{i:03d}_{src.stem}.o"
            _run([CXX, *TARGET_CXXFLAGS, *include_flags(), f"-I{gen}", "-c", str(src), "-o", str(obj)])
            objects.append(str(obj))
        _run([CXX, *LINK_FLAGS, f"-T{gen / 'link.ld'}", *(f"-Wl,--wrap={n}" for n in HEAP_FUNCTIONS),
              *(f"-Wl,--wrap={n}" for n in _STDIO), *objects,
              "-o", str(tmp / "firmware.elf")])

    build_cache.build_once(out, "firmware.elf", make)
    return out / "firmware.elf"
