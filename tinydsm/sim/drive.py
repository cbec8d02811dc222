"""The compiled drive: World._advance's loop in C (drive.c), built once through cffi and cached.

The loop steps pymunk's own chipmunk through function pointers taken from pymunk's
module, so the physics stays pymunk's; what moves to C is the per-step motor and
friction model that World._advance computes in Python. Both give the same
trajectory bit for bit (tests/sim/test_world.py): the C is built with
``-ffp-contract=off`` (no fused multiply-add) and ``-fno-builtin`` (cos and sin are
libm's calls, as Python's), and every expression keeps Python's order.

The module lands in ``build/world/<key>/`` of the checkout, or in the user's cache when the
checkout may not be written (tinydsm.config.build_cache), ``key`` hashing the sources, the
flags, the compiler, cffi and Python. Without a C compiler, or a folder to build in,
``load()`` returns None and the world runs its Python loop (same trajectories, about 10x
slower).
"""

from __future__ import annotations

import functools
import hashlib
import importlib.machinery
import importlib.util
import os
import shutil
import sys
import sysconfig
from pathlib import Path
from types import ModuleType
from typing import Any

from tinydsm.config import build_cache

__all__ = ["load", "chipmunk", "FLAGS", "BUILD_ROOT"]

_HERE = Path(__file__).resolve().parent
_SOURCES = (_HERE / "drive.h", _HERE / "drive.c")
#: Where the module is cached (git-ignored), when the user may write it (build_cache).
BUILD_ROOT = _HERE.parents[1] / "build" / "world"
#: Exact IEEE double arithmetic in Python's order: no contraction, no builtin folding.
FLAGS = ("-O2", "-ffp-contract=off", "-fno-builtin", "-fno-fast-math", "-std=c99")
_CC = os.environ.get("CC", "cc")


def _key() -> str:
    """The sources, the flags, the compiler (its path, size and time: no process is started
    to ask it), cffi and Python: what the built module depends on."""
    import _cffi_backend  # loading the module needs it anyway; importing cffi itself is slower

    h = hashlib.sha256()
    for p in _SOURCES:
        h.update(p.name.encode() + b"\0" + p.read_bytes())
    cc = shutil.which(_CC)
    st = os.stat(cc) if cc else None
    tools = [*FLAGS, str(cc), str(st and (st.st_size, st.st_mtime_ns)), _cffi_backend.__version__, sys.version,
             sysconfig.get_config_var("EXT_SUFFIX") or ""]
    h.update("\0".join(tools).encode())
    return h.hexdigest()[:16]


def _build(out_dir: Path, so_name: str, module: str) -> None:
    import cffi

    def make(tmp: Path) -> None:
        ffi = cffi.FFI()
        ffi.cdef((_HERE / "drive.h").read_text())
        ffi.set_source(module, '#include "drive.h"', sources=[str(_HERE / "drive.c")], include_dirs=[str(_HERE)],
                       extra_compile_args=list(FLAGS), libraries=["m"])
        built = Path(ffi.compile(tmpdir=str(tmp), verbose=False))
        shutil.move(str(built), str(tmp / so_name))

    build_cache.build_once(out_dir, so_name, make)  # a concurrent build of the same key waits


@functools.cache  # one build or look-up per process
def load() -> ModuleType | None:
    """The compiled drive module (``ffi``, ``lib``), built on first use; None without a compiler."""
    key = _key()
    module = f"_tinydsm_drive_{key}"
    so_name = module + (sysconfig.get_config_var("EXT_SUFFIX") or ".so")
    try:
        root = build_cache.root_for("world", BUILD_ROOT, f"{key}/{so_name}")
        out_dir = root / key
        _build(out_dir, so_name, module)
        loader = importlib.machinery.ExtensionFileLoader(module, str(out_dir / so_name))
        spec = importlib.util.spec_from_file_location(module, out_dir / so_name, loader=loader)
        assert spec is not None
        mod = importlib.util.module_from_spec(spec)
        loader.exec_module(mod)
    except Exception:  # no compiler, or no cache folder to write: the Python loop does the same
        return None
    return mod


@functools.cache
def chipmunk(mod: ModuleType) -> Any:
    """The ``drive_chipmunk`` table of pymunk's chipmunk functions, for ``mod``'s ffi."""
    from pymunk._chipmunk import ffi as cp_ffi, lib as cp

    def fn(name: str) -> int:
        return int(cp_ffi.cast("uintptr_t", cp_ffi.addressof(cp, name)))

    table = mod.ffi.new("drive_chipmunk *")
    table.space_step = mod.ffi.cast("void (*)(void *, double)", fn("cpSpaceStep"))
    table.get_velocity = mod.ffi.cast("drive_vec (*)(const void *)", fn("cpBodyGetVelocity"))
    table.get_angular_velocity = mod.ffi.cast("double (*)(const void *)", fn("cpBodyGetAngularVelocity"))
    table.get_angle = mod.ffi.cast("double (*)(const void *)", fn("cpBodyGetAngle"))
    table.apply_force_at_local_point = mod.ffi.cast("void (*)(void *, drive_vec, drive_vec)",
                                                    fn("cpBodyApplyForceAtLocalPoint"))
    return table


def address(cdata: Any) -> int:
    """The address held by one of pymunk's pointers (its body or space), as an integer."""
    from pymunk._chipmunk import ffi as cp_ffi

    return int(cp_ffi.cast("uintptr_t", cdata))
