/* tinydsm_test.h: the runtime's units as C functions, for the equality tests only.
 *
 * Each function is the runtime's own unit (csrc/src/<module>.hpp, the model's name after
 * dsm_), bound to the caller's arguments so the tests can compare it with the model's, on the
 * host (cffi) and on the bare test image (unicorn). Implemented in csrc/test/; the firmware
 * neither includes this header nor links those sources. The contract is tinydsm.h's: a code
 * return checks its pointers (DSM_E_ARGUMENT), a value return requires them non-null.
 */
#ifndef TINYDSM_TEST_H
#define TINYDSM_TEST_H

#include <stddef.h>
#include <stdint.h>

#include "tinydsm.h"

#ifdef __cplusplus
extern "C" {
#endif

/* -- the PRNG (tinydsm/model/rng.py) ------------------------------------------------------- */

/* xoshiro128** state: four uint32 words. */
typedef struct dsm_rng {
    uint32_t s[4];
} dsm_rng;

/* One SplitMix64 step on *state; returns the output. O(1). */
uint64_t dsm_splitmix64(uint64_t *state);

/* Seed *rng as Rng(seed, stream). O(1). Never fails. */
void dsm_rng_seed(dsm_rng *rng, uint64_t seed, uint32_t stream);

/* *rng from two SplitMix64 outputs, the all-zero state replaced by (1, 0, 0, 0). O(1). */
void dsm_rng_from_splitmix(dsm_rng *rng, uint64_t a, uint64_t b);

/* The next output. O(1). */
uint32_t dsm_rng_next_u32(dsm_rng *rng);

/* Write the next `count` outputs to out[0..count). O(count). */
void dsm_rng_fill_u32(dsm_rng *rng, uint32_t *out, uint32_t count);

/* Uniform in [0, n) for n in [1, 2^32 - 1], by rejection; n = 0 returns 0 and draws
 * nothing. O(1) expected. */
uint32_t dsm_rng_below(dsm_rng *rng, uint32_t n);

/* Write `count` draws of below(n) to out[0..count). O(count) expected. */
void dsm_rng_fill_below(dsm_rng *rng, uint32_t n, uint32_t *out, uint32_t count);

/* Uniform Q16.16 in [0, 1). O(1). */
int32_t dsm_rng_q16_unit(dsm_rng *rng);

/* Uniform Q16.16 in [lo, hi] for lo <= hi, hi - lo <= 2^32 - 2; else lo, drawing nothing. */
int32_t dsm_rng_q16_range(dsm_rng *rng, int32_t lo, int32_t hi);

/* -- the arena allocator (tinydsm/model/memory/arena.py) ----------------------------------- */
/* The allocators' calls return DSM_OK, a refusal (DSM_E_ZERO_SIZE .. DSM_E_HEAP_CORRUPT), a
 * settings code (DSM_E_ALIGNMENT .. DSM_E_PLACEMENT), or DSM_E_ARGUMENT for a null image,
 * spec or offset pointer. */

/* An arena's settings: header at image offset `meta` (16 bytes, 4-aligned); the region's
 * address `base` (alignment-aligned), `size` bytes, blocks rounded to `alignment`. */
typedef struct dsm_arena_spec {
    uint32_t meta;
    uint32_t base;
    uint32_t size;
    uint32_t alignment;
} dsm_arena_spec;

/* Write a fresh header (ArenaAllocator(size, alignment)). O(1). DSM_OK or a settings code,
 * writing nothing. */
uint8_t dsm_arena_init(uint8_t *image, uint32_t image_bytes, const dsm_arena_spec *spec);

/* alloc(nbytes): DSM_OK and *offset = the block's offset from base, or a refusal or a
 * settings code with *offset untouched and the image unchanged. O(1). */
uint8_t dsm_arena_alloc(uint8_t *image, uint32_t image_bytes, const dsm_arena_spec *spec,
                        uint32_t nbytes, uint32_t *offset);

/* free(offset): always a code (DSM_E_FOREIGN_OFFSET, DSM_E_MISALIGNED, DSM_E_NOT_SUPPORTED) or a
 * settings code; never changes the image. O(1). */
uint8_t dsm_arena_free(uint8_t *image, uint32_t image_bytes, const dsm_arena_spec *spec,
                       uint32_t offset);

/* reset(): top = 0. O(1). DSM_OK or a settings code. */
uint8_t dsm_arena_reset(uint8_t *image, uint32_t image_bytes, const dsm_arena_spec *spec);

/* check_invariants(): DSM_OK, a DSM_E_INV_* or a settings code. O(1). Reads only. */
uint8_t dsm_arena_check(uint8_t *image, uint32_t image_bytes, const dsm_arena_spec *spec);

/* -- the buddy allocator (tinydsm/model/memory/buddy.py) ----------------------------------- */

/* A buddy heap's settings: header at image offset `meta` (4-aligned), heap at image offset
 * `heap` (alignment-aligned, also the header's `heap` field) of `heap_bytes` bytes. */
typedef struct dsm_buddy_spec {
    uint32_t meta;
    uint32_t heap;
    uint32_t heap_bytes;
    uint32_t min_block;
    uint32_t alignment;
} dsm_buddy_spec;

/* Bytes of the header for these settings (BuddyAllocator.layout_for(...).size), or 0 when
 * they are invalid. O(log heap_bytes). */
uint32_t dsm_buddy_meta_bytes(uint32_t heap_bytes, uint32_t min_block, uint32_t alignment);

/* Validate the spec against the image only: DSM_OK or a settings code. O(log heap_bytes). */
uint8_t dsm_buddy_validate(uint32_t image_bytes, const dsm_buddy_spec *spec);

/* Format the header: one free block of the top order. O(N). DSM_OK or a settings code. */
uint8_t dsm_buddy_init(uint8_t *image, uint32_t image_bytes, const dsm_buddy_spec *spec);

/* alloc(nbytes): DSM_OK and *offset = the block's offset from the heap, or a refusal or
 * a settings code with *offset untouched. O(log N). */
uint8_t dsm_buddy_alloc(uint8_t *image, uint32_t image_bytes, const dsm_buddy_spec *spec,
                        uint32_t nbytes, uint32_t *offset);

/* free(offset): DSM_OK, a refusal or a settings code. O(log N). */
uint8_t dsm_buddy_free(uint8_t *image, uint32_t image_bytes, const dsm_buddy_spec *spec,
                       uint32_t offset);

/* check_invariants(): DSM_OK, a DSM_E_INV_* or a settings code. O(N). Reads only. */
uint8_t dsm_buddy_check(uint8_t *image, uint32_t image_bytes, const dsm_buddy_spec *spec);

/* == the pure units of the decision path ================================================ */

/* -- fixed point (tinydsm/model/fixed.py) -------------------------------------------------- */

int32_t dsm_q16_sat(int64_t x);
int32_t dsm_q16_from_int(int32_t n);
int32_t dsm_q16_add(int32_t a, int32_t b);
int32_t dsm_q16_sub(int32_t a, int32_t b);
int32_t dsm_q16_abs(int32_t a);
int32_t dsm_q16_mul(int32_t a, int32_t b);
int32_t dsm_q16_div(int32_t a, int32_t b);
int32_t dsm_q16_muldiv(int32_t a, int32_t b, int32_t c);
/* Domain: den != 0, num and den != INT64_MIN; den = 0 gives 0. */
int64_t dsm_div_round_away(int64_t num, int64_t den);
/* Domain: |a * b| <= Q48_MUL_PRODUCT_MAX; outside it saturates by the product's sign. */
int64_t dsm_q48_mul(int64_t a, int64_t b);
uint64_t dsm_isqrt64(uint64_t n);
int32_t dsm_q16_sqrt(int32_t a);
int32_t dsm_q16_log2(int32_t a);
int32_t dsm_q16_exp2(int32_t x);
int32_t dsm_q16_exp(int64_t x);
int32_t dsm_q16_wrap_deg(int32_t a);
void dsm_q16_rotate_deg(int32_t x, int32_t y, int32_t angle, int32_t *ox, int32_t *oy);

/* The runtime's pinned tables and constants, for comparison with the model's literals:
 * which = 0 EXP2_TABLE_Q30, 1 CORDIC_ATAN_Q24, 2 {LOG2E_Q30, CORDIC_GAIN_Q30}, 3 {Q16_ONE,
 * Q16_HALF, Q16_MAX, Q16_MIN, DEG_180, DEG_360, Q48_MUL_PRODUCT_MAX}. Writes at most `cap`
 * entries to out and returns the table's length (0 for an unknown table). O(length). */
uint32_t dsm_fixed_table(uint8_t which, int64_t *out, uint32_t cap);

/* -- the sensor and actuator space, the reasoner (tinydsm/model/sas.py, tinydsm/model/reasoner.py) --- */

/* dsm_pose is the agent's pose packet (tinydsm.h). */

/* One execution's motion in the start frame (Q16.16 mm, mm, degrees). */
typedef struct dsm_motion {
    int32_t dx;
    int32_t dy;
    int32_t dpsi;
} dsm_motion;

/* One motor's command: Q16.16 force, activation in ms. */
typedef struct dsm_motor_command {
    int32_t force;
    uint32_t tau_ms;
} dsm_motor_command;

/* 1 when the reasoner may use *p, else 0. O(1). */
uint32_t dsm_pose_in_domain(const dsm_pose *p);

/* The motion from *start to *end into *out: DSM_OK, or DSM_E_DOMAIN (and *out untouched)
 * when a packet is outside the pose domain (the model raises ValueError there). O(1). */
uint8_t dsm_observe(const dsm_pose *start, const dsm_pose *end, dsm_motion *out);

/* One pose reading of n camera packets p[0..n) (sas.pose_median): x and y their medians, psi
 * the median of the wrapped differences to p[0].psi added back and wrapped, seq the last
 * packet's, into *out: DSM_OK, or DSM_E_DOMAIN (and *out untouched) for n not in
 * pose_samples' range (odd, 1..9; the model raises) or a packet outside the pose domain.
 * O(n^2). */
uint8_t dsm_pose_median(const dsm_pose *p, uint32_t n, dsm_pose *out);

/* -- fitness (tinydsm/model/fitness.py) ---------------------------------------------------- */

/* e = |o - t| / r in Q16.16, clamped to 16.0; r < 0 (outside the domain) gives 16.0. */
int32_t dsm_fitness_error(int32_t t, int32_t r, int32_t o);
/* e_i for i < n into out[0..n). O(n). */
void dsm_error_vector(const int32_t *t, const int32_t *r, const int32_t *o, uint32_t n, int32_t *out);
/* f in [0, Q16_ONE] for 1 <= n <= 16 observations; n = 0 gives 0. O(n). */
int32_t dsm_fitness(const int32_t *t, const int32_t *r, const int32_t *o, uint32_t n);

/* -- assessment (tinydsm/model/assessment.py) ---------------------------------------------- */

/* The mastery history after one more assessment: shifted up, passed (nonzero: 1) in bit 0,
 * the low window bits kept (window 0 keeps none, 32 and above all 32). O(1). */
uint32_t dsm_history_push(uint32_t history, uint8_t passed, uint32_t window);
/* 1 when at least `passes` bits of history are set (mastery on m of n). O(1). */
uint8_t dsm_mastered(uint32_t history, uint32_t passes);
/* 1 when a candidate whose first fitness is f_first is executed again: k > 1, f_first >= f_cur. */
uint8_t dsm_needs_reassessment(int32_t f_first, int32_t f_cur, uint32_t k);
/* The median of fs[0..k) for odd k <= 9 (fs unchanged); 0 for another k. O(k^2). */
int32_t dsm_median_fitness(const int32_t *fs, uint32_t k);
/* A move skill's count of f = 0 learning executions in a row after one more at f_new: +1 up to
 * 255 when f_new <= 0, else 0. O(1). */
uint32_t dsm_fails_next(uint32_t fails, int32_t f_new);
/* 1 when that count re-assesses the base skill: after > 0 and fails >= after. O(1). */
uint8_t dsm_needs_base_recheck(uint32_t fails, uint32_t after);

/* -- motivation (tinydsm/model/motivation.py) ---------------------------------------------- */

/* tinydsm.model.params.ImParams; progress_post is the index in PROGRESS_POST. */
typedef struct dsm_im_params {
    int32_t N_init;
    int32_t N_limit;
    int32_t beta;
    int32_t gamma;
    int32_t p_scale;
    int32_t p_offset;
    int32_t p_post;
    int32_t f_threshold;
    uint8_t progress_post;
    int32_t progress_min;
} dsm_im_params;

int32_t dsm_novelty_next(int32_t n, uint8_t executed, const dsm_im_params *im);
int32_t dsm_progress(int32_t f, int32_t f_threshold, const dsm_im_params *im);
int32_t dsm_difficulty(const int32_t *pred_fitness, uint32_t n);
int64_t dsm_motivation(int32_t n, int32_t p, int32_t d);
/* The selected skill index of candidates[0..count) by m[0..count), drawing from *rng only on
 * a tie; count = 0 returns 0xFFFF. O(count). */
uint32_t dsm_select(const uint16_t *candidates, const int64_t *m, uint32_t count, dsm_rng *rng);

/* -- skills (tinydsm/model/skills.py) ------------------------------------------------------ */

/* The integer fields of tinydsm.model.params.SkillSpec: kind is the index in SKILL_KINDS, learner
 * 0 none, 1 sa, 2 q, 3 random; base is the base skill's index or 0xFFFF. */
typedef struct dsm_skill_spec {
    uint8_t kind;
    int32_t f_threshold;
    uint8_t learner;
    uint32_t tau_ms;
    int32_t min_distance;
    int32_t psi_range;
    int32_t min_angle;
    int32_t xy_range;
    int32_t distance;
    int32_t angle;
    uint32_t tau_min_ms;
    uint32_t tau_max_ms;
    uint8_t repeat;
    int32_t range_mm;
    uint8_t monitor_steps;
    uint16_t base;
} dsm_skill_spec;

/* An inclusive range of one learned parameter. */
typedef struct dsm_range {
    int32_t lo;
    int32_t hi;
} dsm_range;

/* Each learned parameter's range into out[0..k) (room for 2); returns k. O(1). */
uint32_t dsm_param_ranges(const dsm_skill_spec *spec, dsm_range *out);
/* A of an atomic or move skill: both motors' commands into out[0..2) and DSM_OK; a
 * sequence (whose A the agent composes; the model raises ValueError) gives DSM_E_DOMAIN and
 * writes nothing. params holds the skill's parameters, base_params the base skill's (2, for a
 * move). O(1). */
uint8_t dsm_actions(const dsm_skill_spec *spec, const int32_t *params, const int32_t *base_params,
                     dsm_motor_command *out);
/* (t, r, o) of a motion into t, r, o (room for 3 each); returns their length. O(1). */
uint32_t dsm_fitness_vectors(const dsm_skill_spec *spec, const dsm_motion *m, int32_t *t, int32_t *r,
                             int32_t *o);

/* -- the fitness language (tinydsm/model/expr.py) ------------------------------------------ */

/* One postfix instruction of an expression (tinydsm.model.expr.postfix): opcode, argument. */
typedef struct dsm_program_op {
    uint8_t op;
    int32_t arg;
} dsm_program_op;

/* The value of the expression code[0..n) for obs[0..n_obs) and targets t[0..n_t) into *out;
 * returns DSM_OK, DSM_E_ARGUMENT for a null pointer, or the reason a malformed program is
 * refused (DSM_E_PROG_*, *out untouched). O(n). */
uint8_t dsm_program_eval(const dsm_program_op *code, uint32_t n, const int32_t *obs, uint32_t n_obs,
                         const int32_t *t, uint32_t n_t, int32_t *out);
/* A skill's (t, r, o) from its programs: code holds t's n programs, then r's, then o's;
 * lens[0..3n) their lengths. Returns n, or 0 for a malformed table. O(total length). */
uint32_t dsm_program_fitness(const dsm_program_op *code, const uint8_t *lens, uint32_t n, const int32_t *obs,
                             uint32_t n_obs, int32_t *t, int32_t *r, int32_t *o);

/* -- the learners (tinydsm/model/learners/) ------------------------------------------------ */

/* tinydsm.model.params.SaParams and QParams. */
typedef struct dsm_sa_params {
    int32_t T_start;
    int32_t T_end;
    int32_t T_step;
    int32_t energy_scale;
    int32_t step_gain;
    int32_t step_min;
} dsm_sa_params;

typedef struct dsm_q_params {
    int32_t alpha;
    int32_t eps_start;
    int32_t eps_end;
    int32_t eps_decay;
    int32_t step_gain;
    int32_t step_min;
} dsm_q_params;

/* The learner's record (SaState{k}, QState{k}, RandomState{k}) lies at image offset `offset`
 * and holds k parameters. Every call returns DSM_OK, or: DSM_E_ARGUMENT for a null pointer,
 * DSM_E_PLACEMENT when the record (the image's address plus offset) is not 4-aligned or not
 * inside the image, DSM_E_SHAPE when no record has k parameters, DSM_E_HEAP_CORRUPT when a
 * Q record's action is neither a move nor REEVALUATE; on an error nothing is written and
 * nothing drawn. propose reads cur[0..k) and
 * ranges[0..k) and writes cand[0..k); update writes *accepted (0 or 1). */

/* Bytes of the learner's record for k parameters (learner 1 sa, 2 q, 3 random), or 0. O(1). */
uint32_t dsm_learner_record_bytes(uint8_t learner, uint32_t k);
/* 3^k - 1. */
uint32_t dsm_q_n_actions(uint32_t k);
/* half_width of proposal.py. O(1). */
int32_t dsm_half_width(int32_t lo, int32_t hi, int32_t f_cur, int32_t gain, int32_t step_min);

uint8_t dsm_sa_init(uint8_t *image, uint32_t image_bytes, uint32_t offset, uint32_t k, const dsm_sa_params *params);
uint8_t dsm_sa_propose(uint8_t *image, uint32_t image_bytes, uint32_t offset, uint32_t k, const int32_t *cur,
                       int32_t f_cur, const dsm_range *ranges, dsm_rng *rng, const dsm_sa_params *params,
                       int32_t *cand);
uint8_t dsm_sa_update(uint8_t *image, uint32_t image_bytes, uint32_t offset, uint32_t k, int32_t f_new,
                      int32_t f_cur, dsm_rng *rng, const dsm_sa_params *params, uint8_t *accepted);

uint8_t dsm_q_init(uint8_t *image, uint32_t image_bytes, uint32_t offset, uint32_t k, const dsm_q_params *params);
uint8_t dsm_q_propose(uint8_t *image, uint32_t image_bytes, uint32_t offset, uint32_t k, const int32_t *cur,
                      int32_t f_cur, const dsm_range *ranges, dsm_rng *rng, const dsm_q_params *params,
                      int32_t *cand);
uint8_t dsm_q_update(uint8_t *image, uint32_t image_bytes, uint32_t offset, uint32_t k, int32_t f_new,
                     int32_t f_cur, dsm_rng *rng, const dsm_q_params *params, uint8_t *accepted);

uint8_t dsm_random_init(uint8_t *image, uint32_t image_bytes, uint32_t offset, uint32_t k);
uint8_t dsm_random_propose(uint8_t *image, uint32_t image_bytes, uint32_t offset, uint32_t k, const int32_t *cur,
                           int32_t f_cur, const dsm_range *ranges, dsm_rng *rng, int32_t *cand);
uint8_t dsm_random_update(uint8_t *image, uint32_t image_bytes, uint32_t offset, uint32_t k, int32_t f_new,
                          int32_t f_cur, dsm_rng *rng, uint8_t *accepted);

/* -- the flash store (tinydsm/model/persist.py) ------------------------------------------- */

/* The slots of a store of `sectors` 4 KiB sectors at flash `offset` for images of `image_bytes`
 * (persist.geometry) into out[0..7): offset, image_bytes, record_bytes, slot_bytes,
 * group_bytes, per_group, groups: DSM_OK, or DSM_E_GEOMETRY (out untouched) where the store
 * holds fewer than two erase groups (the model raises) or where the runtime refuses what no
 * config gives: an offset off a sector, more than 0xFFFFF sectors, an image over 16 MiB. O(1). */
uint8_t dsm_persist_geometry(uint32_t offset, uint32_t sectors, uint32_t image_bytes, uint32_t *out);

#ifdef __cplusplus
}
#endif

#endif /* TINYDSM_TEST_H */
