"""The C++ arena (csrc/src/memory/arena.cpp) against tinydsm/model/memory/arena.py: the same
operations give the same offsets and codes and leave the same image, and the C++ checker
names the same broken rule as the Python one."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, rule

from tests.csrc.codes import code_of, py_check
from tinydsm.model.memory import ARENA_HEADER, AllocError, ArenaAllocator

META = 8  #: the header's offset in the test image (after a guard word)
GUARD = 8  #: bytes after the header that nothing may touch
IMAGE = META + ARENA_HEADER.size + GUARD




class Pair:
    """One arena on each side, each on its own image laid out the same way."""

    def __init__(self, native, size: int, alignment: int, base: int) -> None:
        self.ffi, self.lib = native.ffi, native.lib
        self.py_image = bytearray(IMAGE)
        self.c_image = bytearray(IMAGE)
        self.py = ArenaAllocator(size, alignment, meta=memoryview(self.py_image)[META:META + ARENA_HEADER.size],
                                 base_address=base)
        self.spec = self.ffi.new("dsm_arena_spec *", dict(meta=META, base=base, size=size, alignment=alignment))
        self.buf = self.ffi.from_buffer("uint8_t[]", self.c_image)
        assert self.lib.dsm_arena_init(self.buf, IMAGE, self.spec) == 0

    def alloc(self, n: int) -> tuple[int, int | None]:
        out = self.ffi.new("uint32_t *", 0xDEAD)
        c = self.lib.dsm_arena_alloc(self.buf, IMAGE, self.spec, n, out)
        py = self.py.alloc(n)
        assert c == code_of(py)
        assert out[0] == (py.offset if py.ok else 0xDEAD)
        return c, out[0]

    def free(self, off: int) -> None:
        assert self.lib.dsm_arena_free(self.buf, IMAGE, self.spec, off) == code_of(self.py.free(off))

    def reset(self) -> None:
        self.py.reset()
        assert self.lib.dsm_arena_reset(self.buf, IMAGE, self.spec) == 0

    def c_check(self, image: bytearray | None = None) -> int:
        buf = self.buf if image is None else self.ffi.from_buffer("uint8_t[]", image)
        return self.lib.dsm_arena_check(buf, IMAGE, self.spec)


class ArenaEquality(RuleBasedStateMachine):
    """Drawn sizes, frees of any offset, resets: both sides agree after every operation."""

    native = None  # set by the test from the fixture

    @initialize(size=st.integers(0, 512), align_shift=st.integers(0, 4), base_blocks=st.integers(0, 4))
    def setup(self, size, align_shift, base_blocks):
        alignment = 1 << align_shift
        self.size = size
        self.pair = Pair(self.native, size, alignment, base_blocks * alignment)

    @rule(data=st.data())
    def alloc(self, data):
        self.pair.alloc(data.draw(st.integers(0, self.size + 16)))

    @rule(data=st.data())
    def free(self, data):
        self.pair.free(data.draw(st.integers(0, self.size + 16)))

    @rule()
    def reset(self):
        self.pair.reset()

    @invariant()
    def same_image_and_both_consistent(self):
        if not hasattr(self, "pair"):
            return
        p = self.pair
        assert p.c_image == p.py_image
        assert p.c_image[META + ARENA_HEADER.size:] == bytes(GUARD) and p.c_image[:META] == bytes(META)
        p.py.check_invariants()
        assert p.c_check() == 0


TestArenaEquality = ArenaEquality.TestCase
TestArenaEquality.settings = settings(stateful_step_count=30)


@pytest.fixture(autouse=True)
def _bind_native(native):
    ArenaEquality.native = native


def test_a_fresh_header_is_the_same_bytes(native):
    p = Pair(native, 200, 8, 64)
    assert p.c_image == p.py_image
    assert p.py_image[META:META + 16] == (64).to_bytes(4, "little") + (200).to_bytes(4, "little") + bytes(8)


@pytest.mark.parametrize("field, value, code", [
    ("base", 8, 32), ("size", 100, 32), ("top", 3, 45), ("high_water", 12, 45),
    ("top", 208, 46), ("high_water", 8, 46),
])
def test_the_checkers_agree_on_a_corrupt_header(native, field, value, code):
    p = Pair(native, 200, 8, 64)
    p.alloc(30)
    p.py.meta.set(field, value)
    assert py_check(p.py) == code
    assert p.c_check(p.py_image) == code


@given(st.integers(0, 15), st.integers(0, 255), st.lists(st.integers(1, 40), max_size=5))
def test_the_checkers_agree_on_any_corrupt_header_byte(native, index, byte, sizes):
    p = Pair(native, 240, 8, 16)
    for n in sizes:
        p.alloc(n)
    p.py_image[META + index] = byte
    assert p.c_check(p.py_image) == py_check(p.py)
    image = bytearray(p.py_image)
    p.c_image[:] = image  # the C side works on the corrupt header without a fault
    out = native.ffi.new("uint32_t *")
    assert native.lib.dsm_arena_alloc(p.buf, IMAGE, p.spec, 8, out) in {0, *map(int, AllocError)}
    assert native.lib.dsm_arena_free(p.buf, IMAGE, p.spec, 8) in set(map(int, AllocError))


@pytest.mark.parametrize("spec, code", [
    (dict(meta=META, base=0, size=64, alignment=12), 16),  # memory.alignment
    (dict(meta=META, base=0, size=64, alignment=0), 16),
    (dict(meta=META, base=4, size=64, alignment=8), 19),  # base not aligned
    (dict(meta=META + 2, base=0, size=64, alignment=8), 19),  # header not 4-aligned
    (dict(meta=IMAGE - 8, base=0, size=64, alignment=8), 19),  # header leaves the image
    (dict(meta=0xFFFFFFF0, base=0, size=64, alignment=8), 19),  # no wrap-around
])
def test_bad_settings_are_refused_and_write_nothing(native, spec, code):
    image = bytearray(IMAGE)
    buf = native.ffi.from_buffer("uint8_t[]", image)
    s = native.ffi.new("dsm_arena_spec *", spec)
    assert native.lib.dsm_arena_init(buf, IMAGE, s) == code
    assert native.lib.dsm_arena_alloc(buf, IMAGE, s, 8, native.ffi.new("uint32_t *")) == code
    assert image == bytearray(IMAGE)
