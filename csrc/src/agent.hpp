// The agent loop of Sec. III-D (tinydsm/model/agent.py): query the KG, select by motivation, act,
// assess, learn, balance resources.
//
// All state is the caller's image; the runtime keeps nothing between calls. What a config
// fixes (its skills, its KG, its parameters, its region plan and every record's field offsets)
// is the AgentConfig that codegen renders into dsm_config.cpp: the offsets come from the
// generated layouts (offsetof on dsm_layouts.hpp's structs), so no layout rule is repeated
// here. Every offset and index the step reads from the image is checked before use: a
// corrupt image gives a StepError, never an access outside it.
#ifndef TINYDSM_AGENT_HPP
#define TINYDSM_AGENT_HPP

#include <stdint.h>

#include "tinydsm.h"

#include "assessment.hpp"
#include "image.hpp"
#include "kg.hpp"
#include "params.hpp"
#include "sas.hpp"
#include "memory/regions.hpp"
#include "result.hpp"
#include "skills.hpp"

namespace tinydsm {

/// The first word of every image ("TDSM" in memory); tinydsm.model.agent.IMAGE_MAGIC.
constexpr uint32_t IMAGE_MAGIC = 0x4D534454u;
/// A skill table entry for a record the skill does not hold (tinydsm.model.layout.NO_RECORD).
constexpr uint32_t NO_RECORD = 0xFFFFFFFFu;
/// PoseBuffer rows: the step's first reading, the latest (a sequence's segment), its last.
constexpr uint32_t POSE_START = 0;
constexpr uint32_t POSE_LAST = 1;
constexpr uint32_t POSE_END = 2;

/// Event codes of a step (tinydsm.model.agent.EVENTS, 1-based); 0 is no event.
enum class Event : uint8_t { discovered = 1, learned = 2, regressed = 3, released = 4, reacquired = 5, bad_pose = 6 };

/// AgentState{W} field offsets.
struct StateFields {
    uint32_t magic, version, image_bytes, plan_hash, rng, step, selected, bad_poses, pool, created, learned;
};
/// KgTable{n}x{E} and KgWork{n} field offsets.
struct KgFields {
    uint32_t available, edge_start, order, edges, visited, stack;
};
/// SkillTable{n} / SkillHandle: where the handles start, their stride, each field's offset.
struct TableFields {
    uint32_t skill, stride, state, fitness, sched, steps, learner;
};
/// PoseBuffer and CommandBuffer field offsets.
struct SasFields {
    uint32_t x, y, psi, seq, valid, value, tau_ms;
};
/// SchedulerEntry field offsets.
struct SchedFields {
    uint32_t novelty, progress, difficulty, motivation, last_selected, count;
};

/// The records of one skill that vary with its shape: field offsets in its SkillState{k},
/// FitnessVectors{n}, SequenceSteps{m} and learner record, and the plan indices of its records.
struct SkillShape {
    uint32_t k;            ///< learned parameters (SkillState.params entries)
    uint32_t n_obs;        ///< observations (FitnessVectors entries)
    uint32_t n_steps;      ///< sequence steps (SequenceSteps.step entries), 0 otherwise
    uint32_t seq_first;    ///< first of its steps in AgentConfig.seq_steps
    uint16_t st_fitness, st_params, st_executions, st_id, st_flags;
    uint16_t st_history;   ///< SkillStateH{k}.history, when AgentConfig.assessment keeps one (else 0)
    uint16_t st_fails;     ///< SkillStateF{k}.fails, a move skill's under assessment.recheck_base_after (else 0)
    uint16_t fit_t, fit_r, fit_o;
    uint16_t steps_step, steps_repeat;
    uint32_t rec_state, rec_fitness, rec_steps, rec_sched, rec_learner;  ///< plan indices or NO_PLAN
    uint32_t learner_bytes;  ///< size of its learner record (0: none)
};

/// Everything a config fixes (codegen: dsm_config.cpp, `tinydsm::config::AGENT`).
struct AgentConfig {
    uint32_t n_skills, n_edges, words;
    uint32_t image_bytes, version, plan_hash;
    const SkillSpec* skills;    ///< n_skills specs (the units' SkillSpec)
    const SkillShape* shapes;   ///< n_skills shapes
    const uint16_t* seq_steps;  ///< every sequence's step skill indices, flat
    kg::Graph graph;
    ImParams im;
    LearnerParams learner;      ///< robot.learner: sa and q
    uint8_t initial_random;     ///< initial_action == "random"
    uint8_t pose_samples;       ///< camera packets per pose reading, their median kept (odd, 1..9)
    uint32_t n_sensors;         ///< `[sas] sensors`
    const SensorSpec* sensors;  ///< n_sensors: how each is read (a skill's SkillSpec.sensor)
    uint32_t n_actuators;       ///< `[sas] actuators`: the commands of every Action (<= MAX_ACTUATORS)
    const ActuatorSpec* actuators;  ///< n_actuators: each one's command ranges
    AssessmentParams assessment;  ///< re-assessment and the mastery rule ([assessment])
    RegionPlan regions;
    /// image offsets of the startup records, where the plan places them
    uint32_t at_state, at_kg, at_kg_work, at_table, at_pose, at_command;
    uint32_t n_startup;         ///< startup records: the first plan entries
    StateFields state;
    KgFields kg;
    TableFields table;
    SasFields sas;
    SchedFields sched;
};

/// Startup records: AgentState, KgTable, KgWork, SkillTable, PoseBuffer, CommandBuffer.
constexpr uint32_t N_STARTUP = 6;

/// What a config must satisfy for a step to bind to an image without checking it (anything
/// else is a generator bug): its region plan (MemoryMap::check_plan), the six startup records
/// first in the plan, each 4-aligned, inside its module's region and apart from the others,
/// an odd pose_samples in 1..9, a valid [assessment] (assessment_valid) and at most
/// MAX_ACTUATORS actuators.
/// O(arenas + log heap). A constant expression: the generated config static_asserts it
/// (dsm_config.cpp), so a config that fails does not build.
constexpr StepError check_config(const AgentConfig& cfg) {
    TINYDSM_TRY(MemoryMap::check_plan(cfg.regions, cfg.image_bytes));
    if (cfg.n_startup != N_STARTUP || cfg.regions.n_records < N_STARTUP || !pose_samples_valid(cfg.pose_samples) ||
        !assessment_valid(cfg.assessment) || cfg.n_actuators > MAX_ACTUATORS) {
        return StepError::CORRUPT;
    }
    const uint32_t at[N_STARTUP] = {cfg.at_state, cfg.at_kg, cfg.at_kg_work, cfg.at_table, cfg.at_pose, cfg.at_command};
    for (uint32_t r = 0; r < N_STARTUP; ++r) {
        const uint32_t size = cfg.regions.records[r].size;
        if (!record_placed(cfg.regions, r, at[r], size)) {
            return StepError::CORRUPT;
        }
        for (uint32_t q = 0; q < r; ++q) {  // pairwise apart: a write to one never lands in another
            if (at[r] < at[q] + cfg.regions.records[q].size && at[q] < at[r] + size) {
                return StepError::CORRUPT;
            }
        }
    }
    return StepError::OK;
}

/// What the world gives and takes (tinydsm.model.agent.WorldIO): 0 from a callback is success.
struct WorldIO {
    void* ctx;
    uint8_t (*read_pose)(void* ctx, Pose* out);
    uint8_t (*read_scalar)(void* ctx, uint8_t sensor, ScalarPacket* out);  ///< sensor: `[sas] sensors` index
    uint8_t (*execute)(void* ctx, const Command* cmd);  ///< cmd[0 .. n_actuators): every actuator, together
};

/// The maximum events a StepInfo keeps (all are counted).
constexpr uint32_t MAX_EVENTS = 64;

/// What one step did (tinydsm.model.agent.StepResult, in integers): the C API's dsm_step_info
/// itself, so a step writes the caller's record directly, with no copy of it on the stack.
using StepInfo = ::dsm_step_info;
static_assert(DSM_MAX_EVENTS == MAX_EVENTS, "events");

/// Build a fresh image (Agent.__init__): zeroes it, writes the allocators' headers, allocates
/// the startup records, writes the header, the KG, NO_RECORD handles, selected = -1 and the
/// agent's PRNG words for `seed`. O(image). Returns IMAGE_SIZE for another size, CORRUPT when
/// the plan's startup records do not land where the config says (a generator bug).
StepError agent_init(const AgentConfig& cfg, Image image, uint64_t seed);

/// Refuse an image this config did not write (Agent.from_image): IMAGE_SIZE, IMAGE_MAGIC,
/// IMAGE_VERSION, PLAN_HASH, then every rule of check_image (image_check.hpp): an allocator's
/// Invariant, BOOKKEEPING, or CORRUPT for a record misplaced or a field outside its domain.
/// O(image / min_block + records^2). Reads only.
[[nodiscard]] uint8_t agent_check(const AgentConfig& cfg, Image image);

/// One interaction with the world (Agent.step), in the model's order of operations. O(pool *
/// (|pred| + E / n)) plus the sequence's actions. Fails with the header codes, POOL_EMPTY,
/// CORRUPT, IO, or the io's own code; the image then holds the step's writes so far.
StepError agent_step(const AgentConfig& cfg, Image image, const WorldIO& io, StepInfo& info);

}  // namespace tinydsm

namespace tinydsm::config {
/// The config the runtime was built with (generated dsm_config.cpp).
extern const AgentConfig AGENT;
}  // namespace tinydsm::config

#endif
