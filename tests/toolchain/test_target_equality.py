"""Three-way equality on the target ISA: the Python model, the host build and the
Cortex-M0+ image in unicorn agree on every C API function, on drawn inputs.

Scalar functions go through one table (CASES: one line per function); the allocators run
drawn operation sequences on an image that lives in target SRAM, and the image bytes are
compared with the model's after every operation. A test keeps the table complete: a
function added to csrc/include/tinydsm.h or tinydsm_test.h fails it until it has a case (or an allocator test)."""

from __future__ import annotations

import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tinydsm.codegen.abi import RUNTIME_ABI
from tests.csrc.codes import CODE, code_of
from tests.toolchain.three_way import Case, check_case, host_call, rng_of, rng_state, store_rng
from tests.toolchain.unit_cases import AGENT_CASES, UNIT_CASES
from tinydsm.toolchain.c_api import functions
from tinydsm.config.robot import load_robot
from tinydsm.model.errors import BudgetError
from tinydsm.model.layout import align_up
from tinydsm.model.memory import ARENA_HEADER, ArenaAllocator, BuddyAllocator
from tinydsm.model.rng import Rng, splitmix64

M32 = (1 << 32) - 1
M64 = (1 << 64) - 1
u32 = st.integers(0, M32)
u64 = st.integers(0, M64)
ns = st.integers(1, M32) | st.sampled_from([1, 2, 3, 7, 1 << 31, (1 << 31) + 1, 3 << 30, M32 - 1, M32])
counts = st.integers(0, 12)


def _rng(method: str):
    """The model of a dsm_rng_<method>(rng, args...) call."""
    def model(buf, *args):
        r = rng_of(buf)
        v = getattr(r, method)(*args)
        store_rng(r, buf)
        return v
    return model


def _fill(method: str):
    """The model of dsm_rng_fill_<...>(rng, [n,] out, count)."""
    def model(buf, *args):
        *head, out, count = args
        r = rng_of(buf)
        out[:] = struct.pack(f"<{count}I", *(getattr(r, method)(*head) for _ in range(count)))
        store_rng(r, buf)
    return model


def _seed(buf, seed, stream):
    store_rng(Rng(seed, stream), buf)


def _from_splitmix(buf, a, b):
    words = (a & M32, a >> 32, b & M32, b >> 32)
    buf[:] = struct.pack("<4I", *(words if any(words) else (1, 0, 0, 0)))


def _splitmix(buf):
    state, out = splitmix64(struct.unpack("<Q", buf)[0])
    buf[:] = struct.pack("<Q", state)
    return out


def _meta_bytes(heap_bytes, min_block, alignment):
    try:
        return BuddyAllocator.layout_for(heap_bytes, min_block, alignment).size
    except BudgetError:
        return 0


@st.composite
def _q16_range(draw):
    lo = draw(st.integers(-(1 << 31), (1 << 31) - 1))
    top = min((1 << 31) - 1, lo + M32 - 1)
    return draw(rng_state), lo, draw(st.integers(lo, top) | st.sampled_from([lo, top]))


def _with_out(n_strategy=None):
    """(rng, [n,] out buffer, count) for the fill functions."""
    head = (n_strategy,) if n_strategy is not None else ()
    return counts.flatmap(lambda c: st.tuples(rng_state, *head, st.just(bytearray(4 * c)), st.just(c)))


pow2 = st.integers(0, 16).map(lambda k: 1 << k)

#: One line per function: name, arguments, model.
CASES = [
    Case(name="dsm_runtime_abi", args=st.just(()), model=lambda: RUNTIME_ABI),
    Case(name="dsm_splitmix64", args=st.tuples(u64.map(lambda s: bytearray(struct.pack("<Q", s)))), model=_splitmix),
    Case(name="dsm_rng_seed", args=st.tuples(st.just(bytearray(16)), u64, u32), model=_seed),
    Case(name="dsm_rng_from_splitmix", args=st.tuples(st.just(bytearray(16)), u64 | st.just(0), u64 | st.just(0)),
         model=_from_splitmix),
    Case(name="dsm_rng_next_u32", args=st.tuples(rng_state), model=_rng("next_u32")),
    Case(name="dsm_rng_fill_u32", args=_with_out(), model=_fill("next_u32")),
    Case(name="dsm_rng_below", args=st.tuples(rng_state, ns), model=_rng("below")),
    Case(name="dsm_rng_fill_below", args=_with_out(ns), model=_fill("below")),
    Case(name="dsm_rng_q16_unit", args=st.tuples(rng_state), model=_rng("q16_unit")),
    Case(name="dsm_rng_q16_range", args=_q16_range(), model=_rng("q16_range")),
    Case(name="dsm_buddy_meta_bytes", args=st.tuples(pow2 | u32, pow2 | st.integers(0, 64), pow2 | st.integers(0, 9)),
         model=_meta_bytes),
    *UNIT_CASES,
    *AGENT_CASES,
]
#: The functions whose three-way check is an allocator sequence below.
ALLOCATOR_FUNCTIONS = {f"dsm_{kind}_{op}" for kind, ops in
                       [("arena", ("init", "alloc", "free", "reset", "check")),
                        ("buddy", ("validate", "init", "alloc", "free", "check"))] for op in ops}


#: The functions whose three-way check is the agent's lockstep below.
STEP_FUNCTIONS = {"dsm_replay_step", "dsm_step"}
#: The snapshot store's, checked three ways on the target's flash chip in test_persist_target.py.
STORE_FUNCTIONS = {"dsm_crc32", "dsm_persist_slots", "dsm_persist_boot", "dsm_persist_save"}
#: Those that return a string, checked below by the string each side's pointer names.
STRING_FUNCTIONS = {"dsm_strerror"}


def test_every_c_api_function_is_checked_three_ways():
    declared = {f.name for f in functions()}
    covered = {c.name for c in CASES} | ALLOCATOR_FUNCTIONS | STEP_FUNCTIONS | STORE_FUNCTIONS | STRING_FUNCTIONS
    assert declared - covered == set(), "add a Case (one line) for each"
    assert covered - declared == set()


def _c_string(target, address: int) -> str:
    out = bytearray()
    while (b := target.read(address + len(out), 1)) != b"\0":
        out += b
    return out.decode()


def test_the_code_names_agree_three_ways(native, target):
    """dsm_strerror names each of the header's codes alike on the host and the target, as the
    header names it (the model's side: the header's enum, tests/csrc/test_codes.py)."""
    for value in [*CODE.values(), 9, 99, 255, -1]:
        host = native.ffi.string(native.lib.dsm_strerror(value)).decode()
        assert _c_string(target, target.lib.dsm_strerror(value)) == host
        name = next((n for n, v in CODE.items() if v == value), None)
        assert host.startswith(f"{name}: ") if name else host == "unknown code"


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.name)
@given(data=st.data())
@settings(max_examples=40)
def test_python_host_and_target_agree(native, target, case, data):
    check_case(native, target, case, data.draw(case.args))


@pytest.mark.parametrize("case, args", [(c, a) for c in CASES for a in c.examples],
                         ids=lambda v: v.name if isinstance(v, Case) else "")
def test_python_host_and_target_agree_at_the_edges(native, target, case, args):
    check_case(native, target, case, args)


# -- the allocators on an image in target SRAM ---------------------------------------------

class Sides:
    """One allocator three times: Python on a bytearray, the host build on another, the
    target on an image at a target SRAM address; the same spec on each."""

    def __init__(self, native, target, size: int, spec_format: str, spec: dict) -> None:
        self.native, self.target, self.size = native, target, size
        self.py_image, self.host_image = bytearray(size), bytearray(size)
        target.release_all()  # one image at a time: a failed example leaves nothing behind
        self.address = target.alloc(size)
        self.spec = bytearray(struct.pack(spec_format, *spec.values()))

    def call(self, op: str, *args, out: bool = False) -> tuple[int, int | None]:
        """op(image, image_bytes, spec, *args[, &offset]) on host and target: the same code
        and offset (0xDEAD when untouched) on both; returns them."""
        host_out, target_out = (bytearray(struct.pack("<I", 0xDEAD)) for _ in range(2))
        h = host_call(self.native, op, self.host_image, self.size, self.spec, *args, *((host_out,) if out else ()))
        t = getattr(self.target.lib, op)(self.address, self.size, self.spec, *args, *((target_out,) if out else ()))
        assert t == h and target_out == host_out, (op, args)
        return h, struct.unpack("<I", host_out)[0] if out else None

    def same_images(self) -> None:
        target_image = self.target.read(self.address, self.size)
        assert target_image == bytes(self.host_image) == bytes(self.py_image)


ARENA_META = 8


@given(size=st.integers(0, 400), align_shift=st.integers(0, 4),
       ops=st.lists(st.tuples(st.sampled_from(["alloc", "free", "reset"]), st.integers(0, 420)), max_size=20))
def test_the_arena_on_target_sram_holds_the_models_image(native, target, size, align_shift, ops):
    alignment = 1 << align_shift
    image_bytes = ARENA_META + ARENA_HEADER.size + 8
    s = Sides(native, target, image_bytes, "<4I", dict(meta=ARENA_META, base=alignment * 2, size=size,
                                                        alignment=alignment))
    py = ArenaAllocator(size, alignment, meta=memoryview(s.py_image)[ARENA_META:ARENA_META + ARENA_HEADER.size],
                        base_address=alignment * 2)
    assert s.call("dsm_arena_init")[0] == 0
    s.same_images()
    for op, n in ops:
        if op == "alloc":
            code, off = s.call("dsm_arena_alloc", n, out=True)
            r = py.alloc(n)
            assert code == code_of(r) and off == (r.offset if r.ok else 0xDEAD)
        elif op == "free":
            assert s.call("dsm_arena_free", n)[0] == code_of(py.free(n))
        else:
            py.reset()
            assert s.call("dsm_arena_reset")[0] == 0
        s.same_images()
        assert s.call("dsm_arena_check")[0] == 0


@given(min_shift=st.integers(2, 6), top=st.integers(0, 5), align_shift=st.integers(0, 3),
       ops=st.lists(st.tuples(st.booleans(), st.integers(0, 2200)), max_size=20))
def test_the_buddy_heap_on_target_sram_holds_the_models_image(native, target, min_shift, top, align_shift, ops):
    min_block = 1 << min_shift
    heap_bytes = min_block << top
    alignment = min(1 << align_shift, min_block)
    meta_bytes = BuddyAllocator.layout_for(heap_bytes, min_block, alignment).size
    heap = align_up(meta_bytes, max(alignment, 8))
    size = heap + heap_bytes + 8
    s = Sides(native, target, size, "<5I", dict(meta=0, heap=heap, heap_bytes=heap_bytes, min_block=min_block,
                                                 alignment=alignment))
    view = memoryview(s.py_image)
    py = BuddyAllocator(heap_bytes, min_block, alignment, meta=view[:meta_bytes],
                        heap=view[heap:heap + heap_bytes], base_address=heap)
    assert s.call("dsm_buddy_init")[0] == 0
    assert host_call(native, "dsm_buddy_validate", size, s.spec) == target.lib.dsm_buddy_validate(size, s.spec) == 0
    s.same_images()
    live: list[int] = []
    for is_alloc, n in ops:
        if is_alloc or not live:
            code, off = s.call("dsm_buddy_alloc", n % (heap_bytes + min_block), out=True)
            r = py.alloc(n % (heap_bytes + min_block))
            assert code == code_of(r) and off == (r.offset if r.ok else 0xDEAD)
            if r.ok:
                live.append(r.offset)
        else:
            off = live.pop(n % len(live)) if n % 3 else n % (heap_bytes + min_block)  # live or any offset
            assert s.call("dsm_buddy_free", off)[0] == code_of(py.free(off))
            live = [o for o in live if o in py.ledger]
        s.same_images()
        assert s.call("dsm_buddy_check")[0] == 0


# -- the agent's step: the mailbox of the target image -------------------------------------

@pytest.mark.parametrize("entry", ["dsm_target_replay_step", "dsm_target_step"])
def test_the_agent_steps_alike_three_ways(native, target, entry):
    """The Python agent in the world, the host build replaying its packets and the target
    image stepping on them (dsm_replay_step, or dsm_step through the callback dsm_io): the
    same image, results and actions after every step."""
    from tinydsm.toolchain.target_agent import TargetAgent
    from tinydsm.sim.world import World
    from tinydsm.model.agent import Agent
    from tinydsm.toolchain.native import NativeAgent

    robot = load_robot()
    py, world = Agent(robot, 3), World(robot.world, 3)
    host, tgt = NativeAgent(robot, 3, module=native), TargetAgent(robot, 3, target=target)
    assert tgt.image == bytes(host.image) == bytes(py.memory.sram)
    for k in range(40):
        res = py.step(world)
        world.reset_if_near_wall()
        h, t = host.replay(res.poses), tgt.replay(res.poses, entry=entry)
        assert tgt.image == bytes(host.image) == bytes(py.memory.sram), f"step {k}"
        for name in ("step", "selected", "f_new", "learning", "accepted"):
            assert getattr(t, name) == getattr(h, name) == getattr(res, name), (k, name)
        assert t.codes == h.codes == list(res.codes)[:64] and t.n_poses == len(res.poses), k
        assert t.actions == h.actions == res.actions, k
        assert t.pool_count == bin(res.pool).count("1"), k


def test_a_mailbox_that_runs_short_says_so(target):
    from tinydsm.toolchain.target_agent import TargetAgent, TargetStepError
    from tinydsm.sim.world import World
    from tinydsm.model.agent import Agent

    robot = load_robot()
    res = Agent(robot, 4).step(World(robot.world, 4))
    for entry in ("dsm_target_replay_step", "dsm_target_step"):
        tgt = TargetAgent(robot, 4, target=target)
        with pytest.raises(TargetStepError) as e:
            tgt.replay(res.poses[:-1], entry=entry)
        assert e.value.code == 65  # REPLAY_EXHAUSTED
