"""Build the C++ runtime into a cffi module for a robot config, cached by a content hash.

What is built is what the firmware contains, and the equality tests' units: every ``csrc/``
source (``src/``, ``api/`` and ``test/``, with ``include/`` and ``src/`` on the include
path: ``INCLUDE_DIRS``), compiled with the strict flags (``STRICT_FLAGS``; warnings are
errors), plus the sources ``tinydsm/codegen/`` renders for the robot, whose static_asserts pin the
layouts. The cffi wrapper (API mode, C++, the declarations of ``csrc/include/tinydsm.h`` and
``tinydsm_test.h`` as its cdef) is compiled with plain flags, since its code is cffi's; it
declares no robot's layout, so it is one object for every robot, and each robot's module enters
it through a stub of its own name. The module lands in ``build/native/<key>/`` of the checkout
(or in the user's cache when the checkout may not be written: ``tinydsm.config.build_cache``),
where ``key`` hashes every input: the sources, the rendered files, the flags, the compiler
and cffi. Equal inputs reuse it; any change rebuilds. Each runtime object is cached too (``tinydsm.toolchain.object_cache``): the
builds of two robots compile only what their rendered files change.

The sanitizer variant (``sanitize=True``) adds ``SANITIZE_FLAGS``. A plain Python cannot
load it without libasan preloaded: run its users in a subprocess with
``sanitizer_env()``.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.machinery
import importlib.util
import io
import os
import subprocess
import sys
import sysconfig
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Iterator

import cffi

from tinydsm.codegen import render_all
from tinydsm.codegen.abi import RUNTIME_ABI
from tinydsm.model.params import RobotConfig

from tinydsm.model.errors import TinyDsmError

from tinydsm.config import build_cache

from . import object_cache
from .c_api import declarations

__all__ = ["CSRC", "INCLUDE_DIRS", "include_flags", "BUILD_ROOT", "STRICT_FLAGS", "TARGET_FLAGS", "SANITIZE_FLAGS",
           "CXX", "NativeBuild", "BuildError", "build_errors", "first_error", "build", "load", "load_path",
           "sanitizer_env", "cdef"]

_ROOT = Path(__file__).resolve().parents[2]  # the checkout: csrc/ and build/ beside tinydsm/
#: The runtime's sources.
CSRC = _ROOT / "csrc"
#: The runtime's include path, under csrc/: the C API's headers, and src/ (so sources include
#: "memory/buddy.hpp", "agent.hpp", ...: the path under src/, as the model's modules are named).
INCLUDE_DIRS = ("include", "src")
#: Where built modules are cached (git-ignored), when the user may write it (build_cache).
BUILD_ROOT = _ROOT / "build" / "native"
#: The flags of every runtime source on the host.
STRICT_FLAGS = ("-std=c++17", "-O2", "-Wall", "-Wextra", "-Wconversion", "-Wsign-conversion",
                "-Werror", "-fno-exceptions", "-fno-rtti", "-fPIC")
#: The flags of every runtime source for the RP2040 (arm-none-eabi-g++).
TARGET_FLAGS = ("-mcpu=cortex-m0plus", "-mthumb", "-Os", "-fno-exceptions", "-fno-rtti", "-std=c++17", "-Wall",
                "-Wextra", "-Wconversion", "-Wsign-conversion", "-Werror")
#: Added to every compile and the link of the sanitizer variant.
SANITIZE_FLAGS = ("-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer", "-g",
                  "-DTINYDSM_CHECK_ALIGNMENT")  # image.hpp: a misaligned word access traps
#: The flags of cffi's own wrapper source: unoptimised and without debug info. It only
#: converts arguments and calls the runtime, which is compiled
#: with STRICT_FLAGS: a call costs the same either way, while optimising the 230 kB wrapper
#: was over half of each robot's build once the runtime's objects are cached.
_WRAPPER_FLAGS = ("-std=c++17", "-O0", "-g0", "-fno-exceptions", "-fno-rtti", "-fPIC")
#: The wrapper's preamble: the API alone. The layouts' static_asserts are compiled with the
#: runtime sources that include dsm_layouts.hpp, so the wrapper is the same for every robot.
_PREAMBLE = '#include "tinydsm_test.h"\n'
#: The wrapper's module name, fixed so that its text (and object) is one for every robot. Its
#: entry point is renamed to _WRAPPER_INIT, which each robot's stub (_STUB) calls from an entry
#: named after the robot's module: Python finds a module's entry by the name it imports. (cffi
#: gives every robot's module object this ``__name__``; load_path keeps each under its own.)
_WRAPPER_MODULE = "_tinydsm_native"
_WRAPPER_INIT = "dsm_cffi_module_init"
#: The stub, without Python.h (which would cost more than the rest of the stub's compile):
#: ``struct _object`` is CPython's PyObject, and the attributes are PyMODINIT_FUNC's.
_STUB = ('struct _object;\n'
         'extern "C" _object *{init}(void);\n'
         'extern "C" __attribute__((visibility("default"))) _object *PyInit_{module}(void) {{ return {init}(); }}\n')
#: The link of a robot's module: -Bsymbolic binds the module's calls to its own runtime, even if
#: another robot's module were loaded with RTLD_GLOBAL.
_LINK_FLAGS = ("-shared", "-Wl,-Bsymbolic")
#: The host's C++ compiler.
CXX = os.environ.get("CXX", "g++")


@dataclass(frozen=True, kw_only=True)
class NativeBuild:
    """A built module: where it is and what it was built from."""

    path: Path  #: the extension module (.so)
    module: str  #: its import name
    key: str  #: the content hash of every input
    sanitize: bool


class BuildError(TinyDsmError):
    """A runtime build failed where the user can act on it: no compiler, or a source it refuses.
    ``output`` is the compiler's whole output (the message has its first error)."""

    def __init__(self, problem: str, output: str = "") -> None:
        super().__init__("runtime build", None, problem)
        self.output = output


def first_error(output: str) -> str:
    """A build's first error in ``output``, on one line (a compiler's, cmake's, the linker's): a
    ``CMake Error``'s message (its indented lines after the heading), else the first line that
    says ``error``, else the first line."""
    lines = output.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("CMake Error"):
            message = []
            for more in lines[i + 1:]:  # indented, up to a blank or an unindented line (a call stack)
                if (more.strip() == "" and message) or (more.strip() and not more[0].isspace()):
                    break
                if more.strip():
                    message.append(more.strip())
            return " ".join(message) or line.strip()
    said = [line.strip() for line in lines if line.strip()]
    return next((line for line in said if "error" in line.lower()), said[0] if said else "no output")


@contextlib.contextmanager
def build_errors() -> Iterator[None]:
    """Inside, a missing compiler or a compile or link that fails becomes a BuildError: one
    line naming the source and the compiler's first error, which a command prints (exit 2)
    where it would have been a traceback hiding the compiler's output."""
    try:
        yield
    except FileNotFoundError as exc:  # a build reads only files it listed: what is missing is a tool
        if not exc.filename:  # the build's own words (target_build: the ARM compiler is not installed)
            raise BuildError(str(exc)) from exc
        raise BuildError(f"{exc.filename} is not installed (scripts/toolchain installs the compilers; CXX and "
                         f"ARM_CXX name others)") from exc
    except subprocess.CalledProcessError as exc:
        cmd = [str(c) for c in exc.cmd]
        what = cmd[cmd.index("-c") + 1] if "-c" in cmd[:-1] else "the link"
        output = (exc.stderr or "") + (exc.stdout or "")
        raise BuildError(f"{Path(cmd[0]).name} failed on {what}: {first_error(output)}", output) from exc


def include_flags(csrc: Path = CSRC) -> list[str]:
    """The compiler's ``-I`` flags of the runtime's include path (INCLUDE_DIRS)."""
    return [f"-I{csrc / d}" for d in INCLUDE_DIRS]


def cdef(csrc: Path = CSRC) -> str:
    """The cffi cdef: the declarations of both headers, without their ``#`` lines and
    ``extern "C"`` braces (c_api.declarations)."""
    return "".join(declarations(csrc / "include" / name) for name in ("tinydsm.h", "tinydsm_test.h"))


def _sources(csrc: Path = CSRC) -> list[Path]:
    return sorted(p for p in csrc.rglob("*") if p.suffix in (".h", ".hpp", ".cpp"))


def _key(rendered: dict[str, str], sanitize: bool, csrc: Path = CSRC) -> str:
    h = hashlib.sha256()

    def part(label: str, data: bytes) -> None:
        h.update(label.encode() + b"\0" + len(data).to_bytes(8, "little") + data)

    for p in _sources(csrc):
        part(f"src:{p.relative_to(csrc).as_posix()}", p.read_bytes())
    for name, text in rendered.items():
        part(f"gen:{name}", text.encode())
    flags = STRICT_FLAGS + _WRAPPER_FLAGS + _LINK_FLAGS + (SANITIZE_FLAGS if sanitize else ())
    part("flags", "\0".join(flags).encode())
    part("preamble", "\0".join([_PREAMBLE, _WRAPPER_MODULE, _WRAPPER_INIT, _STUB]).encode())
    part("cdef", cdef(csrc).encode())
    part("tools", "\0".join([build_cache.tool_id(CXX), cffi.__version__, sys.version,
                             sysconfig.get_config_var("EXT_SUFFIX") or ""]).encode())
    return h.hexdigest()


def build(robot: RobotConfig, *, sanitize: bool = False, root: Path | None = None,
          csrc: Path = CSRC) -> NativeBuild:
    """The module for ``robot``, from the cache or freshly compiled (a few seconds).

    ``csrc``: another copy of the runtime's sources (a test's deliberate mutant).

    Raises subprocess.CalledProcessError (with the compiler's output) when a runtime source or
    the wrapper does not compile cleanly or the module does not link, and
    build_cache.CacheError when no cache folder may be written.
    The build happens in a temporary folder renamed into place, so a failed build never leaves
    a half-written module in the cache, and a concurrent one of the same module waits for it
    (build_cache.build_once).
    """
    rendered = render_all(robot)
    key = _key(rendered, sanitize, csrc)
    module = f"_tinydsm_native_{key[:16]}"
    so_name = module + (sysconfig.get_config_var("EXT_SUFFIX") or ".so")
    root = build_cache.root_for("native", BUILD_ROOT, f"{key[:16]}/{so_name}") if root is None else root
    out_dir = root / key[:16]

    def make(tmp: Path) -> None:
        gen = tmp / "gen"
        gen.mkdir()
        for name, text in rendered.items():
            (gen / name).write_text(text)
        extra = list(SANITIZE_FLAGS) if sanitize else []
        objects = []
        for src in [*sorted(csrc.rglob("*.cpp")), *(gen / n for n in rendered if n.endswith(".cpp"))]:
            rel = src.relative_to(csrc) if src.is_relative_to(csrc) else Path("gen") / src.name
            obj = tmp / (rel.as_posix().replace("/", "_") + ".o")
            object_cache.compile_object([CXX, *STRICT_FLAGS, *extra, *include_flags(csrc), f"-I{gen}"], src, obj,
                                        build_dir=tmp, cache=root / object_cache.FOLDER, tool_id=build_cache.tool_id(CXX))
            objects.append(str(obj))
        objects.append(str(_wrapper(tmp, csrc, extra, cache=root / object_cache.FOLDER)))
        stub = tmp / "module_entry.cpp"
        stub.write_text(_STUB.format(init=_WRAPPER_INIT, module=module))
        subprocess.run([CXX, *_WRAPPER_FLAGS, *extra, "-c", str(stub), "-o", str(stub.with_suffix(".o"))],
                       check=True, capture_output=True, text=True)
        subprocess.run([CXX, *_LINK_FLAGS, *extra, *objects, str(stub.with_suffix(".o")), "-o", str(tmp / so_name)],
                       check=True, capture_output=True, text=True)
        (tmp / "KEY").write_text(key + "\n")

    build_cache.build_once(out_dir, so_name, make)
    return NativeBuild(path=out_dir / so_name, module=module, key=key, sanitize=sanitize)


def _wrapper(tmp: Path, csrc: Path, extra: list[str], *, cache: Path) -> Path:
    """The cffi wrapper's object, compiled in ``tmp`` or taken from the object cache."""
    ffi = cffi.FFI()
    ffi.cdef(cdef(csrc))
    ffi.set_source(_WRAPPER_MODULE, _PREAMBLE, source_extension=".cpp")
    src, obj = tmp / f"{_WRAPPER_MODULE}.cpp", tmp / f"{_WRAPPER_MODULE}.o"
    with contextlib.redirect_stdout(io.StringIO()):  # cffi says "generating <file>"
        ffi.emit_c_code(str(src))
    command = [CXX, *_WRAPPER_FLAGS, *extra, f"-DPyInit_{_WRAPPER_MODULE}={_WRAPPER_INIT}",
               f"-I{sysconfig.get_paths()['include']}", *include_flags(csrc)]
    object_cache.compile_object(command, src, obj, build_dir=tmp, cache=cache, tool_id=build_cache.tool_id(CXX),
                                shared=True)
    return obj


def load_path(path: str | Path, module: str | None = None) -> ModuleType:
    """Import the built module at ``path`` (its ``ffi`` and ``lib``); checks the ABI.

    Raises ImportError when the module's runtime ABI differs from codegen's.
    """
    path = Path(path)
    name = module or path.name.split(".")[0]
    if name in sys.modules:
        return sys.modules[name]
    loader = importlib.machinery.ExtensionFileLoader(name, str(path))
    spec = importlib.util.spec_from_file_location(name, path, loader=loader)
    assert spec is not None
    mod = importlib.util.module_from_spec(spec)
    loader.exec_module(mod)
    if mod.lib.dsm_runtime_abi() != RUNTIME_ABI:
        raise ImportError(f"{path}: runtime ABI {mod.lib.dsm_runtime_abi()}, codegen expects {RUNTIME_ABI}")
    sys.modules[name] = mod
    return mod


def load(robot: RobotConfig) -> ModuleType:
    """Build (or reuse) and import the plain module for ``robot``."""
    b = build(robot)
    return load_path(b.path, b.module)


def sanitizer_env(base: dict[str, str] | None = None) -> dict[str, str]:
    """An environment in which a Python can load the sanitizer variant.

    libasan must come first in the process, so it is preloaded; Python's own allocations
    are not leak-checked (detect_leaks=0); any UB or memory error aborts the process.
    """
    env = dict(os.environ if base is None else base)
    libasan = subprocess.run([CXX, "-print-file-name=libasan.so"], capture_output=True, text=True,
                             check=True).stdout.strip()
    env["LD_PRELOAD"] = libasan
    env["ASAN_OPTIONS"] = "detect_leaks=0:abort_on_error=1"
    env["UBSAN_OPTIONS"] = "halt_on_error=1:print_stacktrace=1"
    return env
