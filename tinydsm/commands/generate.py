"""``tinydsm generate``: the Pico SDK firmware project of a robot config (codegen/pico.py).

The project is rendered whole in memory, written to a staging folder beside ``-o DIR`` and
moved into place only when complete, so a refused input or an error writes nothing. A
``MANIFEST`` file lists every file with its SHA-256: it marks the folder as tinydsm's, so
a later ``generate`` may replace it. A folder that exists and is not empty is refused
unless it holds a manifest whose files are unchanged, or ``--force`` is given:

- an earlier output (manifest, files as generated): replaced whole, so files the new
  project no longer has are gone;
- with ``--force``, a foreign folder or an edited output: the project's files are moved in
  over those of the same name, and every other file is kept.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import shutil
import tempfile
from pathlib import Path

from ..errors import UsageError
from .common import _sigint_deferred, add_config, robot_from

__all__ = ["add_arguments", "run", "MANIFEST", "manifest_text", "read_manifest", "write_project"]

#: The marker of a generated project, at its top.
MANIFEST = ".tinydsm-generated"
_HEADER = "tinydsm-generated 1"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_config(p)
    p.add_argument("-o", "--out", metavar="DIR", required=True, help="the project folder to write")
    p.add_argument("--force", action="store_true",
                   help="write into a folder that exists and is not an unchanged tinydsm output "
                        "(its other files are kept)")


def manifest_text(files: dict[str, bytes], generator: str, robot: str) -> str:
    """The manifest of ``files``: a header, the generator and robot, one ``sha256  path`` a file."""
    lines = [_HEADER, f"generator {generator}", f"robot {robot}"]
    lines += [f"{hashlib.sha256(data).hexdigest()}  {path}" for path, data in files.items()]
    return "\n".join(lines) + "\n"


def read_manifest(folder: Path) -> dict[str, str] | None:
    """The path -> sha256 of the manifest in ``folder``, or None when there is none or it is
    not one (a foreign folder). O(manifest)."""
    try:
        lines = (folder / MANIFEST).read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError):
        return None
    if not lines or lines[0] != _HEADER:
        return None
    entries = {}
    for line in lines[3:]:
        digest, sep, path = line.partition("  ")
        if not sep or len(digest) != 64:
            return None
        entries[path] = digest
    return entries


def _changed(folder: Path, entries: dict[str, str]) -> str | None:
    """The first file of an earlier output that was edited or removed, or None."""
    for path, digest in entries.items():
        try:
            if hashlib.sha256((folder / path).read_bytes()).hexdigest() != digest:
                return path
        except OSError:
            return path
    return None


def _check_destination(out: Path, force: bool) -> bool:
    """Whether ``out`` is replaced whole (absent, empty or an unchanged output); raises
    UsageError naming -o for a foreign or edited folder without ``force``."""
    key = "-o"
    if out.exists() and not out.is_dir():
        raise UsageError(key, str(out), "exists and is not a folder")
    if not out.exists() or not any(out.iterdir()):
        return True
    entries = read_manifest(out)
    if entries is None:
        if force:
            return False
        raise UsageError(key, str(out), f"exists and is not a tinydsm generate output (no {MANIFEST}); "
                                        "give an empty or new folder, or --force to write into it")
    edited = _changed(out, entries)
    if edited is None:
        return True
    if force:
        return False
    raise UsageError(key, str(out), f"{edited} was changed since it was generated; --force overwrites it")


def write_project(files: dict[str, bytes], out: Path, *, force: bool = False) -> None:
    """Write ``files`` (path -> bytes) as the folder ``out``, all or nothing.

    Everything is written to ``.<name>.*.partial`` beside ``out`` first. Then an absent,
    empty or earlier output is swapped for it (the old folder renamed aside and removed);
    with ``force``, a foreign folder gets the files moved in one by one. Raises UsageError
    naming -o when ``out`` is refused or cannot be written; on any error or Ctrl-C the
    staging folder is removed and ``out`` is left as it was (a forced merge interrupted
    halfway excepted).
    """
    replace = _check_destination(out, force)
    parent = out.absolute().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=f".{out.absolute().name}.", suffix=".partial", dir=parent))
    except OSError as exc:
        raise UsageError("-o", str(out), f"cannot write in {parent}: {exc.strerror or exc}") from None
    try:
        for path, data in files.items():
            target = stage / path
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
        with _sigint_deferred():  # complete: a Ctrl-C now must not split the swap
            _install(stage, out, files, replace, parent)
    except OSError as exc:
        raise UsageError("-o", str(out), f"cannot write: {exc.strerror or exc}") from None
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def _install(stage: Path, out: Path, files: dict[str, bytes], replace: bool, parent: Path) -> None:
    """Swap the staged project for ``out`` (``replace``) or move its files into ``out``."""
    if replace:
        old = None
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.absolute().name}.", suffix=".old", dir=parent))
            os.replace(out, old / "project")
        try:
            os.replace(stage, out)
        except OSError:
            if old is not None:
                os.replace(old / "project", out)
            raise
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    else:
        for path in files:
            (out / path).parent.mkdir(parents=True, exist_ok=True)
            os.replace(stage / path, out / path)


def run(args: argparse.Namespace) -> int:
    from codegen.pico import driven_actuators, render_project
    from codegen.render import GENERATOR

    if not args.out:
        raise UsageError("-o", args.out, "must name a folder")
    out = Path(args.out)
    _check_destination(out, args.force)  # refuse before the (longer) rendering
    robot = robot_from(args)  # refuses a plan over budget, naming the region
    files = render_project(robot)  # refuses a body the firmware cannot drive
    files[MANIFEST] = manifest_text(files, GENERATOR, robot.name).encode()
    write_project(files, out, force=args.force)
    print(f"tinydsm generate: {len(files)} files of robot {robot.name}'s firmware in {out}")
    _, left_out = driven_actuators(robot)
    if left_out:
        names = ", ".join(f"{n} (type {t})" for n, t in left_out)
        print(f"tinydsm generate: left out {names}: the firmware drives actuators of type 'motor' only")
    return 0
