"""One runtime source compiled once for every build that compiles the same text the same way.

The native and target builds of two robots differ only in the sources codegen renders for
them, which most runtime sources never include: their objects are the same. An object is
cached under a key that hashes the compile command and the text of every file the compile
read (the source and each header it included, as the compiler's dependency list names them),
with the build's own temporary folder (where the rendered headers are) written as one fixed
name, so the same text included from another build's folder is the same key.

The list of files is the compiler's, from the last compile of the same source with the same
command (a manifest beside the objects), so a lookup reads files instead of preprocessing:
if every file that compile read has the same text now, the compile reads the same files now
(an ``#include`` can only go another way when a file it read changed). The sources rendered
into the build's folder themselves are compiled every time (they are the robot's own), unless
the build says a source is the same for every robot (``shared``: the cffi wrapper it writes
there). A hit copies the object, and its ``-fstack-usage`` file when there is one, where the
build wants them. Entries are written to a temporary name and renamed, so a concurrent build
never reads half an object.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

from tinydsm.config.build_cache import readable, shared_mode

__all__ = ["FOLDER", "compile_object"]

#: The cache's folder under a build cache root (build_cache): beside the builds, whose folders
#: are named by 16 hex digits.
FOLDER = "objects"
_HERE = "<build>"  # the build's own temporary folder, in what the keys hash


def _hash(*parts: bytes) -> str:
    h = hashlib.sha256()
    for part in parts:
        h.update(len(part).to_bytes(8, "little") + part)
    return h.hexdigest()


def _source_key(command: list[str], src: Path, build_dir: Path, tool_id: str) -> str:
    """The key of a source's manifest: the compiler, the command and the source's name."""
    here = str(build_dir)
    return _hash(tool_id.encode(), "\0".join(a.replace(here, _HERE) for a in command).encode(),
                 str(src).replace(here, _HERE).encode())


def _object_key(source_key: str, files: list[str], build_dir: Path, cwd: Path | None) -> str | None:
    """The key of the object compiled from the text of ``files`` (named as in a manifest), or
    None when one of them is gone."""
    here = str(build_dir)
    parts = [source_key.encode()]
    for name in files:
        path = Path(name.replace(_HERE, here))
        try:
            text = (path if path.is_absolute() else (cwd or Path.cwd()) / path).read_bytes()
        except OSError:
            return None
        parts += [name.encode(), text.replace(here.encode(), _HERE.encode())]
    return _hash(*parts)


def _dependencies(depfile: Path, build_dir: Path) -> list[str]:
    """The files of the compiler's dependency list (``-MD``: ``obj: src header ...``, a space
    in a name escaped by a backslash, a ``$`` doubled), the build's folder written as _HERE."""
    text = depfile.read_text()
    body = text[text.index(": ") + 2:].replace("$$", "$")
    names = [re.sub(r"\\(.)", r"\1", n) for n in re.findall(r"(?:\\.|[^\s\\])+", body)]
    return [n.replace(str(build_dir), _HERE) for n in names]


def _put(made: Path, dest: Path, cache: Path) -> None:
    """``made`` copied into the cache as ``dest``, under a temporary name first."""
    fd, part = tempfile.mkstemp(dir=cache, prefix=".part-")
    os.close(fd)
    os.chmod(part, shared_mode(0o666))  # mkstemp's 0600: another user may reuse the entry
    shutil.copyfile(made, part)
    os.replace(part, dest)


def compile_object(command: list[str], src: Path, obj: Path, *, build_dir: Path, cache: Path, tool_id: str,
                   cwd: Path | None = None, shared: bool = False) -> None:
    """Compile ``src`` to ``obj`` with ``command`` (the compiler and every flag, without
    ``-c``/``-o``), or copy the cached object of the same key. ``build_dir`` is the build's
    temporary folder; ``tool_id`` names the compiler (its ``--version`` line); ``shared``: a
    source in ``build_dir`` that is cached all the same.

    Raises subprocess.CalledProcessError with the compiler's output when ``src`` does not
    compile (nothing is cached then).
    """
    def compile_(*depfile: str) -> None:
        subprocess.run([*command, *depfile, "-c", str(src), "-o", str(obj)], check=True, capture_output=True,
                       text=True, cwd=cwd)

    if Path(src).is_relative_to(build_dir) and not shared:  # rendered for this build: the robot's own
        return compile_()
    source_key = _source_key(command, src, build_dir, tool_id)
    manifest = cache / f"{source_key}.files"
    key = _object_key(source_key, manifest.read_text().splitlines(), build_dir, cwd) if readable(manifest) else None
    if key is not None and readable(cache / f"{key}.o"):
        shutil.copyfile(cache / f"{key}.o", obj)
        if readable(cache / f"{key}.su"):
            shutil.copyfile(cache / f"{key}.su", obj.with_suffix(".su"))
        return
    depfile = obj.with_suffix(".d")
    compile_("-MD", "-MF", str(depfile))
    files = _dependencies(depfile, build_dir)
    key = _object_key(source_key, files, build_dir, cwd)
    if key is None:  # a file the compile read is gone already: no text to key the object by
        return
    cache.mkdir(parents=True, exist_ok=True)
    su = obj.with_suffix(".su")
    # the stack usage, then the object (an object present means its .su is too), then the
    # manifest (it never names files whose object is not there)
    if su.exists():
        _put(su, cache / f"{key}.su", cache)
    _put(obj, cache / f"{key}.o", cache)
    listing = obj.with_suffix(".files")
    listing.write_text("".join(f"{name}\n" for name in files))
    _put(listing, manifest, cache)
