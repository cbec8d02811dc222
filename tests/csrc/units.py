"""The model's records as the C API's structs, for the units' equality tests."""

from __future__ import annotations

from tinydsm.model.params import (
    LEARNER_KINDS,
    PROGRESS_POST,
    SKILL_KINDS,
    ImParams,
    QParams,
    SaParams,
    SkillSpec,
)

#: tinydsm::LearnerKind: none, then LEARNER_KINDS in order.
LEARNER_CODE = {"none": 0, **{k: i + 1 for i, k in enumerate(LEARNER_KINDS)}}
KIND_CODE = {k: i for i, k in enumerate(SKILL_KINDS)}
NO_SKILL = 0xFFFF


def rng_of(native, words):
    r = native.ffi.new("dsm_rng *")
    r.s = list(words)
    return r


def im_params(native, im: ImParams):
    return native.ffi.new("dsm_im_params *", dict(
        N_init=im.N_init, N_limit=im.N_limit, beta=im.beta, gamma=im.gamma, p_scale=im.p_scale,
        p_offset=im.p_offset, p_post=im.p_post, f_threshold=im.f_threshold,
        progress_post=PROGRESS_POST.index(im.progress_post), progress_min=im.progress_min))


def sa_params(native, p: SaParams):
    return native.ffi.new("dsm_sa_params *", dict(
        T_start=p.T_start, T_end=p.T_end, T_step=p.T_step, energy_scale=p.energy_scale,
        step_gain=p.step_gain, step_min=p.step_min))


def q_params(native, p: QParams):
    return native.ffi.new("dsm_q_params *", dict(
        alpha=p.alpha, eps_start=p.eps_start, eps_end=p.eps_end, eps_decay=p.eps_decay,
        step_gain=p.step_gain, step_min=p.step_min))


def skill_spec(native, s: SkillSpec, base: int = NO_SKILL):
    return native.ffi.new("dsm_skill_spec *", dict(
        kind=KIND_CODE[s.kind], learner=LEARNER_CODE[s.learner], f_threshold=s.f_threshold, tau_ms=s.tau_ms,
        min_distance=s.min_distance, psi_range=s.psi_range, min_angle=s.min_angle, xy_range=s.xy_range,
        distance=s.distance, angle=s.angle, tau_min_ms=s.tau_min_ms, tau_max_ms=s.tau_max_ms,
        repeat=s.repeat, range_mm=s.range_mm, monitor_steps=int(s.monitor_steps), base=base))


def ranges_of(native, ranges):
    return native.ffi.new("dsm_range[]", [dict(lo=lo, hi=hi) for lo, hi in ranges] or [dict(lo=0, hi=0)])


def learner_image(module, k: int, params, fields: dict, offset: int, slack: int) -> bytearray:
    """An image holding one learner record at ``offset`` with ``fields`` set (the rest zero),
    between bytes of 0xA5 (before it, and ``slack`` after it) that must stay untouched."""
    from tinydsm.model.layout import Record

    layout = module.layout(k, params)
    image = bytearray(b"\xa5" * (offset + layout.size + slack))
    rec = Record(image, offset, layout)
    rec.zero()
    for name, value in fields.items():
        for i, v in enumerate(value if isinstance(value, list) else [value]):
            rec.set(name, v, i)
    return image
