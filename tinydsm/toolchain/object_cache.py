"""One runtime source compiled once for every build that compiles the same text the same way.

The native and target builds of two robots differ only in the sources codegen renders for
them, which most runtime sources never include: their objects are the same. An object is
cached under a key that hashes the compile command and the preprocessed translation unit
(``-E``: the source and every header it includes, as included), with the build's own
temporary folder (where the rendered headers are) written as one fixed name, so the same
text included from another build's folder is the same key. Preprocessing costs a small part
of a compile. The sources rendered into the build's folder themselves are compiled every
time (they are the robot's own). A hit copies the object, and its ``-fstack-usage`` file when
there is one, where the build wants them. Entries are written to a temporary name and
renamed, so a concurrent build never reads half an object.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from tinydsm.config.build_cache import readable, shared_mode

__all__ = ["FOLDER", "compile_object"]

#: The cache's folder under a build cache root (build_cache): beside the builds, whose folders
#: are named by 16 hex digits.
FOLDER = "objects"
_HERE = "<build>"  # the build's own temporary folder, in what the key hashes


def _key(command: list[str], preprocessed: bytes, build_dir: Path, tool_id: str) -> str:
    here = str(build_dir)
    h = hashlib.sha256()
    for part in (tool_id.encode(), "\0".join(a.replace(here, _HERE) for a in command).encode(),
                 preprocessed.replace(here.encode(), _HERE.encode())):
        h.update(len(part).to_bytes(8, "little") + part)
    return h.hexdigest()


def compile_object(command: list[str], src: Path, obj: Path, *, build_dir: Path, cache: Path, tool_id: str,
                   cwd: Path | None = None) -> None:
    """Compile ``src`` to ``obj`` with ``command`` (the compiler and every flag, without
    ``-c``/``-o``), or copy the cached object of the same key. ``build_dir`` is the build's
    temporary folder; ``tool_id`` names the compiler (its ``--version`` line).

    Raises subprocess.CalledProcessError with the compiler's output when ``src`` does not
    compile (nothing is cached then).
    """
    def compile_() -> None:
        subprocess.run([*command, "-c", str(src), "-o", str(obj)], check=True, capture_output=True, text=True, cwd=cwd)

    if Path(src).is_relative_to(build_dir):  # rendered for this build: the robot's own
        return compile_()
    pre = subprocess.run([*command, "-E", str(src)], capture_output=True, cwd=cwd)
    if pre.returncode != 0:  # the compile says why, in its own words
        return compile_()
    key = _key(command, pre.stdout, build_dir, tool_id)
    entry, usage = cache / f"{key}.o", cache / f"{key}.su"
    if readable(entry):
        shutil.copyfile(entry, obj)
        if readable(usage):
            shutil.copyfile(usage, obj.with_suffix(".su"))
        return
    compile_()
    cache.mkdir(parents=True, exist_ok=True)
    su = obj.with_suffix(".su")
    # the stack usage first: an object present means its .su is too
    for made, dest in ((su, usage), (obj, entry)):
        if made.exists():
            fd, part = tempfile.mkstemp(dir=cache, prefix=".part-")
            os.close(fd)
            os.chmod(part, shared_mode(0o666))  # mkstemp's 0600: another user may reuse the object
            shutil.copyfile(made, part)
            os.replace(part, dest)
