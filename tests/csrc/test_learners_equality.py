"""The C++ learners (csrc/src/learners/) are tinydsm/model/learners/ bit for bit, on their records
in an image: from a drawn state (the record's fields within their valid ranges, the
parameters within the config's bounds, the current A, f_cur and f_new, the rng state), the
proposal returns the same candidate, the update the same acceptance, and after each the
record's bytes, the rest of the image and the rng state are the same. Records outside the
image, unknown shapes and a corrupt Q action get an error code, and nothing changes."""

from __future__ import annotations

from hypothesis import assume, example, given
from hypothesis import strategies as st

from tinydsm.model.params import QParams, SaParams
from tinydsm.model.fixed import Q16_MAX, Q16_ONE, q16_exp, q16_muldiv
from tinydsm.model.layout import Record
from tinydsm.model.learners import annealing, qlearning, random
from tinydsm.model.learners.proposal import half_width
from tinydsm.model.rng import Rng
from tinydsm.model.sas import FORCE_MAX, TAU_MAX_MS

from tests.model.test_learners import Q_BEST, Q_EPSILON, SA_DROP
from tests.model.test_rng import rng_whose_next_draw_is

from .units import LEARNER_CODE, learner_image, q_params, ranges_of, rng_of, sa_params

OFFSET = 24  #: the record's image offset: away from 0, so an offset slip shows
SLACK = 16  #: bytes after the record, which must stay untouched
fitness = st.integers(0, Q16_ONE) | st.sampled_from([0, Q16_ONE])
unit_pos = st.integers(1, Q16_ONE)
words = st.tuples(*[st.integers(0, (1 << 32) - 1)] * 4).filter(any)


@st.composite
def shapes(draw):
    """k and each parameter's range: forces (atomic kinds) or a tau range in ms (move kinds)."""
    k = draw(st.sampled_from([1, 2]))
    if k == 2:
        return [(-FORCE_MAX, FORCE_MAX)] * 2
    lo = draw(st.integers(0, TAU_MAX_MS - 1))
    return [(lo, draw(st.integers(lo + 1, TAU_MAX_MS)))]


@st.composite
def sa_cases(draw):
    t_end = draw(st.integers(1, Q16_ONE))
    p = SaParams(T_start=draw(st.integers(t_end, 2 * Q16_ONE)), T_end=t_end, T_step=draw(st.integers(1, Q16_ONE)),
                 energy_scale=draw(st.integers(0, Q16_MAX) | st.just(100 * Q16_ONE)), step_gain=draw(unit_pos),
                 step_min=draw(unit_pos))
    return p, {"temperature": draw(st.integers(p.T_end, p.T_start))}


@st.composite
def q_cases(draw, k):
    eps_end = draw(st.integers(0, Q16_ONE))
    p = QParams(alpha=draw(st.integers(0, Q16_ONE)), eps_start=draw(st.integers(eps_end, Q16_ONE)), eps_end=eps_end,
                eps_decay=draw(unit_pos), step_gain=draw(unit_pos), step_min=draw(unit_pos))
    n = qlearning.n_actions(k)
    level = st.integers(-Q16_ONE, Q16_ONE)
    # few distinct Q-values, so the greedy choice ties often
    levels = draw(st.lists(level, min_size=1, max_size=3))
    fields = {"q": draw(st.lists(st.sampled_from(levels) | level, min_size=n, max_size=n)),
              "epsilon": draw(st.integers(0, Q16_ONE) | st.sampled_from([0, Q16_ONE])),
              "action": draw(st.integers(0, n - 1) | st.just(qlearning.REEVALUATE)),
              "rejections": draw(st.integers(0, 255) | st.sampled_from([n - 1, n, 255]))}
    return p, fields


class Case:
    """One learner record in a Python image and its copy in a C buffer."""

    def __init__(self, native, module, k: int, params, fields: dict, seed_words):
        self.native, self.module, self.k, self.params = native, module, k, params
        self.py_image = learner_image(module, k, params, fields, OFFSET, SLACK)
        self.rec = Record(self.py_image, OFFSET, module.layout(k, params))
        self.c_image = native.ffi.new("uint8_t[]", len(self.py_image))
        native.ffi.memmove(self.c_image, bytes(self.py_image), len(self.py_image))
        self.py_rng = Rng(0)
        self.py_rng.s = list(seed_words)
        self.c_rng = rng_of(native, seed_words)

    def same(self) -> bool:
        return (bytes(self.native.ffi.buffer(self.c_image)) == bytes(self.py_image)
                and tuple(self.c_rng.s) == self.py_rng.state_words())


def learner_params(native, name: str, params) -> list:
    """The learner's parameters as its C calls take them (none for random search)."""
    return [sa_params(native, params)] if name == "sa" else [q_params(native, params)] if name == "q" else []


def run(native, name: str, case: Case, cur, f_cur, ranges, f_new):
    """propose, then update, on both sides; every result and state compared after each."""
    ffi, lib = native.ffi, native.lib
    extra = learner_params(native, name, case.params)
    cand = ffi.new("int32_t[2]")
    code = getattr(lib, f"dsm_{name}_propose")(case.c_image, len(case.py_image), OFFSET, case.k,
                                                ffi.new("int32_t[]", cur), f_cur, ranges_of(native, ranges),
                                                case.c_rng, *extra, cand)
    expected = case.module.propose(case.rec, cur, f_cur, ranges, case.py_rng, case.params)
    assert code == 0
    assert list(cand)[:case.k] == expected
    assert case.same()
    accepted = ffi.new("uint8_t *", 7)
    code = getattr(lib, f"dsm_{name}_update")(case.c_image, len(case.py_image), OFFSET, case.k, f_new, f_cur,
                                               case.c_rng, *extra, accepted)
    assert code == 0
    assert accepted[0] == int(case.module.update(case.rec, f_new, f_cur, case.py_rng, case.params))
    assert case.same()


def current(draw_ranges, data):
    return [data.draw(st.integers(lo, hi) | st.sampled_from([lo, hi])) for lo, hi in draw_ranges]


@given(shapes(), sa_cases(), fitness, fitness, words, st.data())
@example([(-FORCE_MAX, FORCE_MAX)] * 2, (SaParams(), {"temperature": 66}), 0, 0, (1, 2, 3, 4), None)
def test_annealing_propose_and_update(native, ranges, case, f_cur, f_new, state, data):
    params, fields = case
    cur = current(ranges, data) if data is not None else [FORCE_MAX, -FORCE_MAX]
    run(native, "sa", Case(native, annealing, len(ranges), params, fields, state), cur, f_cur, ranges, f_new)


@given(shapes(), fitness, fitness, words, st.data())
def test_qlearning_propose_and_update(native, ranges, f_cur, f_new, state, data):
    k = len(ranges)
    params, fields = data.draw(q_cases(k))
    run(native, "q", Case(native, qlearning, k, params, fields, state), current(ranges, data), f_cur, ranges, f_new)


@given(shapes(), fitness, fitness, words, st.data())
def test_random_propose_and_update(native, ranges, f_cur, f_new, state, data):
    case = Case(native, random, len(ranges), None, {"cand": [0] * len(ranges)}, state)
    run(native, "random", case, current(ranges, data), f_cur, ranges, f_new)


def test_a_sequence_of_steps_stays_identical(native):
    """Twenty propose/update rounds in a row from init: the states the agent really visits."""
    lib = native.lib
    for name, module, params in (("sa", annealing, SaParams()), ("q", qlearning, QParams()), ("random", random, None)):
        for k, ranges in ((2, [(-FORCE_MAX, FORCE_MAX)] * 2), (1, [(0, TAU_MAX_MS)])):
            case = Case(native, module, k, params, {}, (11, 22, 33, 44))
            extra = learner_params(native, name, params)
            assert getattr(lib, f"dsm_{name}_init")(case.c_image, len(case.py_image), OFFSET, k, *extra) == 0
            module.init(case.rec, params)
            assert case.same()
            cur, f_cur = [lo for lo, _ in ranges], 0
            for step in range(20):
                f_new = (step * 7919) % Q16_ONE
                run(native, name, case, cur, f_cur, ranges, f_new)
                cand = [case.rec.get("cand", j) for j in range(k)]
                cur, f_cur = (cand, f_new) if f_new >= f_cur else (cur, f_cur)


def test_a_draw_at_the_acceptance_or_exploration_bound_decides_alike(native):
    """A worse SA candidate is taken only on a unit draw below its probability, and the Q-table
    explores only on one below epsilon: from draws at each bound and one under it
    (tests/model/test_learners.py), both sides decide and leave their records alike."""
    f_cur, f_new = SA_DROP
    e = q16_exp(q16_muldiv(f_new - f_cur, SaParams().energy_scale, SaParams().T_start))
    for unit in (e, e - 1):
        words = rng_whose_next_draw_is(unit << 16).state_words()
        case = Case(native, annealing, 1, SaParams(), {"temperature": SaParams().T_start}, words)
        accepted = native.ffi.new("uint8_t *", 7)
        assert native.lib.dsm_sa_update(case.c_image, len(case.py_image), OFFSET, 1, f_new, f_cur, case.c_rng,
                                        sa_params(native, SaParams()), accepted) == 0
        assert accepted[0] == int(annealing.update(case.rec, f_new, f_cur, case.py_rng, SaParams())) == (unit < e)
        assert case.same()
    q = [0] * qlearning.n_actions(2)
    q[Q_BEST] = 1000
    for unit in (Q_EPSILON, Q_EPSILON - 1):
        fields = {"q": q, "epsilon": Q_EPSILON, "action": 0, "rejections": 0}
        case = Case(native, qlearning, 2, QParams(), fields, rng_whose_next_draw_is(unit << 16).state_words())
        run(native, "q", case, [0, 0], 0, [(-FORCE_MAX, FORCE_MAX)] * 2, 0)
        assert (case.rec.get("action") == Q_BEST) == (unit == Q_EPSILON)


def test_the_rejection_count_saturates_at_255_alike(native):
    """A rejected move counts up to the uint8's 255 and stays there (the agent's propose
    re-evaluates from n on, so only a record written so reaches it; update takes it as it is)."""
    for rejections in (253, 254, 255):
        fields = {"q": [0] * qlearning.n_actions(2), "epsilon": 0, "action": 1, "rejections": rejections}
        case = Case(native, qlearning, 2, QParams(), fields, (1, 2, 3, 4))
        accepted = native.ffi.new("uint8_t *", 7)
        assert native.lib.dsm_q_update(case.c_image, len(case.py_image), OFFSET, 2, 0, Q16_ONE, case.c_rng,
                                       q_params(native, QParams()), accepted) == 0
        assert not qlearning.update(case.rec, 0, Q16_ONE, case.py_rng, QParams()) and accepted[0] == 0
        assert case.same() and case.rec.get("rejections") == min(rejections + 1, 255)


@given(st.integers(0, 200) | st.integers(-Q16_MAX, Q16_MAX), st.integers(0, 200) | st.integers(0, Q16_MAX),
       unit_pos, fitness, unit_pos, unit_pos)
@example(0, 0, Q16_ONE, Q16_ONE, Q16_ONE, 1)
@example(-FORCE_MAX, FORCE_MAX, Q16_ONE, 0, Q16_ONE, Q16_ONE)
@example(-(1 << 30), Q16_MAX, Q16_ONE, 0, Q16_ONE // 4, 1)  # the widest learned range a config admits
def test_half_width(native, lo, span, _, f_cur, gain, step_min):
    """Over every range a written skill may learn: hi - lo at most an int32 (skill_spec)."""
    assume(lo + span <= Q16_MAX)
    assert native.lib.dsm_half_width(lo, lo + span, f_cur, gain, step_min) == half_width(lo, lo + span, f_cur, gain,
                                                                                        step_min)


def test_record_sizes_and_the_move_count_are_the_models(native):
    lib = native.lib
    for k in (1, 2):
        assert lib.dsm_learner_record_bytes(LEARNER_CODE["sa"], k) == annealing.layout(k, SaParams()).size
        assert lib.dsm_learner_record_bytes(LEARNER_CODE["q"], k) == qlearning.layout(k, QParams()).size
        assert lib.dsm_learner_record_bytes(LEARNER_CODE["random"], k) == random.layout(k, None).size
        assert lib.dsm_q_n_actions(k) == qlearning.n_actions(k)
    assert lib.dsm_learner_record_bytes(LEARNER_CODE["sa"], 3) == 0
    assert lib.dsm_learner_record_bytes(LEARNER_CODE["none"], 1) == 0


PLACEMENT, SHAPE, CORRUPT = 19, 20, 8


def test_a_record_outside_the_image_or_of_no_shape_is_refused_and_nothing_changes(native):
    ffi, lib = native.ffi, native.lib
    size = random.layout(2, None).size  # the smallest record: outside for every learner
    image = ffi.new("uint8_t[]", 64)
    ffi.memmove(image, b"\x5a" * 64, 64)
    before = bytes(ffi.buffer(image))
    rng = rng_of(native, (1, 2, 3, 4))
    sa = sa_params(native, SaParams())
    cand, acc = ffi.new("int32_t[2]"), ffi.new("uint8_t *")
    cur, ranges = ffi.new("int32_t[2]"), ranges_of(native, [(-FORCE_MAX, FORCE_MAX)] * 2)
    for offset, k, expected in ((64 - size + 4, 2, PLACEMENT), (2, 2, PLACEMENT), (0xFFFFFFFC, 2, PLACEMENT),
                                (0, 0, SHAPE), (0, 3, SHAPE)):
        assert lib.dsm_sa_init(image, 64, offset, k, sa) == expected
        assert lib.dsm_sa_propose(image, 64, offset, k, cur, 0, ranges, rng, sa, cand) == expected
        assert lib.dsm_sa_update(image, 64, offset, k, 0, Q16_ONE, rng, sa, acc) == expected
        assert lib.dsm_random_propose(image, 64, offset, k, cur, 0, ranges, rng, cand) == expected
    assert bytes(ffi.buffer(image)) == before and tuple(rng.s) == (1, 2, 3, 4)


def test_a_record_at_a_misaligned_address_is_refused(native):
    """The learners read their record's words as words: the image's address plus the offset
    must be 4-aligned, not the offset alone."""
    ffi, lib = native.ffi, native.lib
    spare = ffi.new("uint8_t[]", 72)
    image = ffi.cast("uint8_t *", spare) + 1
    rng = rng_of(native, (1, 2, 3, 4))
    sa = sa_params(native, SaParams())
    cand, acc = ffi.new("int32_t[2]"), ffi.new("uint8_t *")
    cur, ranges = ffi.new("int32_t[2]"), ranges_of(native, [(-FORCE_MAX, FORCE_MAX)] * 2)
    assert lib.dsm_sa_init(image, 64, 0, 2, sa) == PLACEMENT
    assert lib.dsm_sa_propose(image, 64, 0, 2, cur, 0, ranges, rng, sa, cand) == PLACEMENT
    assert lib.dsm_random_update(image, 64, 0, 2, 0, Q16_ONE, rng, acc) == PLACEMENT
    assert lib.dsm_sa_init(ffi.cast("uint8_t *", spare) + 4, 64, 0, 2, sa) == 0


def test_a_corrupt_q_action_is_reported_where_the_model_fails(native):
    import pytest

    case = Case(native, qlearning, 2, QParams(), {"action": 8}, (1, 2, 3, 4))  # 8 moves: 0..7
    with pytest.raises(IndexError):
        qlearning.update(case.rec, 0, 0, case.py_rng, QParams())
    before = bytes(native.ffi.buffer(case.c_image))
    acc = native.ffi.new("uint8_t *", 7)
    code = native.lib.dsm_q_update(case.c_image, len(case.py_image), OFFSET, 2, 0, 0, case.c_rng,
                                   q_params(native, QParams()), acc)
    assert code == CORRUPT and acc[0] == 7
    assert bytes(native.ffi.buffer(case.c_image)) == before
