"""The build cache: the checkout's build/ when the user may write it, else the user's own.

The command cases run as an unprivileged user (tests/cli/unprivileged.py): as root
every folder is writable, and the fallback could not be seen.
"""

from __future__ import annotations

import dataclasses

import pytest

from tests.cli.unprivileged import Nobody
from tinydsm.config import build_cache
from tinydsm.config.build_cache import CacheError, root_for


@pytest.fixture
def env(tmp_path, monkeypatch):
    monkeypatch.delenv(build_cache.ENV, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    (tmp_path / "file").write_text("x")
    return tmp_path


def test_a_writable_package_folder_is_the_cache(env):
    assert root_for("native", env / "pkg" / "build", "k/m.so") == env / "pkg" / "build"


def test_an_unwritable_package_folder_falls_back_to_the_users_cache(env):
    # below a regular file no folder can be made, even by root
    assert root_for("native", env / "file" / "build", "k/m.so") == env / "xdg" / "tinydsm" / "native"
    assert (env / "xdg" / "tinydsm" / "native").is_dir()


def test_an_entry_already_built_is_reused_where_it_is(env):
    built = env / "xdg" / "tinydsm" / "target" / "k"
    built.mkdir(parents=True)
    (built / "image.elf").write_bytes(b"")
    assert root_for("target", env / "pkg", "k/image.elf") == env / "xdg" / "tinydsm" / "target"


def test_tinydsm_cache_is_the_only_folder_tried(env, monkeypatch):
    monkeypatch.setenv(build_cache.ENV, str(env / "mine"))
    assert root_for("native", env / "pkg", "k/m.so") == env / "mine" / "native"
    monkeypatch.setenv(build_cache.ENV, str(env / "file"))
    with pytest.raises(CacheError) as exc:
        root_for("native", env / "pkg", "k/m.so")
    assert str(exc.value) == (f"build cache: no folder may be written: {env / 'file' / 'native'} (Not a directory); "
                              "set TINYDSM_CACHE to a folder you may write")
    assert "\n" not in str(exc.value)


def test_home_without_a_cache_folder_is_one_error(env, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(env / "file" / "xdg"))
    with pytest.raises(CacheError, match="build cache: no folder may be written: .*; set TINYDSM_CACHE"):
        root_for("native", env / "file" / "build", "k/m.so")


# --- the commands, as a user who may not write the checkout ----------------------------------


def _as(nobody: Nobody, cache) -> Nobody:
    return dataclasses.replace(nobody, env=dict(nobody.env, TINYDSM_CACHE=str(cache)))


@pytest.mark.parametrize("argv, kind", [(["verify", "--minutes", "0.05"], "native"),
                                        (["run", "--agent", "native", "--minutes", "0.05"], "native"),
                                        (["budget", "--target"], "target")], ids=["verify", "run-native", "budget-target"])
def test_no_writable_cache_is_one_line_and_exit_2(nobody, argv, kind):
    ro = nobody.folder(f"ro-{argv[0]}-{len(argv)}", 0o500)
    out = nobody.home / f"out-{argv[0]}"
    result = _as(nobody, ro).tinydsm(*argv, *(["--out", str(out)] if argv[0] == "run" else []))
    assert result.returncode == 2, (result.stdout, result.stderr)
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert lines == [f"tinydsm {argv[0]}: error: build cache: no folder may be written: {ro / kind} "
                     "(Permission denied); set TINYDSM_CACHE to a folder you may write"]
    assert not out.exists()


def test_the_user_builds_in_its_own_cache_when_the_checkout_is_not_writable(nobody):
    """A target image of a new key (a probe source makes one), built as the user: as root
    dropped to nobody, the checkout's build/ is root's, so the image lands in ~/.cache."""
    import subprocess

    from tinydsm.toolchain import target_build as tb

    if not tb.available():
        pytest.skip(f"{tb.CXX} is not installed (scripts/toolchain installs it)")
    probe = nobody.home / "probe.cpp"
    probe.write_text('extern "C" unsigned cache_probe(unsigned a) { return a + 7u; }\n')
    code = ("from pathlib import Path; from tinydsm.toolchain import target_build as tb; from tinydsm.config.robot import load_robot; "
            f"print(tb.build(load_robot(), extra_sources=(Path({str(probe)!r}),), keep=('cache_probe',)).dir)")
    env = {k: v for k, v in nobody.env.items() if k not in (build_cache.ENV, "XDG_CACHE_HOME")}
    done = subprocess.run([*nobody.prefix, nobody.python, "-c", code], env=env, cwd=nobody.home, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    built = done.stdout.strip()
    user_cache = str(nobody.home / ".cache" / "tinydsm" / "target")
    if nobody.prefix:
        assert built.startswith(user_cache + "/"), built
    else:
        assert built.startswith((user_cache + "/", str(tb.BUILD_ROOT) + "/")), built


def test_publish_leaves_an_entry_other_users_may_read(tmp_path):
    """mkdtemp's folder is 0700; the entry it becomes has the umask's mode, as mkdir gives."""
    import os
    import tempfile
    from pathlib import Path

    tmp = Path(tempfile.mkdtemp(dir=tmp_path, prefix=".build-"))
    (tmp / "m.so").write_bytes(b"")
    old = os.umask(0o022)
    try:
        build_cache.publish(tmp, tmp_path / "k", "m.so")
    finally:
        os.umask(old)
    assert (tmp_path / "k").stat().st_mode & 0o777 == 0o755
    assert not tmp.exists()


def test_publish_keeps_the_entry_of_a_concurrent_build_that_won(tmp_path):
    import tempfile
    from pathlib import Path

    (tmp_path / "k").mkdir()
    (tmp_path / "k" / "m.so").write_bytes(b"first")
    tmp = Path(tempfile.mkdtemp(dir=tmp_path, prefix=".build-"))
    (tmp / "m.so").write_bytes(b"second")
    build_cache.publish(tmp, tmp_path / "k", "m.so")  # the rename fails: the winner's entry stays
    assert (tmp_path / "k" / "m.so").read_bytes() == b"first"
    (tmp_path / "other" / "x").mkdir(parents=True)
    again = Path(tempfile.mkdtemp(dir=tmp_path, prefix=".build-"))
    (again / "m.so").write_bytes(b"")
    with pytest.raises(OSError):  # a folder there without the entry: the failure is real
        build_cache.publish(again, tmp_path / "other", "m.so")


def _in_threads(target, n: int) -> None:
    """``target`` run in ``n`` threads at once, until each returns."""
    import threading

    threads = [threading.Thread(target=target) for _ in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()


def test_two_concurrent_builds_of_one_entry_build_it_once(tmp_path):
    """The second waits on the first's lock and finds the entry built; a failed build leaves
    the next one to build it; neither leaves its lock file."""
    import threading
    import time

    started, made = threading.Barrier(2), []

    def make(folder):
        made.append(folder)
        time.sleep(0.3)  # long enough that an unlocked second build would start its own
        (folder / "m.so").write_bytes(b"built")

    def build():
        started.wait()
        build_cache.build_once(tmp_path / "k", "m.so", make)

    _in_threads(build, 2)
    assert len(made) == 1 and (tmp_path / "k" / "m.so").read_bytes() == b"built"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k"]  # no lock file left

    def refused(folder):
        raise RuntimeError("a source the compiler refused")

    with pytest.raises(RuntimeError):
        build_cache.build_once(tmp_path / "j", "m.so", refused)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k"]  # nor of the failed build
    build_cache.build_once(tmp_path / "j", "m.so", make)
    assert len(made) == 2 and (tmp_path / "j" / "m.so").read_bytes() == b"built"


def test_builds_of_one_entry_never_overlap_while_each_removes_its_lock(tmp_path):
    """Builds that all fail take the lock in turn: each removes the lock file as it releases it,
    and one that waited on the removed file locks the new one instead, so two never run at once."""
    import time

    inside, overlaps, runs = [0], [], []

    def failing(folder):
        inside[0] += 1
        overlaps.append(inside[0] > 1)
        time.sleep(0.002)
        inside[0] -= 1
        runs.append(1)
        raise RuntimeError("refused")

    def build():
        for _ in range(25):
            with pytest.raises(RuntimeError):
                build_cache.build_once(tmp_path / "k", "m.so", failing)

    _in_threads(build, 4)
    assert len(runs) == 100 and not any(overlaps) and list(tmp_path.iterdir()) == []


def test_an_entry_the_user_may_not_read_is_passed_over_without_a_traceback(nobody):
    """Another user's build that this one may not enter (a 0700 folder, as mkdtemp made every
    entry before publish): the user builds its own in its cache instead."""
    import os
    import subprocess

    shared = nobody.home / "shared"
    (shared / "k").mkdir(parents=True)
    (shared / "k" / "m.so").write_bytes(b"")
    (shared / "k").chmod(0o700)  # owned by the test's user: to nobody, closed
    code = (f"from pathlib import Path; from tinydsm.config.build_cache import root_for; "
            f"print(root_for('native', Path({str(shared)!r}), 'k/m.so'))")
    env = {k: v for k, v in nobody.env.items() if k != build_cache.ENV}
    env["XDG_CACHE_HOME"] = str(nobody.home / "xdg")
    done = subprocess.run([*nobody.prefix, nobody.python, "-c", code], env=env, cwd=nobody.home, capture_output=True,
                          text=True, timeout=120)
    if not nobody.prefix and os.access(shared / "k" / "m.so", os.R_OK):
        pytest.skip("the tests' user may read its own folder: the case needs root dropped to nobody")
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == str(nobody.home / "xdg" / "tinydsm" / "native")


@pytest.mark.parametrize("kind", ["hil-testfw", "hil-sdk"])
def test_the_emulated_boards_builds_use_the_cache_too(env, monkeypatch, kind):
    """They once wrote the checkout's build/ whatever the user could write (a traceback as
    nobody): TINYDSM_CACHE naming a file is now refused before anything is compiled."""
    import os
    import shutil

    from tinydsm.config.robot import load_robot
    from tinydsm.toolchain import sdk_build, target_build, testfw

    monkeypatch.setenv(build_cache.ENV, str(env / "file"))
    if kind == "hil-testfw":
        if not target_build.available():
            pytest.skip(f"{target_build.CXX} is not installed (scripts/toolchain installs it)")
        call = lambda: testfw.build(load_robot())  # noqa: E731
    else:
        sdk = os.environ.get("PICO_SDK_PATH", "")
        if not os.path.isdir(sdk) or shutil.which("cmake") is None or shutil.which("arm-none-eabi-gcc") is None:
            pytest.skip("needs a Pico SDK (PICO_SDK_PATH), cmake and arm-none-eabi-gcc")
        call = lambda: sdk_build.build(load_robot(), 1, sdk)  # noqa: E731
    with pytest.raises(CacheError, match=f"{env / 'file' / kind} \\(Not a directory\\)"):
        call()


def test_the_sdk_firmware_s_key_covers_the_sdk_s_version_and_the_tools(tmp_path, monkeypatch):
    """An SDK updated in place, or another compiler, reused the firmware built before."""
    from tinydsm.toolchain import sdk_build

    sdk = tmp_path / "sdk"
    sdk.mkdir()
    (sdk / "pico_sdk_version.cmake").write_text("set(PICO_SDK_VERSION_MINOR 1)\n")
    tools = {"arm-none-eabi-gcc": "arm-none-eabi-gcc 13.2.1", "cmake": "cmake version 3.28.3"}
    monkeypatch.setattr(sdk_build.build_cache, "tool_id", lambda tool: tools[tool])
    files = {"CMakeLists.txt": b"project(x)\n"}
    base = sdk_build._key(files, str(sdk), {})
    assert sdk_build._key(files, str(sdk), {}) == base
    (sdk / "pico_sdk_version.cmake").write_text("set(PICO_SDK_VERSION_MINOR 2)\n")
    newer = sdk_build._key(files, str(sdk), {})
    assert newer != base
    tools["arm-none-eabi-gcc"] = "arm-none-eabi-gcc 14.2.1"
    assert sdk_build._key(files, str(sdk), {}) not in (base, newer)



def test_the_world_s_compiled_drive_is_built_in_the_user_s_cache_too(env, monkeypatch):
    """It was built in the checkout's build/world only: for a user who may not write it the world
    fell back to its Python loop, some 12 times slower, without a word."""
    import shutil

    from tinydsm.sim import drive

    if shutil.which("cc") is None:
        pytest.skip("no C compiler: the world runs its Python loop")
    monkeypatch.setattr(drive, "BUILD_ROOT", env / "file" / "build" / "world")  # below a file: no folder, even for root
    drive.load.cache_clear()
    try:
        module = drive.load()
    finally:
        drive.load.cache_clear()  # the next caller loads the checkout's own
    assert module is not None
    assert module.__file__.startswith(str(env / "xdg" / "tinydsm" / "world") + "/")
