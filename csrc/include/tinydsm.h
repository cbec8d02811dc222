/* tinydsm.h: the C API of the tinydsm runtime on the robot, the agent and its snapshot store.
 *
 * The firmware includes this header and links csrc/src and csrc/api; the equality tests' units
 * (the PRNG, the allocators, fixed point, the learners ...) are in tinydsm_test.h, built for the
 * host and the bare test image only. The header is plain C11 and C++17; the preprocessor lines
 * are the guard, the includes and the extern "C" braces only, so Python hands cffi and pycparser
 * the rest as it is (tinydsm/toolchain/c_api.py, declarations).
 *
 * State lives in a caller-owned image (uint8_t *image of image_bytes bytes) at the offsets
 * the memory model gives. The runtime keeps nothing between calls. The agent reads the
 * image's words as words, so the image must be 4-byte aligned (as `alignas(8)` or malloc
 * gives); a misaligned one is refused with DSM_E_ARGUMENT.
 *
 * The contract, one convention for both headers:
 *  - A function that returns a code (uint8_t) returns DSM_OK or one DSM_E_* below, never
 *    crashes: a null pointer it needs is DSM_E_ARGUMENT, and on an error it writes nothing
 *    through its output pointers unless its comment says otherwise.
 *  - A function that returns a value (a number, a count, a draw) has no code to report with:
 *    its pointers must be non-null and point at the elements its comment names. Its scalar
 *    arguments are total (every value is defined, as its comment says).
 */
#ifndef TINYDSM_H
#define TINYDSM_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* -- the codes: one space, each value one condition --------------------------------------- */

/* Every code a function of tinydsm.h or tinydsm_test.h returns. The values are the
 * runtime's enums (csrc/src/result.hpp, persist.hpp; checked by csrc/api/codes.cpp) and the
 * model's (tinydsm.model.memory.AllocError and Invariant; checked by tests/csrc/test_codes.py).
 * Ranges: 1..15 an allocator's refusal, 16..31 settings, placement or an argument outside the
 * model's domain, 32..63 a broken invariant, 64..95 the agent, 96..127 the snapshot store,
 * 128..159 a malformed fitness-language program (csrc/src/program.hpp).
 * A code is an enum constant (an int in C); the functions return it as uint8_t. */
enum dsm_code {
    DSM_OK = 0,
    /* an allocator refused alloc or free (tinydsm.model.memory.AllocError); nothing changed */
    DSM_E_ZERO_SIZE = 1,        /* a request of zero bytes */
    DSM_E_TOO_LARGE = 2,        /* the request exceeds the whole heap */
    DSM_E_OUT_OF_MEMORY = 3,    /* no free block is large enough */
    DSM_E_DOUBLE_FREE = 4,      /* the offset is not live: it was freed already */
    DSM_E_FOREIGN_OFFSET = 5,   /* the offset is not the start of a block of this allocator */
    DSM_E_MISALIGNED = 6,       /* the offset is not a multiple of the block alignment */
    DSM_E_NOT_SUPPORTED = 7,    /* arenas do not free single blocks (they only reset) */
    DSM_E_HEAP_CORRUPT = 8,     /* an index the allocator read is out of range (C++ only) */
    /* settings, placement or arguments refused (the model raises BudgetError or ValueError) */
    DSM_E_ALIGNMENT = 16,       /* memory.alignment: not a power of two */
    DSM_E_MIN_BLOCK = 17,       /* memory.buddy_min_block: not a power of two, or too small */
    DSM_E_HEAP_BYTES = 18,      /* memory.buddy_heap_bytes: not a power of two, or out of range */
    DSM_E_PLACEMENT = 19,       /* a header, heap or record outside the image, misaligned, overlapping */
    DSM_E_SHAPE = 20,           /* a learner record's parameter count is none a skill kind has */
    DSM_E_DOMAIN = 21,          /* an argument outside the model's domain (the model raises ValueError) */
    /* a rule of an allocator's state is broken (tinydsm.model.memory.Invariant) */
    DSM_E_INV_HEADER = 32,
    DSM_E_INV_UNUSED_TREE_BITS = 33,
    DSM_E_INV_NONE_UNDER_SPLIT = 34,
    DSM_E_INV_BLOCK_UNDER_BLOCK = 35,
    DSM_E_INV_LEAF_SPLIT = 36,
    DSM_E_INV_UNCOALESCED = 37,
    DSM_E_INV_LIST_INDEX = 39,  /* 38 (TILING) and 44 (LEDGER) are the model's checks only */
    DSM_E_INV_LIST_NOT_FREE = 40,
    DSM_E_INV_LIST_CYCLE = 41,
    DSM_E_INV_LIST_PREV = 42,
    DSM_E_INV_LIST_COUNT = 43,
    DSM_E_INV_ARENA_ALIGN = 45,
    DSM_E_INV_ARENA_ORDER = 46,
    /* the agent refused an image or a step */
    DSM_E_IO = 64,               /* a dsm_io callback failed */
    DSM_E_REPLAY_EXHAUSTED = 65, /* the step read more packets than were recorded (ReplayError) */
    DSM_E_ACTIONS_FULL = 66,     /* the step executed more actions than the replay buffer holds */
    DSM_E_IMAGE_SIZE = 67,       /* image_bytes is not this config's image size */
    DSM_E_IMAGE_MAGIC = 68,      /* the image's magic is not "TDSM" */
    DSM_E_IMAGE_VERSION = 69,    /* the image's format version is not this runtime's */
    DSM_E_PLAN_HASH = 70,        /* the image was not written under this config */
    DSM_E_POOL_EMPTY = 71,       /* the skill pool is empty: nothing to develop (RuntimeError) */
    DSM_E_IMAGE_CORRUPT = 72,    /* an offset or index read from the image is out of range */
    DSM_E_ARGUMENT = 73,         /* a null pointer (or a misaligned image) where an object is needed */
    DSM_E_BOOKKEEPING = 74,      /* the in-use bytes or a learner slot's live bit disagree with the records */
    /* the snapshot store refused a boot or a save */
    DSM_E_FLASH = 96,            /* a flash callback failed (the power was lost): the call stopped there */
    DSM_E_GEOMETRY = 97,         /* the store is off a sector, over 0xFFFFF sectors or under two erase groups */
    DSM_E_IMAGE_REFUSED = 98,    /* dsm_check_image refuses the image to save: nothing was written */
    DSM_E_GENERATION = 100,      /* the generation counter is spent (2^32 - 1) */
    /* a fitness-language program refused (the unit hooks only; the generator never writes one) */
    DSM_E_PROG_EMPTY = 128,      /* the program has no instruction */
    DSM_E_PROG_BAD_OP = 129,     /* an opcode no operation has, or an operation on the wrong argument */
    DSM_E_PROG_STACK = 130,      /* the program leaves other than one value, or takes more than it pushed */
    DSM_E_PROG_FIELD = 131,      /* an observation or target index past the ones given */
    DSM_E_PROG_TOO_LONG = 132    /* more instructions than the evaluator's stack allows */
};

/* The code's name and meaning, e.g. "DSM_E_ZERO_SIZE: a request of zero bytes"; "unknown
 * code" for a value no code has. A static string, never null. O(1). */
const char *dsm_strerror(int code);

/* -- the runtime ----------------------------------------------------------------------- */

/* The ABI number the runtime was built with (TDSM_RUNTIME_ABI). O(1). */
uint32_t dsm_runtime_abi(void);

/* == the agent (tinydsm/model/agent.py) ==================================================== */
/* The whole DSM of the config the runtime was built with (generated dsm_config.cpp): its
 * image, one step at a time. The agent's codes are 64..95 (DSM_E_IO .. DSM_E_BOOKKEEPING);
 * a check may also return an allocator's invariant (DSM_E_INV_*). After a failed step the
 * image holds the step's writes so far, as the model's would after it raised. */

/* A pose packet as the wire carries it (Q16.16 mm, mm, degrees; sequence number). */
typedef struct dsm_pose {
    int32_t x;
    int32_t y;
    int32_t psi;
    uint32_t seq;
} dsm_pose;

/* A scalar sensor's packet (tinydsm.model.sas.ScalarPacket): its field's value in the field's
 * format (brightness: Q16.16 ADC counts, [0, 4095]); sequence number. */
typedef struct dsm_scalar {
    int32_t value;
    uint32_t seq;
} dsm_scalar;

/* One actuator's command (tinydsm.model.sas.Command): the value of its type's command field
 * (a motor's force, Q16.16 in [-1, 1]; an LED's duty, Q16.16 in [0, 1]) for tau_ms. A motor
 * drives for tau_ms and rests (a pulse); an LED keeps the duty until its next command (a
 * latch). An actuator the skill does not drive gets {0, 0}. */
typedef struct dsm_command {
    int32_t value;
    uint32_t tau_ms;
} dsm_command;

/* What the world gives and takes. Each callback returns 0 on success; any other value ends
 * the step with DSM_E_IO (or with that value when it is DSM_E_REPLAY_EXHAUSTED or
 * DSM_E_ACTIONS_FULL). */
typedef struct dsm_io {
    void *ctx;
    uint8_t (*read_pose)(void *ctx, dsm_pose *out);      /* 0: a packet is in *out */
    /* sensor: its [sas] sensors index; 0: a packet is in *out. May be null for a config with no
     * scalar sensor (a read through it ends the step with DSM_E_IO). */
    uint8_t (*read_scalar)(void *ctx, uint8_t sensor, dsm_scalar *out);
    /* cmd[0 .. DSM_N_ACTUATORS): one command per [sas] actuators entry, started together */
    uint8_t (*execute)(void *ctx, const dsm_command *cmd);
} dsm_io;

/* An event of a step: code = the position in tinydsm.model.agent.EVENTS, 1-based; the skill index. */
typedef struct dsm_event {
    uint8_t code;
    uint8_t reserved;
    uint16_t skill;
} dsm_event;

/* The most events a dsm_step_info stores (a constant, not an enum: enums here have no
 * fixed underlying type in C). */
static const uint32_t DSM_MAX_EVENTS = 64;

/* What one step did (tinydsm.model.agent.StepResult). */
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
    uint32_t n_scalars;  /* scalar packets read */
    dsm_event events[64];
} dsm_step_info;

/* The config's image size, and its plan hash (tinydsm.model.agent.plan_hash). O(1). */
uint32_t dsm_image_bytes(void);
uint32_t dsm_plan_hash(void);
/* The config's [sas] actuators: the commands of every action (the generated DSM_N_ACTUATORS). */
uint32_t dsm_n_actuators(void);

/* A fresh image for `seed` (Agent(robot, seed)): every byte written. O(image). DSM_OK, or
 * DSM_E_IMAGE_SIZE / DSM_E_ARGUMENT (a null or misaligned image), writing nothing. */
uint8_t dsm_init(uint8_t *image, uint32_t image_bytes, uint64_t seed);

/* DSM_OK when the image is this config's: size, magic, version, plan hash, every allocator's
 * invariants, each created skill's table offsets in range, the in-use bytes and learner slots
 * (MemoryMap.check_invariants); else the first failure's code.
 * O(image). Reads only. */
uint8_t dsm_check_image(const uint8_t *image, uint32_t image_bytes);

/* One step (Agent.step) with the world's callbacks; *info says what it did. O(pool * |pred|)
 * plus the actions. DSM_OK or an agent code. */
uint8_t dsm_step(uint8_t *image, uint32_t image_bytes, const dsm_io *io, dsm_step_info *info);

/* One step on recorded packets (tinydsm.experiments.replay.ReplayIO), in one call: the replay dsm_io hands
 * back poses[0 .. n_poses) and scalars[0 .. n_scalars) in order (whichever sensor asks) and
 * writes each executed action as dsm_n_actuators() dsm_command into
 * actions[0 .. dsm_n_actuators() * max_actions); info->n_actions of them. Fails with
 * DSM_E_REPLAY_EXHAUSTED when the step reads more packets than recorded, DSM_E_ACTIONS_FULL
 * when it executes more than max_actions. */
uint8_t dsm_replay_step(uint8_t *image, uint32_t image_bytes, const dsm_pose *poses, uint32_t n_poses,
                        const dsm_scalar *scalars, uint32_t n_scalars, dsm_command *actions,
                        uint32_t max_actions, dsm_step_info *info);

/* == persistence: snapshots of the image in flash (tinydsm/model/persist.py) =============== */
/* A snapshot is a SnapshotHeader (dsm_layouts.hpp) and the image; the store is `sectors`
 * 4 KiB sectors of flash from `offset`, in slots of the snapshot rounded up to 256-byte
 * pages (docs/persistence.md). The flash is read through `xip` (its offset 0) and written
 * only through the callbacks, each returning 0 on success; any other value (a power cut, in
 * the simulations) stops the call at once with DSM_E_FLASH. The store's codes are 96..127
 * (DSM_E_FLASH .. DSM_E_GENERATION), and DSM_E_ARGUMENT for a null pointer. */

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

/* How many slots the store holds for this config's image, 0 for a DSM_E_GEOMETRY refusal. O(1). */
uint32_t dsm_persist_slots(const dsm_flash *flash);

/* Scan every slot; the valid snapshot of this plan with the highest generation that
 * dsm_check_image accepts is copied into image[0..image_bytes) (else the image is untouched:
 * a clean start, *st says why). O(store). DSM_OK, DSM_E_GEOMETRY, DSM_E_IMAGE_SIZE or DSM_E_ARGUMENT. */
uint8_t dsm_persist_boot(const dsm_flash *flash, uint8_t *image, uint32_t image_bytes, dsm_persist *st);

/* Write `image` as generation st->generation + 1 into the slot after st->newest (skipping
 * one that is not blank; erasing a slot that opens its erase group), the header's page last;
 * then st->newest and st->generation name it. O(store). DSM_OK or a store code above. */
uint8_t dsm_persist_save(const dsm_flash *flash, const uint8_t *image, uint32_t image_bytes, dsm_persist *st);

#ifdef __cplusplus
}
#endif

#endif /* TINYDSM_H */
