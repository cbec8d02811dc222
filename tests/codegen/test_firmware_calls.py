"""codegen.pico.RUNTIME_CALLS is what the firmware's sources call of the C API, so the DSM core's
flash (bench/bench_core_flash.py, target_build's ``api``) is measured on what the firmware
links. The SDK build's ELF is checked against the same list in test_generate_sdk.py."""

from __future__ import annotations

import re

import pytest

from tinydsm.codegen.pico import FIRMWARE_DIR, FIRMWARE_SOURCES, RUNTIME_CALLS
from tinydsm.toolchain import target_build
from tinydsm.toolchain.c_api import HEADER, functions


def test_the_firmware_calls_exactly_the_listed_functions():
    api = {f.name for f in functions((HEADER,))}
    called = set()
    for name in FIRMWARE_SOURCES:
        text = (FIRMWARE_DIR / name).read_text()
        text = re.sub(r"//[^\n]*|/\*.*?\*/", "", text, flags=re.S)  # a comment names functions, calls none
        called |= {m for m in re.findall(r"\b(dsm_\w+)\s*\(", text) if m in api}
    assert called == set(RUNTIME_CALLS)


def test_an_api_outside_the_header_is_refused():
    with pytest.raises(ValueError, match="dsm_no_such_call"):
        target_build.build(None, api=("dsm_init", "dsm_no_such_call"))  # refused before anything is built
