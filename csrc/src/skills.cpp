#include "skills.hpp"

#include "fixed.hpp"

namespace tinydsm {

namespace {

inline int32_t max32(int32_t a, int32_t b) { return a > b ? a : b; }

// ms as the int32 of a learned parameter (<= 8000 in the domain; saturated beyond).
inline int32_t ms_param(uint32_t ms) { return ms > 0x7FFFFFFFu ? Q16_MAX : static_cast<int32_t>(ms); }

}  // namespace

uint32_t n_params(const SkillSpec& spec) {
    switch (spec.kind) {
        case SkillKind::atomic_linear:
        case SkillKind::atomic_angular:
            return 2;
        case SkillKind::move_linear:
        case SkillKind::move_angular:
            return 1;
        default:
            return 0;
    }
}

uint32_t param_ranges(const SkillSpec& spec, Range* out) {
    if (spec.ranges != nullptr) {  // the generated table (program.py's params)
        if (spec.n_ranges > MAX_PARAMS) {
            return 0;
        }
        for (uint32_t j = 0; j < spec.n_ranges; ++j) {
            out[j] = spec.ranges[j];
        }
        return spec.n_ranges;
    }
    const uint32_t k = n_params(spec);
    if (k == 2) {
        out[0] = out[1] = Range{-FORCE_MAX, FORCE_MAX};
    } else if (k == 1) {
        out[0] = Range{ms_param(spec.tau_min_ms), ms_param(spec.tau_max_ms)};
    }
    return k;
}

uint32_t actions(const SkillSpec& spec, const int32_t* params, const int32_t* base_params, Action* out) {
    const uint32_t k = n_params(spec);
    if (k == 2) {
        out->cmd[0] = Command{params[0], spec.tau_ms};
        out->cmd[1] = Command{params[1], spec.tau_ms};
        return 1;
    }
    if (k == 1) {
        const uint32_t tau = command_ms(params[0]);
        out->cmd[0] = Command{base_params[0], tau};
        out->cmd[1] = Command{base_params[1], tau};
        return 1;
    }
    return 0;
}

uint32_t fitness_vectors(const SkillSpec& spec, const Motion& m, int32_t* t, int32_t* r, int32_t* o) {
    switch (spec.kind) {
        case SkillKind::atomic_linear: {
            const int32_t t0 = max32(m.dx, spec.min_distance);
            t[0] = t0, t[1] = 0, t[2] = 0;
            r[0] = t0, r[1] = t0 >> 2, r[2] = spec.psi_range;  // arithmetic shift, as the model's (compiler.hpp)
            o[0] = m.dx, o[1] = m.dy, o[2] = m.dpsi;
            return 3;
        }
        case SkillKind::atomic_angular: {
            const int32_t t2 = max32(m.dpsi, spec.min_angle);
            t[0] = 0, t[1] = 0, t[2] = t2;
            r[0] = spec.xy_range, r[1] = spec.xy_range, r[2] = t2;
            o[0] = m.dx, o[1] = m.dy, o[2] = m.dpsi;
            return 3;
        }
        case SkillKind::move_linear:
            t[0] = spec.distance, r[0] = spec.distance >> 1, o[0] = m.dx;
            return 1;
        case SkillKind::move_angular:
            t[0] = spec.angle, r[0] = spec.angle >> 1, o[0] = m.dpsi;
            return 1;
        default:  // sequence; |dx|, |dy| < 2^31 in the domain: q16_abs is exact there
            t[0] = 0, t[1] = 0;
            r[0] = spec.range_mm, r[1] = spec.range_mm;
            o[0] = q16_abs(m.dx), o[1] = q16_abs(m.dy);
            return 2;
    }
}

}  // namespace tinydsm
