// The pure units of tinydsm_test.h: thin wrappers around the PRNG, fixed, sas/reasoner,
// fitness, motivation, skills, the learners and the flash store's geometry, for the equality tests (host and bare test
// image only).
#include "tinydsm_test.h"

#include "assessment.hpp"
#include "fitness.hpp"
#include "fixed.hpp"
#include "image.hpp"
#include "learners/annealing.hpp"
#include "learners/learners.hpp"
#include "learners/proposal.hpp"
#include "learners/qlearning.hpp"
#include "learners/random.hpp"
#include "motivation.hpp"
#include "params.hpp"
#include "persist.hpp"
#include "reasoner.hpp"
#include "result.hpp"
#include "rng.hpp"
#include "sas.hpp"
#include "skills.hpp"

namespace td = tinydsm;

namespace {

td::Rng rng_from(const dsm_rng* r) { return td::Rng{{r->s[0], r->s[1], r->s[2], r->s[3]}}; }

void rng_to(const td::Rng& g, dsm_rng* r) {
    for (uint32_t i = 0; i < 4; ++i) {
        r->s[i] = g.s[i];
    }
}

td::Pose pose(const dsm_pose* p) { return td::Pose{p->x, p->y, p->psi, p->seq}; }

td::ImParams im_params(const dsm_im_params* p) {
    return td::ImParams{p->N_init, p->N_limit,     p->beta,          p->gamma,       p->p_scale,
                        p->p_offset, p->p_post, p->f_threshold, p->progress_post, p->progress_min};
}

td::SkillSpec skill_spec(const dsm_skill_spec* s) {
    return td::SkillSpec{static_cast<td::SkillKind>(s->kind),
                         s->f_threshold,
                         static_cast<td::LearnerKind>(s->learner),
                         s->tau_ms,
                         s->min_distance,
                         s->psi_range,
                         s->min_angle,
                         s->xy_range,
                         s->distance,
                         s->angle,
                         s->tau_min_ms,
                         s->tau_max_ms,
                         s->repeat,
                         s->range_mm,
                         s->monitor_steps,
                         s->base};
}

td::SaParams sa_params(const dsm_sa_params* p) {
    return td::SaParams{p->T_start, p->T_end, p->T_step, p->energy_scale, p->step_gain, p->step_min};
}

td::QParams q_params(const dsm_q_params* p) {
    return td::QParams{p->alpha, p->eps_start, p->eps_end, p->eps_decay, p->step_gain, p->step_min};
}

void ranges_of(const dsm_range* in, uint32_t k, td::Range* out) {
    for (uint32_t j = 0; j < k; ++j) {
        out[j] = td::Range{in[j].lo, in[j].hi};
    }
}

template <typename E>
uint8_t code(E e) {
    return static_cast<uint8_t>(e);
}

// A pointer the call needs is null: DSM_E_ARGUMENT (tinydsm.h, the contract).
template <typename... P>
bool null(P... p) {
    return ((p == nullptr) || ...);
}

// 0 when a record of `bytes` bytes (0: no record for this k) fits at `offset`, else the code.
uint8_t check_record(const uint8_t* image, uint32_t image_bytes, uint32_t offset, uint32_t bytes) {
    if (image == nullptr) {
        return DSM_E_ARGUMENT;
    }
    if (bytes == 0) {
        return code(td::SpecError::SHAPE);
    }
    // the learners read the record's words as words: its address must be 4-byte aligned
    if (!td::base_aligned(image) || offset % 4u != 0 || !td::image_holds(image_bytes, offset, bytes)) {
        return code(td::SpecError::PLACEMENT);
    }
    return 0;
}

// One learner call on a bound record: check, run with a copy of the rng, write it back.
template <typename Call>
uint8_t on_record(const uint8_t* image, uint32_t image_bytes, uint32_t offset, uint32_t bytes, dsm_rng* rng,
                  Call call) {
    const uint8_t e = check_record(image, image_bytes, offset, bytes);
    if (e != 0) {
        return e;
    }
    td::Rng g = rng_from(rng);
    call(g);
    rng_to(g, rng);
    return 0;
}

}  // namespace

extern "C" {

// -- the PRNG -------------------------------------------------------------------------------

uint64_t dsm_splitmix64(uint64_t* state) { return td::splitmix64(*state); }

void dsm_rng_seed(dsm_rng* rng, uint64_t seed, uint32_t stream) { rng_to(td::Rng::seeded(seed, stream), rng); }

void dsm_rng_from_splitmix(dsm_rng* rng, uint64_t a, uint64_t b) { rng_to(td::Rng::from_splitmix(a, b), rng); }

uint32_t dsm_rng_next_u32(dsm_rng* rng) {
    td::Rng g = rng_from(rng);
    const uint32_t v = g.next_u32();
    rng_to(g, rng);
    return v;
}

void dsm_rng_fill_u32(dsm_rng* rng, uint32_t* out, uint32_t count) {
    td::Rng g = rng_from(rng);
    for (uint32_t i = 0; i < count; ++i) {
        out[i] = g.next_u32();
    }
    rng_to(g, rng);
}

uint32_t dsm_rng_below(dsm_rng* rng, uint32_t n) {
    td::Rng g = rng_from(rng);
    const uint32_t v = g.below(n);
    rng_to(g, rng);
    return v;
}

void dsm_rng_fill_below(dsm_rng* rng, uint32_t n, uint32_t* out, uint32_t count) {
    td::Rng g = rng_from(rng);
    for (uint32_t i = 0; i < count; ++i) {
        out[i] = g.below(n);
    }
    rng_to(g, rng);
}

int32_t dsm_rng_q16_unit(dsm_rng* rng) {
    td::Rng g = rng_from(rng);
    const int32_t v = g.q16_unit();
    rng_to(g, rng);
    return v;
}

int32_t dsm_rng_q16_range(dsm_rng* rng, int32_t lo, int32_t hi) {
    td::Rng g = rng_from(rng);
    const int32_t v = g.q16_range(lo, hi);
    rng_to(g, rng);
    return v;
}

// -- fixed point ----------------------------------------------------------------------------

int32_t dsm_q16_sat(int64_t x) { return td::q16_sat(x); }
int32_t dsm_q16_from_int(int32_t n) { return td::q16_from_int(n); }
int32_t dsm_q16_add(int32_t a, int32_t b) { return td::q16_add(a, b); }
int32_t dsm_q16_sub(int32_t a, int32_t b) { return td::q16_sub(a, b); }
int32_t dsm_q16_abs(int32_t a) { return td::q16_abs(a); }
int32_t dsm_q16_mul(int32_t a, int32_t b) { return td::q16_mul(a, b); }
int32_t dsm_q16_div(int32_t a, int32_t b) { return td::q16_div(a, b); }
int32_t dsm_q16_muldiv(int32_t a, int32_t b, int32_t c) { return td::q16_muldiv(a, b, c); }
int64_t dsm_div_round_away(int64_t num, int64_t den) { return td::div_round_away(num, den); }
int64_t dsm_q48_mul(int64_t a, int64_t b) { return td::q48_mul(a, b); }
uint64_t dsm_isqrt64(uint64_t n) { return td::isqrt64(n); }
int32_t dsm_q16_sqrt(int32_t a) { return td::q16_sqrt(a); }
int32_t dsm_q16_log2(int32_t a) { return td::q16_log2(a); }
int32_t dsm_q16_exp2(int32_t x) { return td::q16_exp2(x); }
int32_t dsm_q16_exp(int64_t x) { return td::q16_exp(x); }
int32_t dsm_q16_wrap_deg(int32_t a) { return td::q16_wrap_deg(a); }

void dsm_q16_rotate_deg(int32_t x, int32_t y, int32_t angle, int32_t* ox, int32_t* oy) {
    td::q16_rotate_deg(x, y, angle, ox, oy);
}

uint32_t dsm_fixed_table(uint8_t which, int64_t* out, uint32_t cap) {
    const int64_t constants[] = {td::LOG2E_Q30, td::CORDIC_GAIN_Q30};
    const int64_t q16[] = {td::Q16_ONE, td::Q16_HALF, td::Q16_MAX, td::Q16_MIN,
                           td::DEG_180, td::DEG_360,  td::Q48_MUL_PRODUCT_MAX};
    uint32_t n = 0;
    for (uint32_t i = 0;; ++i) {
        int64_t v;
        if (which == 0 && i < td::EXP2_TABLE_LEN) {
            v = td::EXP2_TABLE_Q30[i];
        } else if (which == 1 && i < td::CORDIC_N) {
            v = td::CORDIC_ATAN_Q24[i];
        } else if (which == 2 && i < 2) {
            v = constants[i];
        } else if (which == 3 && i < 7) {
            v = q16[i];
        } else {
            break;
        }
        if (i < cap) {
            out[i] = v;
        }
        ++n;
    }
    return n;
}

// -- the pose and the reasoner --------------------------------------------------------------

uint32_t dsm_pose_in_domain(const dsm_pose* p) { return td::pose_in_domain(pose(p)) ? 1u : 0u; }

uint8_t dsm_observe(const dsm_pose* start, const dsm_pose* end, dsm_motion* out) {
    if (null(start, end, out)) {
        return DSM_E_ARGUMENT;
    }
    const td::Pose s = pose(start), e = pose(end);
    if (!td::pose_in_domain(s) || !td::pose_in_domain(e)) {
        return code(td::SpecError::DOMAIN);
    }
    const td::Motion m = td::observe(s, e);
    *out = dsm_motion{m.dx, m.dy, m.dpsi};
    return 0;
}

uint8_t dsm_pose_median(const dsm_pose* p, uint32_t n, dsm_pose* out) {
    if (null(p, out)) {
        return DSM_E_ARGUMENT;
    }
    if (!td::pose_samples_valid(n)) {
        return code(td::SpecError::DOMAIN);
    }
    td::Pose ps[td::POSE_SAMPLES_MAX];
    for (uint32_t i = 0; i < n; ++i) {
        ps[i] = pose(p + i);
        if (!td::pose_in_domain(ps[i])) {
            return code(td::SpecError::DOMAIN);
        }
    }
    const td::Pose m = td::pose_median(ps, n);
    *out = dsm_pose{m.x, m.y, m.psi, m.seq};
    return DSM_OK;
}

// -- fitness --------------------------------------------------------------------------------

int32_t dsm_fitness_error(int32_t t, int32_t r, int32_t o) { return td::error(t, r, o); }

void dsm_error_vector(const int32_t* t, const int32_t* r, const int32_t* o, uint32_t n, int32_t* out) {
    td::error_vector(t, r, o, n, out);
}

int32_t dsm_fitness(const int32_t* t, const int32_t* r, const int32_t* o, uint32_t n) {
    return td::fitness(t, r, o, n);
}

// -- assessment -----------------------------------------------------------------------------

uint32_t dsm_history_push(uint32_t history, uint8_t passed, uint32_t window) {
    return td::history_push(history, passed != 0u, window);
}

uint8_t dsm_mastered(uint32_t history, uint32_t passes) { return td::mastered(history, passes) ? 1u : 0u; }

uint8_t dsm_needs_reassessment(int32_t f_first, int32_t f_cur, uint32_t k) {
    return td::needs_reassessment(f_first, f_cur, k) ? 1u : 0u;
}

uint32_t dsm_fails_next(uint32_t fails, int32_t f_new) { return td::fails_next(fails, f_new); }

uint8_t dsm_needs_base_recheck(uint32_t fails, uint32_t after) { return td::needs_base_recheck(fails, after) ? 1u : 0u; }

int32_t dsm_median_fitness(const int32_t* fs, uint32_t k) {
    if (k % 2u != 1u || k > td::CANDIDATE_EXECUTIONS_MAX) {
        return 0;
    }
    int32_t v[td::CANDIDATE_EXECUTIONS_MAX];
    for (uint32_t j = 0; j < k; ++j) {
        v[j] = fs[j];
    }
    return td::median_fitness(v, k);
}

// -- motivation -----------------------------------------------------------------------------

int32_t dsm_novelty_next(int32_t n, uint8_t executed, const dsm_im_params* im) {
    return td::novelty_next(n, executed != 0, im_params(im));
}

int32_t dsm_progress(int32_t f, int32_t f_threshold, const dsm_im_params* im) {
    return td::progress(f, f_threshold, im_params(im));
}

int32_t dsm_difficulty(const int32_t* pred_fitness, uint32_t n) { return td::difficulty(pred_fitness, n); }

int64_t dsm_motivation(int32_t n, int32_t p, int32_t d) { return td::motivation(n, p, d); }

uint32_t dsm_select(const uint16_t* candidates, const int64_t* m, uint32_t count, dsm_rng* rng) {
    td::Rng g = rng_from(rng);
    const uint32_t o = td::select(candidates, m, count, g);
    rng_to(g, rng);
    return o;
}

// -- skills ---------------------------------------------------------------------------------

uint32_t dsm_param_ranges(const dsm_skill_spec* spec, dsm_range* out) {
    td::Range r[td::MAX_PARAMS];
    const uint32_t k = td::param_ranges(skill_spec(spec), r);
    for (uint32_t j = 0; j < k; ++j) {
        out[j] = dsm_range{r[j].lo, r[j].hi};
    }
    return k;
}

uint8_t dsm_actions(const dsm_skill_spec* spec, const int32_t* params, const int32_t* base_params,
                    dsm_motor_command* out) {
    if (null(spec, params, base_params, out)) {
        return DSM_E_ARGUMENT;
    }
    td::Action a;
    if (td::actions(skill_spec(spec), params, base_params, &a) == 0) {
        return code(td::SpecError::DOMAIN);
    }
    for (uint32_t i = 0; i < 2; ++i) {
        out[i] = dsm_motor_command{a.cmd[i].value, a.cmd[i].tau_ms};
    }
    return DSM_OK;
}

uint32_t dsm_fitness_vectors(const dsm_skill_spec* spec, const dsm_motion* m, int32_t* t, int32_t* r, int32_t* o) {
    return td::fitness_vectors(skill_spec(spec), td::Motion{m->dx, m->dy, m->dpsi}, t, r, o);
}

// -- the learners ---------------------------------------------------------------------------

uint32_t dsm_learner_record_bytes(uint8_t learner, uint32_t k) {
    // the agent's own dispatch: none and a value beyond the enum have no module, and no record
    const td::Learner* mod = td::learner_module(static_cast<td::LearnerKind>(learner));
    return mod == nullptr ? 0u : mod->record_bytes(k);
}

uint32_t dsm_q_n_actions(uint32_t k) { return td::qlearning::n_actions(k); }

int32_t dsm_half_width(int32_t lo, int32_t hi, int32_t f_cur, int32_t gain, int32_t step_min) {
    return td::proposal::half_width(lo, hi, f_cur, gain, step_min);
}

uint8_t dsm_sa_init(uint8_t* image, uint32_t image_bytes, uint32_t offset, uint32_t k, const dsm_sa_params* params) {
    if (null(params)) {
        return DSM_E_ARGUMENT;
    }
    const uint8_t e = check_record(image, image_bytes, offset, td::annealing::record_bytes(k));
    if (e == 0) {
        td::annealing::init(image + offset, k, sa_params(params));
    }
    return e;
}

uint8_t dsm_sa_propose(uint8_t* image, uint32_t image_bytes, uint32_t offset, uint32_t k, const int32_t* cur,
                       int32_t f_cur, const dsm_range* ranges, dsm_rng* rng, const dsm_sa_params* params,
                       int32_t* cand) {
    if (null(cur, ranges, rng, params, cand)) {
        return DSM_E_ARGUMENT;
    }
    return on_record(image, image_bytes, offset, td::annealing::record_bytes(k), rng, [&](td::Rng& g) {
        td::Range r[td::MAX_PARAMS];
        ranges_of(ranges, k, r);
        td::annealing::propose(image + offset, k, cur, f_cur, r, g, sa_params(params), cand);
    });
}

uint8_t dsm_sa_update(uint8_t* image, uint32_t image_bytes, uint32_t offset, uint32_t k, int32_t f_new,
                      int32_t f_cur, dsm_rng* rng, const dsm_sa_params* params, uint8_t* accepted) {
    if (null(rng, params, accepted)) {
        return DSM_E_ARGUMENT;
    }
    return on_record(image, image_bytes, offset, td::annealing::record_bytes(k), rng, [&](td::Rng& g) {
        *accepted = td::annealing::update(image + offset, k, f_new, f_cur, g, sa_params(params)) ? 1 : 0;
    });
}

uint8_t dsm_q_init(uint8_t* image, uint32_t image_bytes, uint32_t offset, uint32_t k, const dsm_q_params* params) {
    if (null(params)) {
        return DSM_E_ARGUMENT;
    }
    const uint8_t e = check_record(image, image_bytes, offset, td::qlearning::record_bytes(k));
    if (e == 0) {
        td::qlearning::init(image + offset, k, q_params(params));
    }
    return e;
}

uint8_t dsm_q_propose(uint8_t* image, uint32_t image_bytes, uint32_t offset, uint32_t k, const int32_t* cur,
                      int32_t f_cur, const dsm_range* ranges, dsm_rng* rng, const dsm_q_params* params,
                      int32_t* cand) {
    if (null(cur, ranges, rng, params, cand)) {
        return DSM_E_ARGUMENT;
    }
    return on_record(image, image_bytes, offset, td::qlearning::record_bytes(k), rng, [&](td::Rng& g) {
        td::Range r[td::MAX_PARAMS];
        ranges_of(ranges, k, r);
        td::qlearning::propose(image + offset, k, cur, f_cur, r, g, q_params(params), cand);
    });
}

uint8_t dsm_q_update(uint8_t* image, uint32_t image_bytes, uint32_t offset, uint32_t k, int32_t f_new,
                     int32_t f_cur, dsm_rng* rng, const dsm_q_params* params, uint8_t* accepted) {
    if (null(rng, params, accepted)) {
        return DSM_E_ARGUMENT;
    }
    const uint8_t e = check_record(image, image_bytes, offset, td::qlearning::record_bytes(k));
    if (e != 0) {
        return e;
    }
    if (!td::qlearning::action_valid(image + offset, k)) {
        return code(td::AllocError::CORRUPT);
    }
    return on_record(image, image_bytes, offset, td::qlearning::record_bytes(k), rng, [&](td::Rng& g) {
        *accepted = td::qlearning::update(image + offset, k, f_new, f_cur, g, q_params(params)) ? 1 : 0;
    });
}

uint8_t dsm_random_init(uint8_t* image, uint32_t image_bytes, uint32_t offset, uint32_t k) {
    const uint8_t e = check_record(image, image_bytes, offset, td::random::record_bytes(k));
    if (e == 0) {
        td::random::init(image + offset, k, td::random::RandomParams{});
    }
    return e;
}

uint8_t dsm_random_propose(uint8_t* image, uint32_t image_bytes, uint32_t offset, uint32_t k, const int32_t* cur,
                           int32_t f_cur, const dsm_range* ranges, dsm_rng* rng, int32_t* cand) {
    if (null(cur, ranges, rng, cand)) {
        return DSM_E_ARGUMENT;
    }
    return on_record(image, image_bytes, offset, td::random::record_bytes(k), rng, [&](td::Rng& g) {
        td::Range r[td::MAX_PARAMS];
        ranges_of(ranges, k, r);
        td::random::propose(image + offset, k, cur, f_cur, r, g, td::random::RandomParams{}, cand);
    });
}

uint8_t dsm_random_update(uint8_t* image, uint32_t image_bytes, uint32_t offset, uint32_t k, int32_t f_new,
                          int32_t f_cur, dsm_rng* rng, uint8_t* accepted) {
    if (null(rng, accepted)) {
        return DSM_E_ARGUMENT;
    }
    return on_record(image, image_bytes, offset, td::random::record_bytes(k), rng, [&](td::Rng& g) {
        *accepted = td::random::update(image + offset, k, f_new, f_cur, g, td::random::RandomParams{}) ? 1 : 0;
    });
}

// -- the flash store ------------------------------------------------------------------------

uint8_t dsm_persist_geometry(uint32_t offset, uint32_t sectors, uint32_t image_bytes, uint32_t* out) {
    td::persist::Geometry g{};
    if (null(out)) {
        return DSM_E_ARGUMENT;
    }
    if (!td::persist::geometry(offset, sectors, image_bytes, g)) {
        return DSM_E_GEOMETRY;
    }
    const uint32_t fields[7] = {g.offset, g.image_bytes, g.record_bytes, g.slot_bytes, g.group_bytes, g.per_group,
                                g.groups};
    for (uint32_t i = 0; i < 7; ++i) {
        out[i] = fields[i];
    }
    return DSM_OK;
}

}  // extern "C"
