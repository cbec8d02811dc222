"""``tinydsm generate``: the Pico SDK firmware project of a robot config (tinydsm/codegen/pico.py).

generate writes, replaces and removes only the files it wrote itself, as the ``MANIFEST``
file at the top of ``-o DIR`` lists them (one ``sha256  path`` a file). It never deletes a
file it did not write: a ``build/`` folder, notes, extra sources, ``.git`` are kept, and
the manifest it leaves lists only the project's files, so they stay the user's. The rules:

- ``DIR`` may be absent, empty, or an earlier output (it holds a manifest). A folder that
  is not empty and has no manifest is foreign: refused unless ``--force``.
- A project file is written when absent, replaced when the file there is the one
  generate wrote (its manifest hash), and left untouched when it already has the new
  bytes. A file there that generate did not write, or wrote and the user changed, is
  refused, naming it, unless ``--force``: then the user's version is kept as
  ``FILE.orig`` (``FILE.orig.1`` and so on when that is taken).
- A file of the earlier output that the new project no longer has is removed when
  unchanged; a changed one is refused, or kept as ``FILE.orig`` with ``--force``.
- A folder where the project has a file, or a symbolic link or a file where it has a
  folder, is refused with or without ``--force``: generate writes only inside ``DIR`` and
  never through a link (a link where it has a file is the user's file, kept as .orig).
  ``-o`` itself may be a symbolic link: the folder it points to is updated, the link kept.

All or nothing: every decision is taken before anything is written, so a refusal writes
nothing; the files to write are then staged in ``.<DIR>.*.partial`` beside ``DIR`` (inside
it when only ``DIR`` is writable) and installed with Ctrl-C ignored, every step logged so
that an OSError halfway undoes the steps before. Any OS error (a name over 255 bytes, no
permission) is one line naming -o and the file. docs/generate.md tables the rules.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import shutil
import stat
import tempfile
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from tinydsm.model.errors import UsageError

from .common import add_config, lock_folder, moving_into, robot_from
from .stops import ignore_stops, stops_ignored

__all__ = ["add_arguments", "run", "MANIFEST", "ORIG", "manifest_text", "read_manifest", "destination",
           "Plan", "plan_project", "write_project"]

#: The marker of a generated project, at its top.
MANIFEST = ".tinydsm-generated"
_HEADER = "tinydsm-generated 1"
#: The suffix of a user's version that --force keeps.
ORIG = ".orig"
_KEY = "-o"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_config(p)
    p.add_argument("-o", "--out", metavar="DIR", required=True, help="the project folder to write")
    p.add_argument("--force", action="store_true",
                   help="write into a foreign folder, or over files generate did not write or the user "
                        "changed (each is kept as FILE.orig); every other file is kept")


def manifest_text(files: dict[str, bytes], generator: str, robot: str) -> str:
    """The manifest of ``files``: a header, the generator and robot, one ``sha256  path`` a file."""
    lines = [_HEADER, f"generator {generator}", f"robot {robot}"]
    lines += [f"{hashlib.sha256(data).hexdigest()}  {path}" for path, data in files.items()]
    return "\n".join(lines) + "\n"


def _relative(path: str) -> bool:
    """Whether ``path`` names a file inside the folder: relative POSIX, no ``.``, ``..`` or
    empty part. A manifest is a file the user can edit; its paths are not trusted."""
    parts = path.split("/")
    return bool(path) and "\\" not in path and "\0" not in path and path != MANIFEST \
        and all(p not in ("", ".", "..") for p in parts)


def read_manifest(folder: Path) -> dict[str, str] | None:
    """The path -> sha256 of the manifest in ``folder``, or None when there is none or it is
    not one (a foreign folder). O(manifest)."""
    try:
        if not stat.S_ISREG(os.lstat(folder / MANIFEST).st_mode):
            return None
        lines = (folder / MANIFEST).read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError):
        return None
    if len(lines) < 3 or lines[0] != _HEADER:
        return None
    entries = {}
    for line in lines[3:]:
        digest, sep, path = line.partition("  ")
        if not sep or len(digest) != 64 or not _relative(path):
            return None
        entries[path] = digest
    return entries


def _kind(path: Path) -> str | None:
    """``"file"``, ``"link"``, ``"folder"`` or ``"other"`` for what is at ``path`` (not followed),
    None when nothing is. Raises OSError (a name too long, no permission)."""
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return None
    if stat.S_ISLNK(mode):
        return "link"
    return "file" if stat.S_ISREG(mode) else "folder" if stat.S_ISDIR(mode) else "other"


def _digest(path: Path) -> str:
    with open(path, "rb") as fh:
        return hashlib.file_digest(fh, "sha256").hexdigest()


@dataclass
class Plan:
    """What installing a project into ``out`` does, decided before anything is written."""

    out: Path
    write: list[str] = field(default_factory=list)  #: project files to write, the manifest last
    same: list[str] = field(default_factory=list)  #: project files already there with their bytes
    keep: list[tuple[str, str]] = field(default_factory=list)  #: (user's file, its FILE.orig)
    remove: list[str] = field(default_factory=list)  #: the earlier output's unchanged files it lacks


def destination(arg: str) -> Path:
    """The folder ``-o arg`` names: a symbolic link is followed (the folder it points to is
    written, the link kept). Raises UsageError naming -o."""
    if not arg:
        raise UsageError(_KEY, arg, "must name a folder")
    out = Path(arg)
    try:
        if _kind(out) == "link":
            try:
                out = Path(os.path.realpath(out, strict=True))
            except FileNotFoundError:  # a dangling link: the folder it names is made
                out = Path(os.path.realpath(out))
        kind = _kind(out)
    except OSError as exc:
        raise UsageError(_KEY, arg, f"cannot be used: {exc.strerror or exc}") from None
    if kind not in (None, "folder"):
        raise UsageError(_KEY, arg, "exists and is not a folder")
    return out


def _check_folder(out: Path, force: bool) -> dict[str, str] | None:
    """The earlier output's manifest entries, None when ``out`` is absent, empty or (with
    ``force``) foreign; raises UsageError naming -o for a foreign folder without ``force``."""
    if _kind(out) is None:
        return None
    entries = read_manifest(out)
    if entries is None:
        if force or not any(out.iterdir()):
            return None
        raise UsageError(_KEY, str(out), f"exists and is not a tinydsm generate output (no {MANIFEST}); "
                                         "give an empty or new folder, or --force to write into it")
    return entries


def _check_parents(out: Path, path: str) -> None:
    """Refuse a symbolic link or a non-folder among ``path``'s folders inside ``out``."""
    for parent in reversed(PurePosixPath(path).parents[:-1]):  # src, then src/sub, ...
        kind = _kind(out / parent)
        if kind is None:
            return
        if kind != "folder":
            what = "a symbolic link" if kind == "link" else "not a folder"
            raise UsageError(_KEY, str(out), f"{parent} is {what}, and the project has files in it; "
                                             "generate writes only inside the folder (move it away)")


def _orig_name(out: Path, path: str, taken: set[str]) -> str:
    """The first of FILE.orig, FILE.orig.1, ... that is free."""
    name, n = f"{path}{ORIG}", 0
    while name in taken or _kind(out / name) is not None:
        n += 1
        name = f"{path}{ORIG}.{n}"
    taken.add(name)
    return name


def plan_project(files: dict[str, bytes], out: Path, *, force: bool = False) -> Plan:
    """Decide, file by file, what writing ``files`` (path -> bytes, the manifest among them)
    into ``out`` does. Reads only. O(files + manifest + their bytes).

    Raises UsageError naming -o and the file for everything refused (see the module's rules).
    """
    earlier = _check_folder(out, force)
    entries = earlier or {}
    plan, taken = Plan(out), set(files)

    def users(path: str, changed: str) -> None:
        if not force:
            raise UsageError(_KEY, str(out), f"{path} {changed}; --force keeps it as {path}{ORIG} "
                                             "and writes the project's")
        plan.keep.append((path, _orig_name(out, path, taken)))

    for path, data in files.items():
        _check_parents(out, path)
        kind = _kind(out / path)
        if kind is None:
            plan.write.append(path)
            continue
        if kind == "folder" or kind == "other":
            raise UsageError(_KEY, str(out), f"{path} is a {'folder' if kind == 'folder' else 'special file'} "
                                             "where the project has a file; move it away")
        digest = _digest(out / path) if kind == "file" else None  # a link is never generate's
        if digest == hashlib.sha256(data).hexdigest():
            plan.same.append(path)
            continue
        if path == MANIFEST and earlier is not None:
            pass  # the earlier manifest, replaced
        elif path not in entries:
            users(path, "exists and was not written by tinydsm generate")
        elif digest != entries[path]:
            users(path, "was changed since it was generated")
        plan.write.append(path)
    for path, digest in entries.items():
        if path in files:
            continue
        _check_parents(out, path)
        kind = _kind(out / path)
        if kind == "file" and _digest(out / path) == digest:
            plan.remove.append(path)
        elif kind in ("file", "link"):
            users(path, "was changed since it was generated, and the new project has no such file")
        # absent, or a folder now: not generate's, left alone
    plan.write.sort(key=lambda p: p == MANIFEST)  # the manifest last
    return plan


def write_project(files: dict[str, bytes], out: Path, *, force: bool = False) -> Plan:
    """Write ``files`` (path -> bytes) into the folder ``out`` by the module's rules, all or
    nothing, and return what was done.

    Raises UsageError naming -o when ``out`` or a file in it is refused or cannot be
    written; then, and on Ctrl-C, ``out`` is left as it was and the staging folder removed.
    Planned and installed under ``moving_into``: a generate into ``out`` at the same time waits.
    """
    with moving_into(lock_folder(out)):  # another generate into ``out`` plans after this one's install
        try:
            plan = plan_project(files, out, force=force)
        except OSError as exc:
            raise _cannot(out, exc) from None
        stage = _staging_folder(out)
        try:
            for path in plan.write:
                target = stage / "project" / path
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_bytes(files[path])
            with stops_ignored():  # complete: a Ctrl-C or SIGTERM now must not split the install
                _install(plan, stage)
        except KeyboardInterrupt:
            ignore_stops()
            raise
        except OSError as exc:
            raise _cannot(out, exc) from None
        finally:
            shutil.rmtree(stage, ignore_errors=True)
    return plan


def _staging_folder(out: Path) -> Path:
    """A new ``.<DIR>.*.partial`` beside ``out``, or inside it when only ``out`` is writable
    (the same file system either way, so files are moved, not copied). Raises UsageError."""
    parent = out.absolute().parent
    # the name is cut so that a long (valid) DIR name still fits
    prefix = f".{out.absolute().name[:64]}."
    try:
        parent.mkdir(parents=True, exist_ok=True)
        return Path(tempfile.mkdtemp(prefix=prefix, suffix=".partial", dir=parent))
    except OSError as exc:
        if _kind(out) == "folder":
            try:
                return Path(tempfile.mkdtemp(prefix=prefix, suffix=".partial", dir=out))
            except OSError:
                pass
        raise UsageError(_KEY, str(out), f"cannot write in {parent}: {exc.strerror or exc}") from None


def _cannot(out: Path, exc: OSError) -> UsageError:
    """The one line of an OSError, naming the file inside ``out`` when there is one."""
    top, where = out.absolute(), ""
    for name in (exc.filename2, exc.filename):  # os.replace names its source first
        if name is not None and Path(os.path.abspath(name)).is_relative_to(top):
            rel = Path(os.path.abspath(name)).relative_to(top).as_posix()
            where = "" if rel == "." else f"{rel}: "
            break
    return UsageError(_KEY, str(out), f"cannot write: {where}{exc.strerror or exc}")


def _install(plan: Plan, stage: Path) -> None:
    """Carry out ``plan`` from the files staged in ``stage/project``. Every step is logged;
    on an OSError the steps done are undone in reverse and the error raised."""
    out, new, old = plan.out, stage / "project", stage / "old"
    if _kind(out) is None:  # a new folder: one rename
        os.replace(new, out)
        return
    old.mkdir()
    done: list[tuple[Path, Path | None]] = []  # (moved to, from), or (folder made, None)

    def move(src: Path, dst: Path) -> None:
        os.replace(src, dst)
        done.append((dst, src))

    def aside(path: str) -> None:
        move(out / path, old / str(len(done)))

    def folders(path: Path) -> None:
        missing = []
        while _kind(path) is None:
            missing.append(path)
            path = path.parent
        for d in reversed(missing):
            d.mkdir()
            done.append((d, None))

    try:
        for path, orig in plan.keep:
            move(out / path, out / orig)
        for path in plan.remove:
            aside(path)
        for path in plan.write:
            if _kind(out / path) is not None:  # generate's own earlier version
                aside(path)
            folders((out / path).parent)
            move(new / path, out / path)
    except OSError:
        for dst, src in reversed(done):
            try:
                os.rmdir(dst) if src is None else os.replace(dst, src)
            except OSError:
                pass
        raise
    for path in plan.remove:  # a folder the removed files leave empty goes too
        for parent in PurePosixPath(path).parents[:-1]:
            try:
                os.rmdir(out / parent)
            except OSError:
                break


def run(args: argparse.Namespace) -> int:
    from tinydsm.codegen.pico import firmware_routes, render_project
    from tinydsm.codegen.render import GENERATOR

    out = destination(args.out)
    try:
        _check_folder(out, args.force)  # refuse a foreign folder before the (longer) rendering
    except OSError as exc:
        raise _cannot(out, exc) from None
    robot = robot_from(args)  # refuses a plan over budget, naming the region
    files = render_project(robot)  # refuses a body the firmware cannot drive
    files[MANIFEST] = manifest_text(files, GENERATOR, robot.name).encode()
    plan = write_project(files, out, force=args.force)
    where = args.out if Path(args.out) == out else f"{args.out} (-> {out})"
    counts = [f"{n} {what}" for n, what in ((len(plan.write), "written"), (len(plan.same), "unchanged"),
                                            (len(plan.remove), "of the earlier output removed")) if n]
    print(f"tinydsm generate: {len(files)} files of robot {robot.name}'s firmware in {where} ({', '.join(counts)})")
    for path, orig in plan.keep:
        print(f"tinydsm generate: kept your {path} as {orig}")
    left_out = firmware_routes(robot).left_out
    if left_out:
        names = ", ".join(f"{n} (type {t})" for n, t in left_out)
        print(f"tinydsm generate: left out {names}: the firmware drives actuators of type 'motor' and 'led' only")
    return 0
