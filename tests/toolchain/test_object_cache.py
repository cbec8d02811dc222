"""The object cache (tinydsm/toolchain/object_cache.py): one entry per preprocessed text and
compile command, whatever build folder the rendered headers sit in."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from tinydsm.toolchain.object_cache import compile_object

pytestmark = pytest.mark.skipif(shutil.which("g++") is None, reason="g++ is not installed (scripts/toolchain)")

SOURCE = '#include "gen.hpp"\nextern "C" int f(void) { return VALUE; }\n'


def _build(tmp_path, name: str, header: str, *flags: str):
    """Compile SOURCE in a build folder ``name`` whose rendered gen.hpp is ``header``."""
    build = tmp_path / name
    build.mkdir()
    (build / "gen.hpp").write_text(header)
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
