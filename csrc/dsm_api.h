/* The C API of the tinydsm runtime: the one extern "C" surface, and the cffi cdef.
 *
 * This file has no preprocessor lines, so cffi reads it verbatim; dsm_api.hpp wraps it
 * with the include guard, <stdint.h> and the extern "C" block. Every function is total:
 * bad arguments give a return code, never a crash or undefined behaviour.
 *
 * Return codes are one byte, from four disjoint spaces (csrc/tinydsm/result.hpp):
 * 0 success; 1..15 tinydsm::AllocError (the values of tinydsm.memory.AllocError);
 * 16..31 tinydsm::SpecError (settings or placement refused); 32..63 tinydsm::Invariant
 * (the values of tinydsm.memory.Invariant); 64..95 tinydsm::StepError (the agent section).
 *
 * State lives in a caller-owned image (uint8_t *image of image_bytes bytes) at the offsets
 * the memory model gives; an allocator's spec (a row of the region plan) says where. The
 * runtime keeps nothing between calls. The agent and the learners read the image's words as
 * words, so their image must be 4-byte aligned (as `alignas(8)` or malloc gives); a
 * misaligned one is refused (ARGUMENT, or PLACEMENT for a learner's record).
 */

/* -- the runtime ---------------------------------------------------------------------- */

/* The ABI number the runtime was built with (TDSM_RUNTIME_ABI). O(1). */
uint32_t dsm_runtime_abi(void);

/* -- the PRNG (tinydsm/rng.py) ----------------------------------------------------------- */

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

/* -- the arena allocator (tinydsm/memory/arena.py) ------------------------------------- */

/* An arena's settings: header at image offset `meta` (16 bytes, 4-aligned); the region's
 * address `base` (alignment-aligned), `size` bytes, blocks rounded to `alignment`. */
typedef struct dsm_arena_spec {
    uint32_t meta;
    uint32_t base;
    uint32_t size;
    uint32_t alignment;
} dsm_arena_spec;

/* Write a fresh header (ArenaAllocator(size, alignment)). O(1). Returns 0 or a SpecError,
 * writing nothing. */
uint8_t dsm_arena_init(uint8_t *image, uint32_t image_bytes, const dsm_arena_spec *spec);

/* alloc(nbytes): 0 and *offset = the block's offset from base, or an AllocError / SpecError
 * with *offset untouched and the image unchanged. O(1). */
uint8_t dsm_arena_alloc(uint8_t *image, uint32_t image_bytes, const dsm_arena_spec *spec,
                        uint32_t nbytes, uint32_t *offset);

/* free(offset): always an error code (FOREIGN_OFFSET, MISALIGNED, NOT_SUPPORTED) or a
 * SpecError; never changes the image. O(1). */
uint8_t dsm_arena_free(uint8_t *image, uint32_t image_bytes, const dsm_arena_spec *spec,
                       uint32_t offset);

/* reset(): top = 0. O(1). Returns 0 or a SpecError. */
uint8_t dsm_arena_reset(uint8_t *image, uint32_t image_bytes, const dsm_arena_spec *spec);

/* check_invariants(): 0, an Invariant or a SpecError. O(1). Reads only. */
uint8_t dsm_arena_check(uint8_t *image, uint32_t image_bytes, const dsm_arena_spec *spec);

/* -- the buddy allocator (tinydsm/memory/buddy.py) ------------------------------------- */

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

/* Validate the spec against the image only: 0 or a SpecError. O(log heap_bytes). */
uint8_t dsm_buddy_validate(uint32_t image_bytes, const dsm_buddy_spec *spec);

/* Format the header: one free block of the top order. O(N). 0 or a SpecError. */
uint8_t dsm_buddy_init(uint8_t *image, uint32_t image_bytes, const dsm_buddy_spec *spec);

/* alloc(nbytes): 0 and *offset = the block's offset from the heap, or an AllocError /
 * SpecError with *offset untouched. O(log N). */
uint8_t dsm_buddy_alloc(uint8_t *image, uint32_t image_bytes, const dsm_buddy_spec *spec,
                        uint32_t nbytes, uint32_t *offset);

/* free(offset): 0, an AllocError or a SpecError. O(log N). */
uint8_t dsm_buddy_free(uint8_t *image, uint32_t image_bytes, const dsm_buddy_spec *spec,
                       uint32_t offset);

/* check_invariants(): 0, an Invariant or a SpecError. O(N). Reads only. */
uint8_t dsm_buddy_check(uint8_t *image, uint32_t image_bytes, const dsm_buddy_spec *spec);

/* == the pure units of the decision path ================================================ */
/* Direct access for the equality tests: each function is the runtime's own, with its
 * contract (csrc/tinydsm/<module>.hpp) and the model's name after dsm_. */

/* -- fixed point (tinydsm/fixed.py) ------------------------------------------------------- */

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

/* -- the sensor and actuator space, the reasoner (tinydsm/sas.py, tinydsm/reasoner.py) ---- */

/* A pose packet as the wire carries it (Q16.16 mm, mm, degrees; sequence number). */
typedef struct dsm_pose {
    int32_t x;
    int32_t y;
    int32_t psi;
    uint32_t seq;
} dsm_pose;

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
uint8_t dsm_pose_in_domain(const dsm_pose *p);

/* The motion from *start to *end into *out: 0, or 1 (and *out untouched) when a packet is
 * outside the pose domain (the model raises there). O(1). */
uint8_t dsm_observe(const dsm_pose *start, const dsm_pose *end, dsm_motion *out);

/* -- fitness (tinydsm/fitness.py) --------------------------------------------------------- */

/* e = |o - t| / r in Q16.16, clamped to 16.0; r < 0 (outside the domain) gives 16.0. */
int32_t dsm_fitness_error(int32_t t, int32_t r, int32_t o);
/* e_i for i < n into out[0..n). O(n). */
void dsm_error_vector(const int32_t *t, const int32_t *r, const int32_t *o, uint32_t n, int32_t *out);
/* f in [0, Q16_ONE] for 1 <= n <= 16 observations; n = 0 gives 0. O(n). */
int32_t dsm_fitness(const int32_t *t, const int32_t *r, const int32_t *o, uint32_t n);

/* -- motivation (tinydsm/motivation.py) --------------------------------------------------- */

/* tinydsm.config.ImParams; progress_post is the index in PROGRESS_POST. */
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

/* -- skills (tinydsm/skills.py) ----------------------------------------------------------- */

/* The integer fields of tinydsm.config.SkillSpec: kind is the index in SKILL_KINDS, learner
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
/* A of an atomic or move skill: both motors' commands into out[0..2), returns 1; a
 * sequence returns 0 and writes nothing. O(1). */
uint32_t dsm_actions(const dsm_skill_spec *spec, const int32_t *params, const int32_t *base_params,
                     dsm_motor_command *out);
/* (t, r, o) of a motion into t, r, o (room for 3 each); returns their length. O(1). */
uint32_t dsm_fitness_vectors(const dsm_skill_spec *spec, const dsm_motion *m, int32_t *t, int32_t *r,
                             int32_t *o);

/* -- the fitness language (tinydsm/model/expr.py) -------------------------------------------- */

/* One postfix instruction of an expression (tinydsm.model.expr.postfix): opcode, argument. */
typedef struct dsm_program_op {
    uint8_t op;
    int32_t arg;
} dsm_program_op;

/* The value of the expression code[0..n) for obs[0..n_obs) and targets t[0..n_t) into *out;
 * returns 0, or the reason a malformed program is refused (96..100, *out untouched). O(n). */
uint8_t dsm_program_eval(const dsm_program_op *code, uint32_t n, const int32_t *obs, uint32_t n_obs,
                         const int32_t *t, uint32_t n_t, int32_t *out);
/* A skill's (t, r, o) from its programs: code holds t's n programs, then r's, then o's;
 * lens[0..3n) their lengths. Returns n, or 0 for a malformed table. O(total length). */
uint32_t dsm_program_fitness(const dsm_program_op *code, const uint8_t *lens, uint32_t n, const int32_t *obs,
                             uint32_t n_obs, int32_t *t, int32_t *r, int32_t *o);

/* -- the learners (tinydsm/learners/) ----------------------------------------------------- */

/* tinydsm.config.SaParams and QParams. */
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
 * and holds k parameters. Every call returns 0, or: 19 (SpecError PLACEMENT) when the record
 * (the image's address plus offset) is not 4-aligned or not inside the image, 20 (SpecError SHAPE) when no record has k
 * parameters, 8 (AllocError CORRUPT) when a Q record's action is neither a move nor
 * REEVALUATE; on an error nothing is written and nothing drawn. propose reads cur[0..k) and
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

/* == end of the pure units ============================================================== */

/* == the agent (tinydsm/agent.py) ======================================================== */
/* The whole DSM of the config the runtime was built with (generated dsm_config.cpp): its
 * image, one step at a time. Agent codes (csrc/tinydsm/result.hpp, StepError) are 64..95:
 * 64 IO (a callback failed), 65 REPLAY_EXHAUSTED (the step read more packets than recorded),
 * 66 ACTIONS_FULL (it executed more actions than the replay buffer holds), 67 IMAGE_SIZE,
 * 68 IMAGE_MAGIC, 69 IMAGE_VERSION, 70 PLAN_HASH (the image was not written under this
 * config), 71 POOL_EMPTY (nothing to develop; the model raises RuntimeError), 72 CORRUPT (an
 * offset or index in the image is out of range), 73 ARGUMENT (a null pointer), 74 BOOKKEEPING
 * (MemoryStats.in_use or a learner slot's live bit disagrees with the records held). A check
 * may also return an allocator's Invariant (32..63). After a failed step the image holds the
 * step's writes so far, as the model's would after it raised. */

/* dsm_pose is the units' pose packet (above). */

typedef struct dsm_motor {
    int32_t force;
    uint32_t tau_ms;
} dsm_motor;

/* What the world gives and takes. Each callback returns 0 on success; any other value ends
 * the step with IO (or with that value when it is REPLAY_EXHAUSTED or ACTIONS_FULL). */
typedef struct dsm_io {
    void *ctx;
    uint8_t (*read_pose)(void *ctx, dsm_pose *out);      /* 0: a packet is in *out */
    uint8_t (*execute)(void *ctx, const dsm_motor *cmd);  /* cmd[0], cmd[1]: the two motors, started together */
} dsm_io;

/* An event of a step: code = the position in tinydsm.agent.EVENTS, 1-based; the skill index. */
typedef struct dsm_event {
    uint8_t code;
    uint8_t reserved;
    uint16_t skill;
} dsm_event;

/* The most events a dsm_step_info stores (a constant, not an enum: enums here have no
 * fixed underlying type in C). */
static const uint32_t DSM_MAX_EVENTS = 64;

/* What one step did (tinydsm.agent.StepResult). */
typedef struct dsm_step_info {
    uint32_t step;
    int32_t selected;
    int32_t f_new;
    uint8_t learning;
    uint8_t accepted;
    uint16_t n_events;   /* n_events counts all; only the first DSM_MAX_EVENTS are stored,
                            and events past those stored keep what the caller left there */
    uint32_t n_poses;
    uint32_t n_actions;
    uint32_t pool_count;
    dsm_event events[64];
} dsm_step_info;

/* The config's image size, and its plan hash (tinydsm.agent.plan_hash). O(1). */
uint32_t dsm_image_bytes(void);
uint32_t dsm_plan_hash(void);

/* A fresh image for `seed` (Agent(robot, seed)): every byte written. O(image). 0, or
 * IMAGE_SIZE / ARGUMENT (a null or misaligned image), writing nothing. */
uint8_t dsm_init(uint8_t *image, uint32_t image_bytes, uint64_t seed);

/* 0 when the image is this config's: size, magic, version, plan hash, every allocator's
 * invariants, each created skill's table offsets in range, the in-use bytes and learner slots
 * (MemoryMap.check_invariants); else the first failure's code.
 * O(image). Reads only. */
uint8_t dsm_check_image(const uint8_t *image, uint32_t image_bytes);

/* One step (Agent.step) with the world's callbacks; *info says what it did. O(pool * |pred|)
 * plus the actions. 0 or an agent code. */
uint8_t dsm_step(uint8_t *image, uint32_t image_bytes, const dsm_io *io, dsm_step_info *info);

/* One step on recorded packets (tinydsm.replay.ReplayIO), in one call: the replay dsm_io hands
 * back poses[0 .. n_poses) in order and writes each executed action as two dsm_motor into
 * actions[0 .. 2 * max_actions); info->n_actions of them. Fails with REPLAY_EXHAUSTED when the
 * step reads more packets than recorded, ACTIONS_FULL when it executes more than max_actions. */
uint8_t dsm_replay_step(uint8_t *image, uint32_t image_bytes, const dsm_pose *poses, uint32_t n_poses,
                        dsm_motor *actions, uint32_t max_actions, dsm_step_info *info);

/* == persistence: snapshots of the image in flash (tinydsm/persist.py) ================== */
/* A snapshot is a SnapshotHeader (dsm_layouts.hpp) and the image; the store is `sectors`
 * 4 KiB sectors of flash from `offset`, in slots of the snapshot rounded up to 256-byte
 * pages (docs/persistence.md). The flash is read through `xip` (its offset 0) and written
 * only through the callbacks, each returning 0 on success; any other value (a power cut, in
 * the simulations) stops the call at once with FLASH. Codes: 96 FLASH, 97 GEOMETRY (the
 * store is misaligned or holds fewer than two erase groups), 98 IMAGE_REFUSED
 * (dsm_check_image refuses the image: nothing is written), 99 ARGUMENT (a null pointer),
 * 100 GENERATION (the counter is spent). */

typedef struct dsm_flash {
    void *ctx;
    const uint8_t *xip;                                              /* flash offset 0, readable */
    uint32_t offset;                                                 /* the store's first byte */
    uint32_t sectors;                                                /* its 4 KiB sectors */
    uint8_t (*erase)(void *ctx, uint32_t offset);                    /* the sector at `offset` to 0xFF */
    uint8_t (*program)(void *ctx, uint32_t offset, const uint8_t *page); /* 256 bytes at `offset` */
} dsm_flash;

/* The store's RAM: the slot of the highest generation in flash (-1: none) and that
 * generation; what the boot restored (slot, -1 for a clean start) and its outcome: 0
 * restored, 1 no snapshot, 2 another plan hash, 3 no valid slot (magic, version, length or
 * CRC), 4 the image check refused the newest snapshot of this plan. */
typedef struct dsm_persist {
    int32_t newest;
    uint32_t generation;
    int32_t restored;
    uint8_t outcome;
    uint8_t reserved[3];
} dsm_persist;

/* CRC-32 (IEEE, reflected; zlib.crc32) of data[0..n) continuing from `crc` (0 to start). O(n). */
uint32_t dsm_crc32(const uint8_t *data, uint32_t n, uint32_t crc);

/* How many slots the store holds for this config's image, 0 for a GEOMETRY refusal. O(1). */
uint32_t dsm_persist_slots(const dsm_flash *flash);

/* Scan every slot; the valid snapshot of this plan with the highest generation that
 * dsm_check_image accepts is copied into image[0..image_bytes) (else the image is untouched:
 * a clean start, *st says why). O(store). 0, GEOMETRY, IMAGE_SIZE or ARGUMENT. */
uint8_t dsm_persist_boot(const dsm_flash *flash, uint8_t *image, uint32_t image_bytes, dsm_persist *st);

/* Write `image` as generation st->generation + 1 into the slot after st->newest (skipping
 * one that is not blank; erasing a slot that opens its erase group), the header's page last;
 * then st->newest and st->generation name it. O(store). 0 or a code above. */
uint8_t dsm_persist_save(const dsm_flash *flash, const uint8_t *image, uint32_t image_bytes, dsm_persist *st);
