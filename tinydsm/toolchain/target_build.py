"""Build the bare test image of the runtime for the RP2040, cached by a content hash.

The image is every ``csrc/`` source (the unit-test hooks of ``csrc/test/`` too, which the
emulator's equality tests call; ``unit_hooks=False`` leaves them out, as the firmware does,
for the core's own flash) and every generated source of the robot, compiled by
``arm-none-eabi-g++`` with ``TARGET_CXXFLAGS`` (the strict flags of the runtime plus
per-function sections), and the rendered startup, linked by the rendered linker script
(tinydsm/codegen/templates/target/) with ``-nostartfiles --gc-sections``. Every function of
``csrc/include/tinydsm.h`` and ``tinydsm_test.h`` (with the hooks) is kept (``-Wl,--undefined=``), so a
function added there is in the image with no change here. (The SDK firmware that
``tinydsm generate`` writes has no test hook: tinydsm/codegen/pico.py.) Heap functions are trapped at link time (``--wrap``): a
reference to one fails the link, reported as a HeapError naming it. The image and its
``-fstack-usage`` files land in ``build/target/<key>/``, ``key`` hashing every input; each runtime
object is cached too (``tinydsm.toolchain.object_cache``), so another robot's image compiles only
what its rendered files change.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

from tinydsm.codegen import render_all, render_target
from tinydsm.config import build_cache
from tinydsm.model.params import RobotConfig

from . import object_cache
from .c_api import HEADER, functions
from .elf import HEAP_FUNCTIONS, HeapError
from .native_build import CSRC, TARGET_FLAGS, include_flags

__all__ = ["CXX", "BUILD_ROOT", "ENTRY_POINTS", "TARGET_CXXFLAGS", "LINK_FLAGS", "TargetBuild", "available", "build",
           "stack_usage"]

_ROOT = Path(__file__).resolve().parents[2]  # the checkout: csrc/ and build/ beside tinydsm/
#: Where images are cached (git-ignored), when the user may write it (build_cache).
BUILD_ROOT = _ROOT / "build" / "target"
CXX = os.environ.get("ARM_CXX", "arm-none-eabi-g++")
#: The runtime's target flags, plus what a linked image needs.
TARGET_CXXFLAGS = (*TARGET_FLAGS, "-ffunction-sections", "-fdata-sections", "-fstack-usage")
#: The link: no crt0 (the startup is rendered), unreferenced sections dropped.
LINK_FLAGS = ("-mcpu=cortex-m0plus", "-mthumb", "-nostartfiles", "-Wl,--gc-sections")
#: The image's own entry points (tinydsm/codegen/templates/target/mailbox.cpp.j2), kept like the C API.
ENTRY_POINTS = ("dsm_target_init", "dsm_target_replay_step", "dsm_target_step")
_UNDEFINED_WRAP = re.compile(r"undefined reference to `__wrap_(\w+)'")


@dataclass(frozen=True, kw_only=True)
class TargetBuild:
    """A built image: where it is and what it was built from."""

    elf: Path  #: the linked image
    dir: Path  #: its folder (the map file and the .su files too)
    key: str  #: the content hash of every input


def available() -> bool:
    """Whether the ARM compiler is on PATH."""
    return shutil.which(CXX) is not None


def _key(files: dict[str, bytes], extra: tuple[Path, ...], keep: tuple[str, ...], trap_heap: bool) -> str:
    h = hashlib.sha256()

    def part(label: str, data: bytes) -> None:
        h.update(label.encode() + b"\0" + len(data).to_bytes(8, "little") + data)

    for name, data in files.items():
        part(name, data)
    for p in extra:
        part(f"extra:{p.name}", p.read_bytes())
    part("keep", "\0".join(keep).encode())
    part("flags", "\0".join(TARGET_CXXFLAGS + LINK_FLAGS + (("trap",) if trap_heap else ())).encode())
    part("tools", build_cache.tool_id(CXX).encode())
    return h.hexdigest()


def build(robot: RobotConfig, *, extra_sources: tuple[Path, ...] = (), keep: tuple[str, ...] = (),
          trap_heap: bool = True, root: Path | None = None, csrc: Path | None = None,
          unit_hooks: bool = True, api: tuple[str, ...] | None = None) -> TargetBuild:
    """The image for ``robot``, from the cache or freshly built (a few seconds).

    ``extra_sources`` are compiled into the image with the same flags and ``keep`` names
    more symbols to keep (the tests' probes); ``csrc`` replaces the runtime's sources (a
    mutant's, in the tests); ``unit_hooks=False`` builds without ``csrc/test/`` and keeps only
    tinydsm.h's functions; ``api`` keeps only the C API functions it names, so that
    ``unit_hooks=False, api=pico.RUNTIME_CALLS`` is the runtime as the firmware links it (the
    DSM core: what the firmware's calls reach, and the image's mailbox entry points).
    Raises ValueError for a name in ``api`` that no header built declares, HeapError when a heap function is
    reachable (with ``trap_heap``), subprocess.CalledProcessError with the compiler's or
    linker's output on any other failure, FileNotFoundError when the compiler is missing,
    build_cache.CacheError when no cache folder may be written.
    The build happens in a temporary folder renamed into place, so a failed or concurrent
    build never leaves a half-written image in the cache.
    """
    declared = tuple(f.name for f in (functions() if unit_hooks else functions((HEADER,))))
    if api is not None and (unknown := sorted(set(api) - set(declared))):
        raise ValueError(f"api: {', '.join(unknown)} is no function of the C API built here")
    if not available():
        raise FileNotFoundError(f"{CXX} is not installed (scripts/toolchain installs it)")
    src_root = CSRC if csrc is None else Path(csrc)
    generated = render_all(robot)
    target = render_target(robot)
    runtime = [p for p in sorted(src_root.rglob("*")) if p.suffix in (".h", ".hpp", ".cpp")
               and (unit_hooks or p.relative_to(src_root).parts[0] != "test")]
    files = {f"src:{p.relative_to(src_root).as_posix()}": p.read_bytes() for p in runtime}
    files |= {f"gen:{n}": t.encode() for n, t in generated.items()}
    files |= {f"target:{n}": t.encode() for n, t in target.items()}
    extra = tuple(Path(p) for p in extra_sources)
    keep = (declared if api is None else tuple(api)) + ENTRY_POINTS + tuple(keep)
    key = _key(files, extra, keep, trap_heap)
    root = build_cache.root_for("target", BUILD_ROOT, f"{key[:16]}/image.elf") if root is None else root
    out_dir = root / key[:16]

    def make(tmp: Path) -> None:
        gen = tmp / "gen"
        gen.mkdir()
        for name, text in {**generated, **target}.items():
            (gen / name).write_text(text)
        sources = [*(p for p in runtime if p.suffix == ".cpp"), *sorted(p for p in gen.iterdir() if p.suffix == ".cpp"),
                   *extra]
        objects = []
        tool = build_cache.tool_id(CXX)
        for src in sources:
            stem = src.relative_to(src_root).as_posix() if src.is_relative_to(src_root) else src.name
            obj = tmp / (stem.replace("/", "_") + ".o")
            object_cache.compile_object([CXX, *TARGET_CXXFLAGS, *include_flags(src_root), f"-I{gen}"], src, obj,
                                        build_dir=tmp, cache=root / object_cache.FOLDER, tool_id=tool, cwd=tmp)
            objects.append(str(obj))
        wraps = [f"-Wl,--wrap={name}" for name in HEAP_FUNCTIONS] if trap_heap else []
        link = [CXX, *LINK_FLAGS, f"-T{gen / 'link.ld'}", f"-Wl,-Map={tmp / 'image.map'}",
                *(f"-Wl,--undefined={name}" for name in keep), *wraps, *objects, "-o", str(tmp / "image.elf")]
        result = subprocess.run(link, capture_output=True, text=True)
        if result.returncode != 0:
            trapped = sorted(set(_UNDEFINED_WRAP.findall(result.stderr)))
            if trapped:
                raise HeapError(f"{robot.name} target image", trapped)
            raise subprocess.CalledProcessError(result.returncode, link, result.stdout, result.stderr)
        (tmp / "KEY").write_text(key + "\n")

    build_cache.build_once(out_dir, "image.elf", make)
    return TargetBuild(elf=out_dir / "image.elf", dir=out_dir, key=key)


def stack_usage(built: TargetBuild) -> dict[str, int]:
    """Each function's own frame in bytes, from gcc's ``-fstack-usage`` files, by the name
    gcc prints (``dsm_rng_below`` for C API functions). O(functions)."""
    out: dict[str, int] = {}
    for su in sorted(built.dir.glob("*.su")):
        for line in su.read_text().splitlines():
            where, nbytes, _kind = line.rsplit("\t", 2)
            name = where.split(":", 3)[-1]
            name = name.split("(")[0].split()[-1]  # "uint32_t dsm_rng_below(dsm_rng*, uint32_t)"
            out[name] = max(out.get(name, 0), int(nbytes))
    return out


#: An input section in the linker map: its name (on its own line when long), address, size and object.
_MAP_SECTION = re.compile(r"^ (\.\S+|COMMON)?\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S+\.(?:o|a\(.+\.o\)))$", re.M)


def flash_by_object(built: TargetBuild) -> dict[str, int]:
    """The image's flash (.text, .rodata and .data's load) per object, from the linker map:
    ``src_agent.cpp.o`` for csrc/src/agent.cpp, ``libgcc.a(_udivsi3.o)`` for a library's.
    The bytes the linker pads between sections count to no object. O(map size)."""
    text = (built.dir / "image.map").read_text()
    text = text[text.index("Linker script and memory map"):]
    out: dict[str, int] = {}
    section = ""
    for line in text.splitlines():
        if line and not line[0].isspace():  # an output section: .text, .rodata, .bss, ...
            section = line.split()[0]
        m = _MAP_SECTION.match(line)
        if m is None or section in (".bss", ".stack", ".heap") or section.startswith((".debug", ".comment", ".ARM.attr")):
            continue
        name = m.group(4).rsplit("/", 1)[-1]
        out[name] = out.get(name, 0) + int(m.group(3), 16)
    return out
