"""What each C API function returns, from the model: tinydsm's own functions, and where the
model raises outside a function's domain, the value the runtime's header states instead
(csrc/include/tinydsm.h). Shared by the host equality tests and the three-way target tests."""

from __future__ import annotations

from tinydsm.model import fixed
from tinydsm.model.fitness import E_CLAMP, error, fitness as _fitness
from tinydsm.model.fixed import (
    CORDIC_ATAN_Q24,
    CORDIC_GAIN_Q30,
    DEG_180,
    DEG_360,
    EXP2_TABLE_Q30,
    LOG2E_Q30,
    Q16_HALF,
    Q16_MAX,
    Q16_MIN,
    Q16_ONE,
    Q48_MUL_PRODUCT_MAX,
)
from tinydsm.model.layout import Record
from tinydsm.model.learners.proposal import half_width
from tinydsm.model.motivation import select as _select
from tinydsm.model.reasoner import Motion, observe as _observe
from tinydsm.model.sas import PosePacket, pose_in_domain
from tinydsm.model.skills import actions as _actions, n_params

from .codes import CODE
from .units import NO_SKILL

INT64_MIN, INT64_MAX = -(1 << 63), (1 << 63) - 1
#: A record outside the image, a k without a record; an argument outside the model's domain.
PLACEMENT, SHAPE, DOMAIN = CODE["DSM_E_PLACEMENT"], CODE["DSM_E_SHAPE"], CODE["DSM_E_DOMAIN"]
#: A store the runtime has no slots in.
GEOMETRY = CODE["DSM_E_GEOMETRY"]
#: The image's size, magic, version and plan hash.
IMAGE_SIZE, IMAGE_MAGIC, IMAGE_VERSION, PLAN_HASH = (CODE[f"DSM_E_{n}"] for n in ("IMAGE_SIZE", "IMAGE_MAGIC",
                                                                                  "IMAGE_VERSION", "PLAN_HASH"))

q16_sat = fixed.q16_sat
rotate_deg = fixed.q16_rotate_deg
__all__ = ["fixed", "q16_sat", "rotate_deg", "div_round_away", "q48_mul", "motivation", "fixed_table", "observe",
           "pose_in_domain", "pose_median", "persist_geometry", "fitness_error", "fitness", "select", "actions", "half_width", "learner_record_bytes",
           "learner_placement", "record", "check_image", "image_plan_hash", "NO_SKILL"]


def _sat64(v: int) -> int:
    return max(INT64_MIN, min(INT64_MAX, v))


def div_round_away(num: int, den: int) -> int:
    """0 for den = 0; the model's quotient saturated to int64 (INT64_MIN / -1)."""
    return 0 if den == 0 else _sat64(fixed.div_round_away(num, den))


def q48_mul(a: int, b: int) -> int:
    """Outside |a * b| <= Q48_MUL_PRODUCT_MAX: saturated by the product's sign."""
    try:
        return fixed.q48_mul(a, b)
    except ValueError:
        return INT64_MAX if (a < 0) == (b < 0) else INT64_MIN


def motivation(n: int, p: int, d: int) -> int:
    """tinydsm.model.motivation.motivation with the runtime's saturating products."""
    return q48_mul(q48_mul(n, p), d)


def fixed_table(which: int) -> list[int]:
    """dsm_fixed_table's tables by number; [] for an unknown one."""
    return {0: list(EXP2_TABLE_Q30), 1: list(CORDIC_ATAN_Q24), 2: [LOG2E_Q30, CORDIC_GAIN_Q30],
            3: [Q16_ONE, Q16_HALF, Q16_MAX, Q16_MIN, DEG_180, DEG_360, Q48_MUL_PRODUCT_MAX]}.get(which, [])


def observe(start: PosePacket, end: PosePacket) -> Motion | None:
    """The motion, or None (DSM_E_DOMAIN) when a packet is outside the pose domain."""
    if not (pose_in_domain(start) and pose_in_domain(end)):
        return None
    return _observe(start, end)


def pose_median(packets: list[PosePacket]) -> PosePacket | None:
    """sas.pose_median, or None (DSM_E_DOMAIN) for a count pose_samples does not allow (the
    model raises for an even one) or a packet outside the pose domain."""
    from tinydsm.model.sas import POSE_SAMPLES, pose_median as _median

    if len(packets) not in POSE_SAMPLES or not all(pose_in_domain(q) for q in packets):
        return None
    return _median(packets)


def persist_geometry(offset: int, sectors: int, image_bytes: int) -> tuple[int, ...] | None:
    """persist.geometry's fields in dsm_persist_geometry's order, or None (DSM_E_GEOMETRY) where the model
    raises (fewer than two erase groups) or the runtime refuses what the config never gives:
    an offset off a sector, more than 0xFFFFF sectors, an image over 16 MiB."""
    from tinydsm.model.persist import SECTOR, geometry

    if offset % SECTOR or sectors > 0xFFFFF or image_bytes > 1 << 24:
        return None
    try:
        g = geometry(offset, sectors * SECTOR, image_bytes)
    except ValueError:
        return None
    return (g.offset, g.image_bytes, g.record_bytes, g.slot_bytes, g.group_bytes, g.per_group, g.groups)


def fitness_error(t: int, r: int, o: int) -> int:
    """A negative range (outside the domain) gives the clamp."""
    return E_CLAMP if r < 0 else error(t, r, o)


def fitness(t: list[int], r: list[int], o: list[int]) -> int:
    """No observations give 0 (the model divides by zero)."""
    return 0 if not t else _fitness(t, r, o)


def select(candidates: list[int], m: list[int], rng) -> int:
    """An empty pool gives NO_SKILL and draws nothing."""
    return NO_SKILL if not candidates else _select(candidates, m, rng)


def actions(spec, params: list[int], base: list[int]):
    """A's one action of an atomic or move skill; None for a sequence (DSM_E_DOMAIN)."""
    if spec.kind == "sequence":
        return None
    (a,) = _actions(spec, params[:n_params(spec)], base, (0, 1), 2)  # a kind's two motors
    return a


def learner_record_bytes(learner: int, k: int) -> int:
    """The record's size for learner code 1 sa, 2 q, 3 random and k in (1, 2); else 0."""
    from tinydsm.model.params import QParams, SaParams
    from tinydsm.model.learners import annealing, qlearning, random

    module = {1: (annealing, SaParams()), 2: (qlearning, QParams()), 3: (random, None)}.get(learner)
    if module is None or k not in (1, 2):
        return 0
    return module[0].layout(k, module[1]).size


def learner_placement(module, k: int, params, image_bytes: int, offset: int) -> int:
    """The runtime's check of a learner record (csrc/test/units.cpp check_record): SHAPE when
    no record has k parameters, PLACEMENT when it is not 4-aligned inside the image; else 0."""
    if k not in (1, 2):
        return SHAPE
    if offset % 4 or offset + module.layout(k, params).size > image_bytes:
        return PLACEMENT
    return 0


def record(image: bytearray, offset: int, layout) -> Record:
    return Record(image, offset, layout)


def image_plan_hash(image: bytes) -> int:
    return int.from_bytes(image[12:16], "little")


def check_image(robot, image: bytes, image_bytes: int) -> int:
    """dsm_check_image of a fresh image with at most its header changed: the first of size,
    magic, version and plan hash that differs from a fresh image's (the fields Agent.from_image
    checks, in its order), else 0. The model must refuse exactly the images given a code."""
    from tinydsm.model.agent import Agent
    from tinydsm.model.errors import ImageError

    good = bytes(Agent(robot, 0).memory.sram)
    code = next((c for c, at in ((IMAGE_MAGIC, 0), (IMAGE_VERSION, 4), (PLAN_HASH, 12))
                 if image[at:at + 4] != good[at:at + 4]), 0)
    if image_bytes != len(good):
        code = IMAGE_SIZE
    try:
        Agent.from_image(robot, bytes(image[:image_bytes]))
        refused = False
    except (ImageError, ValueError):
        refused = True
    assert refused == (code != 0), (code, refused)
    return code



def history_push(history: int, passed: int, window: int) -> int:
    """assessment.history_push as the C API takes it: a uint32 history, window capped at 32."""
    from tinydsm.model.assessment import history_push as _push

    return _push(history, bool(passed), min(window, 32))


def median_fitness(fs: list[int], k: int) -> int:
    """assessment.median_fitness; 0 for a count the model refuses (even, or above 9)."""
    from tinydsm.model.assessment import CANDIDATE_EXECUTIONS, median_fitness as _median

    return _median(fs[:k]) if k in CANDIDATE_EXECUTIONS else 0


#: Why the runtime refuses a malformed program (tinydsm.h DSM_E_PROG_*), and a null pointer.
PROG_EMPTY, PROG_BAD_OP, PROG_STACK, PROG_FIELD, PROG_TOO_LONG = (CODE[f"DSM_E_PROG_{n}"] for n in (
    "EMPTY", "BAD_OP", "STACK", "FIELD", "TOO_LONG"))
ARGUMENT = CODE["DSM_E_ARGUMENT"]
_BINARY = ("add", "sub", "min", "max")


def program_tree(code: list[tuple[int, int]], n: int, n_obs: int, n_t: int) -> tuple[int, tuple | None]:
    """(0, the expression whose expr.postfix is ``code[:n]``), or (the code the runtime refuses
    it with, None): its checks in its order (the length, then each instruction's operands
    before its argument, then one value left). Arguments are int32, indices unsigned."""
    from tinydsm.model import expr

    if n == 0:
        return PROG_EMPTY, None
    if n > expr.MAX_NODES:
        return PROG_TOO_LONG, None
    stack: list[tuple] = []
    for op, arg in code[:n]:
        name = expr.OPS[op] if op < len(expr.OPS) else None
        if op > expr.OPS.index("const") and len(stack) < (2 if name in _BINARY else 1):
            return PROG_STACK, None
        if name in ("obs", "t"):
            if not 0 <= arg < (n_obs if name == "obs" else n_t):
                return PROG_FIELD, None
            stack.append((name, arg))
        elif name == "const":
            stack.append((name, arg))
        elif name in ("neg", "abs"):
            stack.append((name, stack.pop()))
        elif name == "mul" or name == "div" and arg != 0 or name in ("shr", "shl") and 0 <= arg <= 31:
            stack.append((name, stack.pop(), arg))
        elif name in _BINARY:
            b = stack.pop()
            stack.append((name, stack.pop(), b))
        else:
            return PROG_BAD_OP, None
    return (0, stack[0]) if len(stack) == 1 else (PROG_STACK, None)


def program_eval(code: list[tuple[int, int]], n: int, obs: list[int], t: list[int]) -> tuple[int, int | None]:
    """dsm_program_eval on code[:n], the program of an admitted expression or a malformed one:
    (0, the model's value) or (its refusal code, None)."""
    from tinydsm.model.expr import evaluate

    rc, e = program_tree(code, n, len(obs), len(t))
    return (rc, None) if rc else (0, evaluate(e, obs, t))


def program_fitness(code: list[tuple[int, int]], lens: list[int], n: int,
                    obs: list[int]) -> tuple[int, tuple[list[int], list[int], list[int]]]:
    """dsm_program_fitness: (n, (t, r, o)) of a table of admitted terms (SkillProgram.fitness_table),
    or (0, what was written before the first refused term): t's terms first, r's and o's read t."""
    vectors: tuple[list[int], list[int], list[int]] = ([], [], [])
    if not 1 <= n <= 16:
        return 0, vectors
    at = 0
    for v in range(3):
        for i in range(n):
            size = lens[v * n + i]
            rc, value = program_eval(code[at:at + size], size, obs, vectors[0] if v else [])
            if rc:
                return 0, vectors
            vectors[v].append(value)
            at += size
    return n, vectors
