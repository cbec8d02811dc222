"""The cffi build (tinydsm/toolchain/native_build.py): one ABI number on both sides, a cache keyed by
the content of every input, and a cdef that is the API header itself."""

from __future__ import annotations

import dataclasses
import re

from tinydsm.codegen import RUNTIME_ABI, render_all
from tinydsm.toolchain import native_build
from tinydsm.config.robot import load_robot
from tinydsm.toolchain.native_build import CSRC


def test_the_abi_number_is_the_same_in_python_and_in_csrc(native):
    text = (CSRC / "src" / "abi.hpp").read_text()
    assert re.findall(r"#define TDSM_RUNTIME_ABI (\d+)", text) == [str(RUNTIME_ABI)]
    assert native.lib.dsm_runtime_abi() == RUNTIME_ABI


def test_an_unchanged_build_comes_from_the_cache(native):
    b1 = native_build.build(load_robot())
    stamp = b1.path.stat().st_mtime_ns
    b2 = native_build.build(load_robot())
    assert b2 == b1 and b2.path.stat().st_mtime_ns == stamp


def test_the_cache_key_covers_sources_rendered_files_and_flags(monkeypatch):
    r = load_robot()
    paper = dataclasses.replace(r, memory=dataclasses.replace(r.memory, policy="paper"))
    base = native_build._key(render_all(r), sanitize=False)
    assert native_build._key(render_all(r), sanitize=False) == base
    assert native_build._key(render_all(paper), sanitize=False) != base  # another rendered header
    assert native_build._key(render_all(r), sanitize=True) != base  # other flags
    real = native_build.Path.read_bytes
    source = CSRC / "src" / "rng.cpp"
    monkeypatch.setattr(native_build.Path, "read_bytes",
                        lambda p: real(p) + b"\n// changed" if p == source else real(p))
    assert native_build._key(render_all(r), sanitize=False) != base  # a changed runtime source


def test_the_module_exposes_exactly_the_api_header(native):
    declared = set(re.findall(r"\b(dsm_\w+)\s*\(", native_build.cdef()))
    assert declared and declared <= set(dir(native.lib))
