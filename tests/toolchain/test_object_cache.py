"""The object cache (tinydsm/toolchain/object_cache.py): one entry per compile command and text
of the files the compile read, whatever build folder the rendered headers sit in."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from tinydsm.toolchain.object_cache import compile_object

pytestmark = pytest.mark.skipif(shutil.which("g++") is None, reason="g++ is not installed (scripts/toolchain)")

SOURCE = '#include "gen.hpp"\nextern "C" int f(void) { return VALUE; }\n'


def _build(tmp_path, name: str, header: str, *flags: str, **rendered: str):
    """Compile SOURCE in a build folder ``name`` whose rendered gen.hpp is ``header`` (and each
    ``rendered`` header, ``b="..."`` as b.hpp)."""
    build = tmp_path / name
    build.mkdir()
    (build / "gen.hpp").write_text(header)
    for stem, text in rendered.items():
        (build / f"{stem}.hpp").write_text(text)
    obj = build / "x.cpp.o"
    compile_object(["g++", "-O2", *flags, f"-I{build}"], tmp_path / "x.cpp", obj, build_dir=build,
                   cache=tmp_path / "objects", tool_id="g++ test")
    return obj


def _code(obj) -> str:
    return subprocess.run(["objdump", "-d", str(obj)], capture_output=True, text=True, check=True).stdout


def test_the_same_text_in_another_build_folder_is_one_entry(tmp_path):
    (tmp_path / "x.cpp").write_text(SOURCE)
    a = _build(tmp_path, "a", "#define VALUE 7\n")
    b = _build(tmp_path, "b", "#define VALUE 7\n")
    assert len(list((tmp_path / "objects").glob("*.o"))) == 1
    assert a.read_bytes() == b.read_bytes()


def test_another_header_text_or_flag_is_another_object(tmp_path):
    (tmp_path / "x.cpp").write_text(SOURCE)
    seven = _build(tmp_path, "a", "#define VALUE 7\n")
    eight = _build(tmp_path, "b", "#define VALUE 8\n")
    assert len(list((tmp_path / "objects").glob("*.o"))) == 2
    assert _code(seven) != _code(eight)  # the second one compiled, not copied
    _build(tmp_path, "c", "#define VALUE 8\n", "-Os")
    assert len(list((tmp_path / "objects").glob("*.o"))) == 3


def _value(obj) -> int:
    """What f() returns in ``obj``, linked and run."""
    import ctypes

    so = obj.with_suffix(".so")
    subprocess.run(["g++", "-shared", str(obj), "-o", str(so)], check=True)
    return ctypes.CDLL(str(so)).f()


def test_a_hit_runs_no_compiler(tmp_path, monkeypatch):
    (tmp_path / "x.cpp").write_text(SOURCE)
    _build(tmp_path, "a", "#define VALUE 7\n")
    ran = []
    real = subprocess.run
    monkeypatch.setattr(subprocess, "run", lambda cmd, *a, **k: ran.append(cmd) or real(cmd, *a, **k))
    b = _build(tmp_path, "b", "#define VALUE 7\n")
    assert ran == [] and b.exists()


def test_a_header_only_another_text_includes_is_in_the_key(tmp_path):
    """The files a compile read depend on the text it read: a header included under a condition
    the rendered header sets, changed alone or absent, is another object, not a stale hit."""
    (tmp_path / "x.cpp").write_text('#include "gen.hpp"\n#if USE_B\n#include "b.hpp"\n#endif\n'
                                    'extern "C" int f(void) { return VALUE; }\n')
    built = [_build(tmp_path, "a", "#define VALUE 7\n"),
             _build(tmp_path, "b", "#define USE_B 1\n", b="#define VALUE 8\n"),
             _build(tmp_path, "c", "#define USE_B 1\n", b="#define VALUE 9\n"),
             _build(tmp_path, "d", "#define VALUE 7\n"),  # b.hpp, which the last manifest names, is absent
             _build(tmp_path, "e", "#define USE_B 1\n", b="#define VALUE 9\n")]
    assert [_value(obj) for obj in built] == [7, 8, 9, 7, 9]
    assert len(list((tmp_path / "objects").glob("*.o"))) == 3


def test_a_build_folder_with_a_space_in_its_name_is_the_same_entry(tmp_path):
    """The compiler's dependency list escapes a space in a file's name."""
    (tmp_path / "x.cpp").write_text(SOURCE)
    a = _build(tmp_path, "build one", "#define VALUE 7\n")
    b = _build(tmp_path, "build two", "#define VALUE 7\n")
    assert len(list((tmp_path / "objects").glob("*.o"))) == 1 and _value(b) == _value(a) == 7


def test_a_source_that_does_not_compile_says_why_and_caches_nothing(tmp_path):
    (tmp_path / "x.cpp").write_text(SOURCE.replace("return VALUE;", "return VALUE +;"))
    with pytest.raises(subprocess.CalledProcessError) as exc:
        _build(tmp_path, "a", "#define VALUE 7\n")
    assert "expected primary-expression" in exc.value.stderr
    assert not list((tmp_path / "objects").glob("*"))


def test_an_image_of_cached_objects_is_the_image_compiled_afresh(tmp_path):
    """The target image built again from another build's objects (another kept symbol makes
    another key): the same stack usage per function and flash per object, whose .su files and
    names the cached objects carry."""
    from tinydsm.config.robot import load_robot
    from tinydsm.toolchain import target_build as tb

    if not tb.available():
        pytest.skip(f"{tb.CXX} is not installed (scripts/toolchain installs it)")
    fresh = tb.build(load_robot(), root=tmp_path / "fresh")
    tb.build(load_robot(), keep=("dsm_target_step",), trap_heap=False, root=tmp_path / "cached")
    again = tb.build(load_robot(), root=tmp_path / "cached")
    assert len(list((tmp_path / "cached" / "objects").glob("*.o"))) == len(list((tmp_path / "fresh" / "objects").glob("*.o")))
    assert tb.stack_usage(again) == tb.stack_usage(fresh) and tb.stack_usage(again)
    assert tb.flash_by_object(again) == tb.flash_by_object(fresh)
