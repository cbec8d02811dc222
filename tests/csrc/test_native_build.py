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


# --- a build that fails, as a command reports it --------------------------------------------


def _config(tmp_path, name: str):
    """The built-in robot under another name: a config no build of the session has made."""
    from importlib import resources

    text = resources.files("tinydsm").joinpath("configs/millirobot.toml").read_text()
    path = tmp_path / f"{name}.toml"
    path.write_text(text.replace('name = "millirobot"', f'name = "{name}"', 1))
    return str(path)


def _compiler(tmp_path, real: str) -> str:
    """A compiler that is ``real`` for ``--version`` and fails every compile, as a source it refused would."""
    script = tmp_path / "refusing-cxx"
    script.write_text(f'#!/bin/sh\nif [ "$1" = "--version" ]; then exec {real} --version; fi\n'
                      'echo "agent.cpp:1:2: error: a refused line" >&2\nexit 1\n')
    script.chmod(0o755)
    return str(script)


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_a_missing_host_compiler_is_one_line_and_exit_2(tmp_path, monkeypatch, capsys):
    from tinydsm.cli import main

    monkeypatch.setattr(native_build, "CXX", str(tmp_path / "no-g++"))
    monkeypatch.setattr(native_build.build_cache, "tool_id", lambda tool: "none")
    assert main(["verify", "--config", _config(tmp_path, "nocompiler"), "--minutes", "0.1"]) == 2
    assert _one_line(capsys) == (f"tinydsm verify: error: runtime build: {tmp_path / 'no-g++'} is not installed "
                                 "(scripts/toolchain installs the compilers; CXX and ARM_CXX name others)")


def test_a_source_the_compiler_refuses_is_one_line_with_its_first_error(tmp_path, monkeypatch, capsys):
    from tinydsm.cli import main

    monkeypatch.setattr(native_build, "CXX", _compiler(tmp_path, "g++"))
    out = tmp_path / "run"
    assert main(["run", "--agent", "native", "--config", _config(tmp_path, "refused"), "--minutes", "0.1",
                 "--out", str(out)]) == 2
    line = _one_line(capsys)
    assert line.startswith(f"tinydsm run: error: runtime build: refusing-cxx failed on {CSRC}/")
    assert line.endswith(".cpp: agent.cpp:1:2: error: a refused line")
    assert not out.exists()


def test_a_target_image_the_arm_compiler_refuses_is_one_line(tmp_path, monkeypatch, capsys):
    import pytest

    from tinydsm.cli import main
    from tinydsm.toolchain import target_build

    if not target_build.available():
        pytest.skip(f"{target_build.CXX} is not installed (scripts/toolchain installs it)")
    monkeypatch.setattr(target_build, "CXX", _compiler(tmp_path, target_build.CXX))
    assert main(["verify", "--target", "--config", _config(tmp_path, "refused_arm"), "--minutes", "0.1"]) == 2
    assert _one_line(capsys).endswith(".cpp: agent.cpp:1:2: error: a refused line")


def test_every_robot_s_module_enters_one_wrapper_and_runs_its_own_runtime(tmp_path, monkeypatch):
    """The cffi wrapper declares no robot's layout: it is compiled once and then taken from the
    object cache, and each robot's module, entered under its own name, still runs its own
    runtime and tables (two loaded in one process keep their own plan)."""
    import subprocess
    from pathlib import Path

    from tinydsm.model.agent import Agent
    from tinydsm.toolchain import object_cache

    (tmp_path / object_cache.FOLDER).symlink_to(native_build.BUILD_ROOT / object_cache.FOLDER)
    examples = Path(__file__).resolve().parents[2] / "examples"
    robots = [load_robot(examples / name) for name in ("led-robot.toml", "no-motors.toml")]
    first = native_build.load_path(native_build.build(robots[0], root=tmp_path).path)
    compiled: list[str] = []
    real = subprocess.run

    def run(cmd, *args, **kwargs):
        if "-c" in cmd:
            compiled.append(Path(cmd[cmd.index("-c") + 1]).name)
        return real(cmd, *args, **kwargs)

    monkeypatch.setattr(subprocess, "run", run)
    second = native_build.load_path(native_build.build(robots[1], root=tmp_path).path)
    assert "module_entry.cpp" in compiled and f"{native_build._WRAPPER_MODULE}.cpp" not in compiled
    hashes = [m.lib.dsm_plan_hash() for m in (first, second)]
    assert hashes == [Agent(r, 1).state.get("plan_hash") for r in robots] and hashes[0] != hashes[1]
