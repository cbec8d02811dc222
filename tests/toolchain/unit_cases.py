"""The three-way cases of the units and the agent: one Case per C API function.

The models are the model's own functions (tinydsm/), wrapped where the runtime's header
gives a value where the model raises (tests/csrc/c_models.py, shared with the host tests);
the argument strategies are the host equality tests' own (tests/csrc/test_*_equality.py),
turned into the bytes the C API takes (tinydsm/toolchain/structs.py). Each case names its edges
(``examples``), which are checked every run.
"""

from __future__ import annotations

import struct
from functools import cache

from hypothesis import strategies as st

from tinydsm.toolchain.structs import c_struct, pack, unpack
from tests.csrc import c_models as cm
from tests.csrc import test_fitness_equality as fit
from tests.csrc import test_fixed_equality as fx
from tests.csrc import test_learners_equality as le
from tests.csrc import test_motivation_equality as mo
from tests.csrc import test_persist_equality as pst
from tests.csrc import test_program_equality as pe
from tests.csrc import test_reasoner_equality as rs
from tests.csrc import test_skills_equality as sk
from tests.csrc.units import LEARNER_CODE, learner_image
from tinydsm.model import assessment, expr
from tinydsm.config.robot import MAX_OBSERVATIONS, load_robot
from tinydsm.model.params import PROGRESS_POST, QParams, SaParams
from tinydsm.model.fixed import DEG_180, Q16_HALF, Q16_MAX, Q16_MIN, Q16_ONE, Q48_MUL_PRODUCT_MAX
from tinydsm.model.learners import annealing, qlearning, random
from tinydsm.model.sas import FORCE_MAX, PosePacket

from .three_way import Case, rng_of, store_rng

__all__ = ["UNIT_CASES", "AGENT_CASES", "ROBOT"]

INT64_MIN, INT64_MAX = fx.INT64_MIN, fx.INT64_MAX
M32 = (1 << 32) - 1
ROBOT = load_robot()  #: the robot the session's target image and host build are built for


def i32s(values) -> bytearray:
    return bytearray(struct.pack(f"<{len(values)}i", *values))


def i64s(values) -> bytearray:
    return bytearray(struct.pack(f"<{len(values)}q", *values))


def ints(buf: bytes, fmt: str = "i") -> list[int]:
    return list(struct.unpack(f"<{len(buf) // struct.calcsize(fmt)}{fmt}", buf))


def pose(p: PosePacket) -> bytearray:
    return pack("dsm_pose", x=p.x, y=p.y, psi=p.psi, seq=p.seq)


def packet(buf: bytes) -> PosePacket:
    return PosePacket(**unpack("dsm_pose", buf))


def _out(size: int):
    return st.just(bytearray(size))


# -- fixed point -------------------------------------------------------------------------------

def _rotate(x, y, angle, ox, oy):
    ox[:], oy[:] = (struct.pack("<i", v) for v in cm.rotate_deg(x, y, angle))


def _table(which, out, cap):
    t = cm.fixed_table(which)
    n = min(cap, len(t))
    out[:8 * n] = i64s(t[:n])
    return len(t)


_M = Q16_ONE
UNIT_CASES = [
    Case(name="dsm_q16_sat", args=st.tuples(fx.int64s | fx.int32s), model=cm.q16_sat,
         examples=[(Q16_MAX + 1,), (Q16_MIN - 1,), (INT64_MIN,), (INT64_MAX,)]),
    Case(name="dsm_q16_from_int", args=st.tuples(fx.int32s), model=cm.fixed.q16_from_int,
         examples=[(1 << 15,), (-(1 << 15),), ((1 << 15) - 1,), (-(1 << 15) - 1,), (Q16_MIN,)]),
    Case(name="dsm_q16_add", args=st.tuples(fx.q16, fx.q16), model=cm.fixed.q16_add,
         examples=[(Q16_MAX, 1), (Q16_MIN, -1), (Q16_MIN, Q16_MAX)]),
    Case(name="dsm_q16_sub", args=st.tuples(fx.q16, fx.q16), model=cm.fixed.q16_sub,
         examples=[(Q16_MIN, 1), (Q16_MAX, -1), (0, Q16_MIN)]),
    Case(name="dsm_q16_abs", args=st.tuples(fx.int32s), model=cm.fixed.q16_abs, examples=[(Q16_MIN,), (-1,)]),
    Case(name="dsm_q16_mul", args=st.tuples(fx.q16, fx.q16), model=cm.fixed.q16_mul,
         examples=[(1, Q16_HALF), (-1, Q16_HALF), (3, Q16_HALF), (Q16_MIN, Q16_MIN), (Q16_MAX, Q16_MAX)]),
    Case(name="dsm_q16_div", args=st.tuples(fx.q16, fx.q16), model=cm.fixed.q16_div,
         examples=[(1, 2 * _M), (-1, 2 * _M), (Q16_MIN, -1), (Q16_MIN, 1), (7, 0), (-7, 0), (0, 0)]),
    Case(name="dsm_q16_muldiv", args=st.tuples(fx.q16, fx.q16, fx.q16), model=cm.fixed.q16_muldiv,
         examples=[(1, 1, 2), (-1, 1, 2), (Q16_MIN, Q16_MIN, 1), (Q16_MIN, Q16_MIN, -1), (Q16_MIN, Q16_MAX, 0)]),
    Case(name="dsm_div_round_away", args=st.tuples(fx.div_domain | st.integers(-1000, 1000) | st.just(INT64_MIN),
                                                   fx.int64s | st.integers(-9, 9)),
         model=cm.div_round_away,
         examples=[(5, 2), (-5, 2), (5, -2), (INT64_MAX, -1), (INT64_MAX // 2 + 1, INT64_MAX), (7, 0),
                   (INT64_MIN, 1), (INT64_MIN, -1), (INT64_MIN, 3), (5, INT64_MIN), (-(1 << 62), INT64_MIN)]),
    Case(name="dsm_q48_mul", args=fx.q48_pairs | st.tuples(fx.int64s, fx.int64s), model=cm.q48_mul,
         examples=[(1, Q48_MUL_PRODUCT_MAX), (-1, Q48_MUL_PRODUCT_MAX), (1, Q48_MUL_PRODUCT_MAX + 1),
                   (-1, Q48_MUL_PRODUCT_MAX + 1), (INT64_MIN, -1), (INT64_MIN, INT64_MIN), (-1, Q16_HALF)]),
    Case(name="dsm_isqrt64", args=st.tuples(st.integers(0, (1 << 64) - 1) | st.integers(0, 1 << 20)),
         model=cm.fixed.isqrt64, examples=[(0,), (1,), ((1 << 64) - 1,), (1 << 62,), (((1 << 32) - 1) ** 2 - 1,)]),
    Case(name="dsm_q16_sqrt", args=st.tuples(fx.q16), model=cm.fixed.q16_sqrt,
         examples=[(Q16_MAX,), (Q16_MIN,), (0,), (1,), (_M - 1,), (1 << 30,)]),
    Case(name="dsm_q16_log2", args=st.tuples(fx.q16), model=cm.fixed.q16_log2,
         examples=[(Q16_MAX,), (Q16_MIN,), (0,), (1,), (_M - 1,), (_M + 1,), ((1 << 30) - 1,)]),
    Case(name="dsm_q16_exp2", args=st.tuples(fx.int32s | st.integers(-18 * _M, 16 * _M)), model=cm.fixed.q16_exp2,
         examples=[(15 * _M,), (15 * _M - 1,), (-17 * _M,), (-17 * _M - 1,), (-1,), (Q16_MIN,), (Q16_MAX,)]),
    Case(name="dsm_q16_exp", args=st.tuples(fx.int64s | st.integers(-(1 << 40), 1 << 40)), model=cm.fixed.q16_exp,
         examples=[(fx.EXP_WRAP_EDGE,), (fx.EXP_WRAP_EDGE + 1,), (INT64_MIN,), (INT64_MAX,), (Q16_MIN - 1,),
                   (-_M,)]),
    Case(name="dsm_q16_wrap_deg", args=st.tuples(fx.int32s), model=cm.fixed.q16_wrap_deg,
         examples=[(DEG_180,), (DEG_180 - 1,), (-DEG_180,), (-DEG_180 - 1,), (Q16_MIN,), (Q16_MAX,)]),
    Case(name="dsm_q16_rotate_deg", args=st.tuples(fx.q16, fx.q16, fx.angles, _out(4), _out(4)), model=_rotate,
         examples=[(Q16_MIN, Q16_MIN, DEG_180 - 1, bytearray(4), bytearray(4)),
                   (Q16_MAX, Q16_MAX, 45 * _M, bytearray(4), bytearray(4)),
                   (Q16_MIN, Q16_MAX, -135 * _M, bytearray(4), bytearray(4))]),
    Case(name="dsm_fixed_table",
         args=st.tuples(st.integers(0, 5) | st.integers(0, 255), st.integers(0, 20)).map(
             lambda a: (a[0], bytearray(8 * a[1]), a[1])), model=_table,
         examples=[(0, bytearray(8 * 17), 17), (1, bytearray(0), 0), (3, bytearray(8 * 7), 7), (9, bytearray(8), 1)]),
]


# -- the reasoner and fitness ------------------------------------------------------------------

def _observe(start, end, out):
    m = cm.observe(packet(start), packet(end))
    if m is None:
        return cm.DOMAIN
    out[:] = pack("dsm_motion", dx=m.dx, dy=m.dy, dpsi=m.dpsi)
    return 0


def _pose_median(packets, n, out):
    got = cm.pose_median([packet(bytes(packets[16 * i:16 * i + 16])) for i in range(n)])
    if got is None:
        return cm.DOMAIN
    out[:] = pose(got)
    return 0


def _packets(draw_k=st.sampled_from([1, 3, 5, 7, 9]) | st.integers(0, 11)):
    """dsm_pose_median's arguments: k packets (room for 11), k, the out pose."""
    return draw_k.flatmap(lambda k: st.tuples(
        st.lists(rs.poses | rs.median_poses, min_size=11, max_size=11).map(lambda ps: bytearray(b"".join(map(pose, ps)))),
        st.just(k), st.just(pose(PosePacket(7, 7, 7, 7)))))


def _vectors(draw_n=st.integers(0, MAX_OBSERVATIONS)):
    return draw_n.flatmap(lambda n: st.tuples(*(st.lists(v, min_size=n, max_size=n)
                                                for v in (fit.values, fit.ranges, fit.values))))


def _error_vector(t, r, o, n, out):
    out[:4 * n] = i32s([cm.fitness_error(*e) for e in zip(ints(t)[:n], ints(r)[:n], ints(o)[:n])])


def _fitness(t, r, o, n):
    return cm.fitness(ints(t)[:n], ints(r)[:n], ints(o)[:n])


def _tro(v, with_out: bool):
    t, r, o = v
    n = len(t)
    pad = lambda xs: i32s(xs or [0])  # noqa: E731  (a zero-length array still has an address)
    return (pad(t), pad(r), pad(o), n, *((bytearray(4 * max(n, 1)),) if with_out else ()))


UNIT_CASES += [
    Case(name="dsm_pose_in_domain", args=st.tuples(rs.any_poses.map(pose)),
         model=lambda p: int(cm.pose_in_domain(packet(p))),
         examples=[(pose(rs.CORNER),), (pose(PosePacket(rs.POSE_XY_MAX + 1, 0, 0, 0)),),
                   (pose(PosePacket(0, 0, rs.PSI_MIN - 1, 0)),), (pose(PosePacket(0, 0, Q16_MIN, 0)),)]),
    Case(name="dsm_observe", args=st.tuples((rs.poses | rs.any_poses).map(pose), (rs.poses | rs.any_poses).map(pose),
                                            st.just(pack("dsm_motion", dx=7, dy=7, dpsi=7))),
         model=_observe,
         examples=[(pose(rs.CORNER), pose(rs.OPPOSITE), bytearray(12)),
                   (pose(rs.OPPOSITE), pose(rs.CORNER), bytearray(12)),
                   (pose(PosePacket(rs.POSE_XY_MAX + 1, 0, 0, 0)), pose(rs.CORNER), bytearray(12))]),
    Case(name="dsm_pose_median", args=_packets(), model=_pose_median,
         examples=[(bytearray(b"".join(pose(q) for q in rs.ACROSS_180)) + bytearray(16 * 8), 3, bytearray(16)),
                   (bytearray(16 * 11), 2, bytearray(16)), (bytearray(16 * 11), 11, bytearray(16))]),
    Case(name="dsm_fitness_error", args=st.tuples(fit.values, fit.ranges | st.integers(Q16_MIN, -1), fit.values),
         model=cm.fitness_error,
         examples=[(0, 0, 0), (0, 0, 1), (Q16_MIN, 1, Q16_MAX), (0, 2 * _M, 1), (0, 1, 16), (0, 1, 15), (0, -1, 5)]),
    Case(name="dsm_error_vector", args=_vectors().map(lambda v: _tro(v, True)), model=_error_vector,
         examples=[_tro(([0] * 16, [1] * 16, [Q16_MAX] * 16), True), _tro(([], [], []), True)]),
    Case(name="dsm_fitness", args=_vectors().map(lambda v: _tro(v, False)), model=_fitness,
         examples=[_tro(([0] * 16, [1] * 16, [Q16_MAX] * 16), False), _tro(([0], [_M], [0]), False),
                   _tro(([], [], []), False)]),
]


# -- assessment --------------------------------------------------------------------------------

UNIT_CASES += [
    Case(name="dsm_history_push", args=st.tuples(st.integers(0, M32), st.integers(0, 255), st.integers(0, 40)),
         model=cm.history_push, examples=[(M32, 1, 32), (M32, 0, 31), (5, 1, 0)]),
    Case(name="dsm_mastered", args=st.tuples(st.integers(0, M32), st.integers(0, 40)),
         model=lambda h, m: int(assessment.mastered(h, m)), examples=[(0, 1), (M32, 32), (M32, 33)]),
    Case(name="dsm_needs_reassessment", args=st.tuples(fit.values, fit.values, st.integers(0, 12)),
         model=lambda a, b, k: int(assessment.needs_reassessment(a, b, k)),
         examples=[(Q16_ONE, Q16_ONE, 3), (Q16_ONE - 1, Q16_ONE, 3), (Q16_ONE, 0, 1)]),
    Case(name="dsm_median_fitness", args=st.tuples(st.lists(fit.values, min_size=9, max_size=9).map(i32s),
                                                   st.integers(0, 12)),
         model=lambda fs, k: cm.median_fitness(ints(fs), k),
         examples=[(i32s([3, 1, 2, 0, 0, 0, 0, 0, 0]), 3), (i32s([Q16_MAX, Q16_MIN] + [0] * 7), 2)]),
    Case(name="dsm_fails_next", args=st.tuples(st.integers(0, 300) | st.integers(0, M32), fit.values),
         model=assessment.fails_next, examples=[(254, 0), (255, 0), (M32, 0), (7, 1), (0, Q16_MIN)]),
    Case(name="dsm_needs_base_recheck", args=st.tuples(st.integers(0, 300), st.integers(0, 300)),
         model=lambda n, r: int(assessment.needs_base_recheck(n, r)), examples=[(0, 0), (1, 1), (0, 1), (255, 255)]),
]

# -- motivation --------------------------------------------------------------------------------

def im(p) -> bytearray:
    fields = {f: getattr(p, f) for f in ("N_init", "N_limit", "beta", "gamma", "p_scale", "p_offset", "p_post",
                                         "f_threshold", "progress_min")}
    return pack("dsm_im_params", fields, progress_post=PROGRESS_POST.index(p.progress_post))


def im_of(buf: bytes):
    v = unpack("dsm_im_params", buf)
    return mo.ImParams(**{**v, "progress_post": PROGRESS_POST[v["progress_post"]]})


def _select(cands, m, count, rng):
    r = rng_of(rng)
    got = cm.select(ints(cands, "H")[:count], ints(m, "q")[:count], r)
    store_rng(r, rng)
    return got


def _pool(p, words):
    candidates, m = p
    return (bytearray(struct.pack(f"<{len(candidates)}H", *candidates)), i64s(m), len(m),
            bytearray(struct.pack("<4I", *words)))


UNIT_CASES += [
    Case(name="dsm_novelty_next", args=st.tuples(mo.magnitudes, st.integers(0, 1), mo.ims.map(im)),
         model=lambda n, e, p: mo.novelty_next(n, bool(e), im_of(p)),
         examples=[(0, 0, im(mo.DEFAULT)), (100 * _M, 0, im(mo.DEFAULT)), (mo.CAP, 1, im(mo.DEFAULT))]),
    Case(name="dsm_progress", args=st.tuples(mo.unit, mo.thresholds, mo.ims.map(im)),
         model=lambda f, t, p: mo.progress(f, t, im_of(p)),
         examples=[(62259, 62259, im(mo.DEFAULT)), (62258, 62259, im(mo.DEFAULT)), (0, 1, im(mo.DEFAULT))]),
    Case(name="dsm_difficulty",
         args=(st.lists(mo.unit, max_size=40) | st.lists(fx.int32s, max_size=8)).map(lambda p: (i32s(p or [0]),
                                                                                                  len(p))),
         model=lambda p, n: mo.difficulty(ints(p)[:n]),
         examples=[(i32s([0]), 0), (i32s([_M] * 32), 32), (i32s([Q16_MAX] * 2), 2), (i32s([Q16_MIN]), 1)]),
    Case(name="dsm_motivation", args=st.tuples(mo.magnitudes | fx.int32s, st.integers(-2 * mo.CAP, 2 * mo.CAP) | fx.int32s,
                                               st.integers(0, 16 * _M) | fx.int32s),
         model=cm.motivation,
         examples=[(mo.CAP, 2 * mo.CAP, 16 * _M), (mo.CAP, -2 * mo.CAP, 16 * _M), (1, -_M // 2, _M),
                   (Q16_MIN, Q16_MIN, Q16_MIN), (Q16_MAX, Q16_MAX, Q16_MAX)]),
    Case(name="dsm_select", args=st.builds(_pool, mo.pools(), mo.words), model=_select,
         examples=[_pool(([1, 2, 3], [5, 5, 5]), (1, 2, 3, 4)), _pool(([3], [0]), (1, 2, 3, 4)),
                   (bytearray(2), bytearray(8), 0, bytearray(struct.pack("<4I", 1, 2, 3, 4)))]),
]


# -- skills ------------------------------------------------------------------------------------

_SPEC_INTS = ("f_threshold", "tau_ms", "min_distance", "psi_range", "min_angle", "xy_range", "distance", "angle",
              "tau_min_ms", "tau_max_ms", "repeat", "range_mm")


def spec(s) -> bytearray:
    from tests.csrc.units import KIND_CODE, NO_SKILL

    return pack("dsm_skill_spec", {f: getattr(s, f) for f in _SPEC_INTS}, kind=KIND_CODE[s.kind],
                learner=LEARNER_CODE[s.learner], monitor_steps=int(s.monitor_steps), base=NO_SKILL)


def spec_of(buf: bytes):
    from tinydsm.model.params import SKILL_KINDS, SkillSpec

    v = unpack("dsm_skill_spec", buf)
    learner = {c: k for k, c in LEARNER_CODE.items()}[v["learner"]]
    return SkillSpec(name="s", kind=list(SKILL_KINDS)[v["kind"]], learner=learner, monitor_steps=bool(v["monitor_steps"]),
                     **{f: v[f] for f in _SPEC_INTS})


def _ranges(s, out):
    r = sk.param_ranges(spec_of(s))
    out[:8 * len(r)] = i32s([x for lo_hi in r for x in lo_hi])
    return len(r)


def _actions(s, params, base, out):
    a = cm.actions(spec_of(s), ints(params), ints(base))
    if a is None:
        return cm.DOMAIN
    out[:] = i32s([x for m in a for x in (m.value, m.tau_ms)])
    return 0


def _vectors_of(s, m, t, r, o):
    vs = sk.fitness_vectors(spec_of(s), sk.Motion(**unpack("dsm_motion", m)))
    for buf, v in zip((t, r, o), vs):
        buf[:4 * len(v)] = i32s(list(v))
    return len(vs[0])


_forces = st.lists(sk.forces, min_size=2, max_size=2).map(i32s)
_ATOMIC = next(s for s in ROBOT.skills if s.kind.startswith("atomic"))
_MOVE = next(s for s in ROBOT.skills if s.kind.startswith("move"))
_SEQ = next(s for s in ROBOT.skills if s.kind == "sequence")
UNIT_CASES += [
    Case(name="dsm_param_ranges", args=st.tuples((sk.specs() | st.sampled_from(ROBOT.skills)).map(spec), _out(16)),
         model=_ranges, examples=[(spec(s), bytearray(16)) for s in ROBOT.skills]),
    Case(name="dsm_actions",
         args=sk.specs().flatmap(lambda s: st.tuples(
             st.just(spec(s)), _forces if s.kind.startswith("atomic") else st.integers(
                 s.tau_min_ms, s.tau_max_ms).map(lambda t: i32s([t, 0])), _forces, _out(16))),
         model=_actions,
         examples=[(spec(s), i32s(p), i32s([-FORCE_MAX, FORCE_MAX]), bytearray(16))
                   for s, p in ((_ATOMIC, [FORCE_MAX, -FORCE_MAX]), (_ATOMIC, [-FORCE_MAX, 0]), (_MOVE, [0, 0]),
                                (_MOVE, [sk.TAU_MAX_MS, 0]), (_SEQ, [1, 1]))]),
    Case(name="dsm_fitness_vectors",
         args=st.tuples((sk.specs() | st.sampled_from(ROBOT.skills)).map(spec),
                        sk.motions.map(lambda m: pack("dsm_motion", dx=m.dx, dy=m.dy, dpsi=m.dpsi)),
                        _out(12), _out(12), _out(12)),
         model=_vectors_of,
         examples=[(spec(s), pack("dsm_motion", dx=sk.MOTION_XY, dy=-sk.MOTION_XY, dpsi=-DEG_180), bytearray(12),
                    bytearray(12), bytearray(12)) for s in ROBOT.skills]),
]


# -- the fitness language ----------------------------------------------------------------------

_OP = c_struct("dsm_program_op").size
_SENTINEL = -0x5A5A5A5B  #: in every out-buffer: a word the call did not write keeps it


def program(code) -> bytearray:
    """Postfix (opcode, argument) pairs as dsm_program_op[]; one zero op for none (an address)."""
    return bytearray(b"".join(pack("dsm_program_op", op=op, arg=arg) for op, arg in code or [(0, 0)]))


def program_of(buf: bytes) -> list[tuple[int, int]]:
    return [(v["op"], v["arg"]) for v in (unpack("dsm_program_op", buf[i:i + _OP]) for i in range(0, len(buf), _OP))]


def _in_domain(dom):
    return st.tuples(*(st.integers(lo, hi) | st.sampled_from([lo, hi]) for lo, hi in dom))


@st.composite
def _term(draw):
    """(postfix, obs, t) of one term of a drawn skill's fitness (pe.programs), at a point of its
    domain, with the targets t of that point (none for a t term, or some it does not read)."""
    p, dom = draw(pe.programs())
    obs = list(draw(_in_domain(dom)))
    t = p.fitness_vectors(obs)[0]
    v = draw(st.sampled_from("tro"))
    e = draw(st.sampled_from(getattr(p, v)))
    code = expr.postfix(expr.fold(e) if draw(st.booleans()) else e)
    return code, obs, t if v != "t" else t[:draw(st.integers(0, len(t)))]


_ARG = st.integers(Q16_MIN, Q16_MAX)
_NOT_A_SHIFT = st.integers(32, Q16_MAX) | st.integers(Q16_MIN, -1) | st.sampled_from([32, -1])


@st.composite
def malformed(draw, code, n_obs: int, n_t: int):
    """``code`` made one of the ways the runtime refuses (DSM_E_PROG_*): none or too many
    instructions, an instruction the runtime refuses put anywhere, cut short, a value left over,
    an operation on nothing. What is not refused is an admitted term's subterm: its own value."""
    i = draw(st.integers(0, len(code) - 1))
    bad = st.one_of(
        st.tuples(st.integers(len(expr.OPS), 255), _ARG),  # no such operation
        st.just((expr.OPS.index("div"), 0)),
        st.tuples(st.sampled_from([expr.OPS.index("shr"), expr.OPS.index("shl")]), _NOT_A_SHIFT),
        st.tuples(st.just(0), st.integers(n_obs, Q16_MAX) | st.integers(Q16_MIN, -1) | st.just(n_obs)),
        st.tuples(st.just(1), st.integers(n_t, Q16_MAX) | st.integers(Q16_MIN, -1) | st.just(n_t)))
    way = draw(st.sampled_from(["empty", "long", "bad", "short", "extra", "under"]))
    if way == "empty":
        return []
    if way == "long":
        return (code * (expr.MAX_NODES + 1))[:draw(st.integers(expr.MAX_NODES + 1, 40))]
    if way == "bad":
        return code[:i] + [draw(bad)] + code[i + 1:]
    if way == "short":
        return code[:i]  # [] at i = 0
    if way == "extra":
        return code + [(expr.OPS.index("const"), draw(_ARG))]
    return [(draw(st.sampled_from(range(3, len(expr.OPS)))), draw(st.integers(0, 31)))] + code


def _eval_args(code, obs, t, n=None, out=_SENTINEL):
    return program(code), len(code) if n is None else n, i32s(obs or [0]), len(obs), i32s(t or [0]), len(t), \
        i32s([out])


@st.composite
def _eval_drawn(draw):
    code, obs, t = draw(_term())
    if draw(st.booleans()):
        code = draw(malformed(code, len(obs), len(t)))
    return _eval_args(code, obs, t)


def _eval(code, n, obs, n_obs, t, n_t, out):
    if any(b is None for b in (code, obs, t, out)):
        return cm.ARGUMENT
    rc, value = cm.program_eval(program_of(code), n, ints(obs)[:n_obs], ints(t)[:n_t])
    if rc == 0:
        out[:] = i32s([value])
    return rc


def _table_args(code, lens, n, obs, n_vec=16):
    out = lambda: i32s([_SENTINEL] * n_vec)  # noqa: E731
    # one op past the table: an empty last term has an address to start at
    return program(code + [(0, 0)]), bytearray(lens or [0]), n, i32s(obs), len(obs), out(), out(), out()


@st.composite
def _table_drawn(draw):
    """A drawn skill's table (pe.programs) at a point of its domain; or the table with one
    term made malformed (a t term reading a target among the ways), or an n out of 1..16."""
    p, dom = draw(pe.programs())
    obs = list(draw(_in_domain(dom)))
    code, lens = p.fitness_table()
    n = len(p.t)
    way = draw(st.sampled_from(["as is", "a term", "n"]))
    if way == "a term":
        j = draw(st.integers(0, 3 * n - 1))
        at = sum(lens[:j])
        bad = draw(malformed(code[at:at + lens[j]], len(obs), 0 if j < n else n))
        code, lens = code[:at] + bad + code[at + lens[j]:], lens[:j] + [len(bad)] + lens[j + 1:]
    elif way == "n":
        n = draw(st.sampled_from([0, 17, 255, M32]))
    return _table_args(code, lens, n, obs)


def _fitness_table(code, lens, n, obs, n_obs, t, r, o):
    got, vectors = cm.program_fitness(program_of(code), list(lens), n, ints(obs)[:n_obs])
    for buf, v in zip((t, r, o), vectors):
        buf[:4 * len(v)] = i32s(v)
    return got


_OBS, _T = expr.OPS.index("obs"), expr.OPS.index("t")
_CNST, _SHR = expr.OPS.index("const"), expr.OPS.index("shr")
_CORNER = [sk.MOTION_XY, -sk.MOTION_XY, -DEG_180]
_DX20 = expr.postfix(("max", ("obs", 0), ("const", 20 * _M)))
_DEEPEST = [(_OBS, 2)] + [(_SHR, 0)] * (expr.MAX_NODES - 1)  # the longest program there is


def _one_bad_term(s, j, bad):
    code, lens = s.program.fitness_table()
    at = sum(lens[:j])
    return _table_args(code[:at] + bad + code[at + lens[j]:], lens[:j] + [len(bad)] + lens[j + 1:],
                       len(s.program.t), _CORNER)


UNIT_CASES += [
    Case(name="dsm_program_eval", args=_eval_drawn(), model=_eval,
         examples=[
             _eval_args(_DX20, _CORNER, []), _eval_args(_DEEPEST, _CORNER, []),
             _eval_args(_DEEPEST + [(_SHR, 0)], _CORNER, []),  # 33 instructions
             _eval_args([(_T, 1)], _CORNER, [5, -7]), _eval_args([(_T, 0)], _CORNER, []),
             _eval_args([], _CORNER, []), _eval_args(_DX20, _CORNER, [], n=M32),
             # test_program_equality's malformed programs, one per code
             *(_eval_args(c, [0, 0, 0], []) for c in ([(2, 1), (7, 0)], [(4, 0)], [(2, 1), (2, 1)], [(0, 3)],
                                                       [(2, 0)] * 33)),
             _eval_args([(_OBS, -1)], _CORNER, []), _eval_args([(_OBS, 0), (_SHR, 32)], _CORNER, []),
             _eval_args([(_OBS, 0), (_SHR, -1)], _CORNER, []), _eval_args([(_OBS, 0), (13, 0)], _CORNER, []),
             _eval_args([(255, 0)], _CORNER, []),
             # a null pointer, one at a time: DSM_E_ARGUMENT before anything is read
             *((*a[:i], None, *a[i + 1:]) for a in [_eval_args(_DX20, _CORNER, [])] for i in (0, 2, 4, 6)),
             (None, 0, None, 0, None, 0, None)]),
    Case(name="dsm_program_fitness", args=_table_drawn(), model=_fitness_table,
         examples=[
             *(_table_args(*s.program.fitness_table(), len(s.program.t), _CORNER) for s in ROBOT.skills),
             *(_table_args(*ROBOT.skills[0].program.fitness_table(), n, _CORNER) for n in (0, 17)),
             _one_bad_term(ROBOT.skills[0], 0, [(_T, 0)]),  # a t term reads no target
             _one_bad_term(ROBOT.skills[0], len(ROBOT.skills[0].program.t), []),  # an empty r term
             _one_bad_term(ROBOT.skills[0], 3 * len(ROBOT.skills[0].program.t) - 1, _DEEPEST + [(_SHR, 0)]),
             _one_bad_term(ROBOT.skills[0], 3 * len(ROBOT.skills[0].program.t) - 1, _DEEPEST)]),
]


# -- the learners on a record in an image ------------------------------------------------------

_MODULES = {"sa": annealing, "q": qlearning, "random": random}
_PARAMS = {"sa": ("dsm_sa_params", SaParams), "q": ("dsm_q_params", QParams)}


def params_bytes(name: str, p) -> list[bytearray]:
    if name not in _PARAMS:
        return []
    cname, _ = _PARAMS[name]
    return [pack(cname, {f: getattr(p, f) for f in unpack(cname, bytes(64))})]


def params_of(name: str, buf: bytes | None):
    if name not in _PARAMS:
        return None
    cname, cls = _PARAMS[name]
    return cls(**unpack(cname, buf))


def _learner_call(name: str, op: str):
    """The model of dsm_<name>_<op>: the record is checked as the runtime checks it (placement,
    shape), then the model's learner runs on it; the rng and the outputs are written back."""
    module = _MODULES[name]
    with_params = name in _PARAMS

    def model(image, image_bytes, offset, k, *rest):
        rest = list(rest)
        pbuf = rest.pop(-2 if op != "init" else -1) if with_params else None
        p = params_of(name, pbuf)
        code = cm.learner_placement(module, k, p, image_bytes, offset)
        if code:
            return code
        rec = cm.record(image, offset, module.layout(k, p))
        if op == "init":
            module.init(rec, p)
            return 0
        if op == "propose":
            cur, f_cur, ranges, rbuf, cand = rest
            r = rng_of(rbuf)
            got = module.propose(rec, ints(cur)[:k], f_cur, list(zip(*[iter(ints(ranges)[:2 * k])] * 2)), r, p)
            cand[:4 * k] = i32s(got)
        else:
            f_new, f_cur, rbuf, accepted = rest
            r = rng_of(rbuf)
            accepted[:] = bytes([int(module.update(rec, f_new, f_cur, r, p))])
        store_rng(r, rbuf)
        return 0
    return model


@st.composite
def learner_args(draw, name: str, op: str):
    """A drawn record state and the call's other arguments, as the host tests draw them."""
    ranges = draw(le.shapes())
    k = len(ranges)
    if name == "sa":
        p, fields = draw(le.sa_cases())
    elif name == "q":
        p, fields = draw(le.q_cases(k))
    else:
        p, fields = None, {"cand": [0] * k}
    image = learner_image(_MODULES[name], k, p, fields, le.OFFSET, le.SLACK)
    head = (image, len(image), le.OFFSET, k)
    rng = bytearray(struct.pack("<4I", *draw(le.words)))
    pb = params_bytes(name, p)
    if op == "init":
        return (*head, *pb)
    if op == "propose":
        cur = [draw(st.integers(lo, hi) | st.sampled_from([lo, hi])) for lo, hi in ranges]
        return (*head, i32s(cur + [0] * (2 - k)), draw(le.fitness), i32s([x for r in ranges for x in r]), rng, *pb,
                bytearray(8))
    return (*head, draw(le.fitness), draw(le.fitness), rng, *pb, bytearray(b"\x07"))


def _refusals(name: str, op: str) -> list[tuple]:
    """Records outside the image and shapes without a record: the runtime's codes, nothing written."""
    p = {"sa": SaParams(), "q": QParams()}.get(name)
    pb = params_bytes(name, p)
    image = bytearray(b"\x5a" * 64)
    rng = bytearray(struct.pack("<4I", 1, 2, 3, 4))
    size = random.layout(2, None).size
    out = []
    for offset, k in ((64 - size + 4, 2), (2, 2), (0xFFFFFFFC, 2), (0, 0), (0, 3)):
        head = (bytearray(image), 64, offset, k)
        if op == "init":
            out.append((*head, *pb))
        elif op == "propose":
            out.append((*head, i32s([0, 0]), 0, i32s([-FORCE_MAX, FORCE_MAX] * 2), bytearray(rng), *pb, bytearray(8)))
        else:
            out.append((*head, 0, Q16_ONE, bytearray(rng), *pb, bytearray(b"\x07")))
    return out


UNIT_CASES += [
    Case(name="dsm_learner_record_bytes", args=st.tuples(st.integers(0, 5), st.integers(0, 4)),
         model=cm.learner_record_bytes, examples=[(1, 1), (2, 2), (3, 2), (1, 3), (0, 1), (2, 0), (255, 1)]),
    Case(name="dsm_q_n_actions", args=st.tuples(st.integers(0, 20)), model=qlearning.n_actions,
         examples=[(0,), (1,), (2,), (20,)]),
    Case(name="dsm_half_width",
         args=st.tuples(st.integers(0, 200), st.integers(0, 200), le.fitness, le.unit_pos, le.unit_pos).map(
             lambda a: (a[0], a[0] + a[1], *a[2:])),
         model=cm.half_width, examples=[(0, 0, Q16_ONE, Q16_ONE, 1), (-FORCE_MAX, FORCE_MAX, 0, Q16_ONE, Q16_ONE)]),
    *[Case(name=f"dsm_{name}_{op}", args=learner_args(name, op), model=_learner_call(name, op),
           examples=_refusals(name, op))
      for name in ("sa", "q", "random") for op in ("init", "propose", "update")],
]


# -- the flash store's geometry ----------------------------------------------------------------

def _persist_geometry(offset, sectors, image_bytes, out):
    got = cm.persist_geometry(offset, sectors, image_bytes)
    if got is not None:
        out[:] = struct.pack("<7I", *got)
    return 0 if got is not None else cm.GEOMETRY


UNIT_CASES += [
    Case(name="dsm_persist_geometry",
         args=st.tuples(pst.GEO_OFFSETS, pst.GEO_SECTORS, pst.GEO_IMAGES, st.just(bytearray(28))),
         model=_persist_geometry,
         examples=[(0, 4, 232, bytearray(28)), (0, 2, 4072, bytearray(28)), (0, 8, 8168, bytearray(28)),
                   (1, 4, 232, bytearray(28)), (0, 1, 232, bytearray(28))]),
]


# -- the agent ---------------------------------------------------------------------------------

@cache
def fresh_image(seed: int) -> bytes:
    from tinydsm.model.agent import Agent

    return bytes(Agent(ROBOT, seed).memory.sram)


def _init(image, image_bytes, seed):
    if image_bytes != len(image) or image_bytes != len(fresh_image(0)):
        return cm.IMAGE_SIZE
    image[:] = fresh_image(seed)
    return 0


_SEEDS = st.integers(0, (1 << 64) - 1) | st.sampled_from([0, 1, (1 << 64) - 1])
_HEADER_FLIPS = st.sampled_from([None, 0, 4, 12])  # magic, version, plan hash


def _flipped(seed: int, at) -> tuple:
    image = bytearray(fresh_image(seed))
    if at is not None:
        image[at] ^= 1
    return image, len(image)


AGENT_CASES = [
    Case(name="dsm_image_bytes", args=st.just(()), model=lambda: len(fresh_image(0))),
    Case(name="dsm_plan_hash", args=st.just(()), model=lambda: cm.image_plan_hash(fresh_image(0))),
    Case(name="dsm_n_actuators", args=st.just(()), model=lambda: len(ROBOT.sas_actuators)),
    Case(name="dsm_init", args=st.tuples(st.sampled_from([0, 1, -1]), _SEEDS).map(
        lambda a: (bytearray(len(fresh_image(0)) + a[0]), len(fresh_image(0)) + a[0], a[1])),
         model=_init, examples=[(bytearray(len(fresh_image(0))), len(fresh_image(0)), (1 << 64) - 1)]),
    Case(name="dsm_check_image", args=st.builds(_flipped, st.integers(0, 3), _HEADER_FLIPS),
         model=lambda image, n: cm.check_image(ROBOT, image, n),
         examples=[_flipped(1, None), _flipped(1, 0), _flipped(1, 4), _flipped(1, 12),
                   (bytearray(fresh_image(1)), len(fresh_image(1)) - 1)]),
]
