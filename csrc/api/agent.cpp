// The firmware's C API (tinydsm.h): the runtime's ABI number, the generated config's agent on
// the caller's image, and the replay dsm_io that runs a whole recorded step in one call. (The
// snapshot store's functions are in csrc/src/persist.cpp, beside the store they drive.)
#include "tinydsm.h"

#include "abi.hpp"
#include "agent.hpp"
#include "result.hpp"

using tinydsm::AgentConfig;
using tinydsm::Image;
using tinydsm::Command;
using tinydsm::Pose;
using tinydsm::ScalarPacket;
using tinydsm::StepError;
using tinydsm::StepInfo;

namespace {

const AgentConfig& config() { return tinydsm::config::AGENT; }

uint8_t code(StepError e) { return static_cast<uint8_t>(e); }

/// The C callbacks behind the runtime's WorldIO: the layouts of dsm_pose / Pose, dsm_scalar /
/// ScalarPacket and dsm_command / Command are the same fields (static_asserted below).
struct CallbackIO {
    const dsm_io* io;
};

uint8_t callback_read_pose(void* ctx, Pose* out) {
    const dsm_io* io = static_cast<CallbackIO*>(ctx)->io;
    dsm_pose p{0, 0, 0, 0};
    const uint8_t rc = io->read_pose(io->ctx, &p);
    *out = Pose{p.x, p.y, p.psi, p.seq};
    return rc;
}

uint8_t callback_read_scalar(void* ctx, uint8_t sensor, ScalarPacket* out) {
    const dsm_io* io = static_cast<CallbackIO*>(ctx)->io;
    if (io->read_scalar == nullptr) {
        return code(StepError::IO);
    }
    dsm_scalar p{0, 0};
    const uint8_t rc = io->read_scalar(io->ctx, sensor, &p);
    *out = ScalarPacket{p.value, p.seq};
    return rc;
}

uint8_t callback_execute(void* ctx, const Command* cmd) {
    const dsm_io* io = static_cast<CallbackIO*>(ctx)->io;
    return io->execute(io->ctx, reinterpret_cast<const dsm_command*>(cmd));  // the same layout
}

/// tinydsm.experiments.replay.ReplayIO: the recorded packets in order, the commands into a buffer.
struct ReplayIO {
    const dsm_pose* poses;
    uint32_t n_poses;
    uint32_t next;
    const dsm_scalar* scalars;
    uint32_t n_scalars;
    uint32_t next_scalar;
    dsm_command* actions;
    uint32_t max_actions;
    uint32_t n_actions;
};

uint8_t replay_read_pose(void* ctx, Pose* out) {
    ReplayIO* r = static_cast<ReplayIO*>(ctx);
    if (r->next >= r->n_poses) {
        return code(StepError::REPLAY_EXHAUSTED);
    }
    const dsm_pose& p = r->poses[r->next++];
    *out = Pose{p.x, p.y, p.psi, p.seq};
    return 0;
}

uint8_t replay_read_scalar(void* ctx, uint8_t, ScalarPacket* out) {
    ReplayIO* r = static_cast<ReplayIO*>(ctx);
    if (r->next_scalar >= r->n_scalars) {
        return code(StepError::REPLAY_EXHAUSTED);
    }
    const dsm_scalar& p = r->scalars[r->next_scalar++];
    *out = ScalarPacket{p.value, p.seq};
    return 0;
}

uint8_t replay_execute(void* ctx, const Command* cmd) {
    ReplayIO* r = static_cast<ReplayIO*>(ctx);
    if (r->n_actions >= r->max_actions) {
        return code(StepError::ACTIONS_FULL);
    }
    const uint32_t n = config().n_actuators;
    for (uint32_t j = 0; j < n; ++j) {
        r->actions[n * r->n_actions + j] = dsm_command{cmd[j].value, cmd[j].tau_ms};
    }
    ++r->n_actions;
    return 0;
}

// A step whose info the caller keeps nowhere: a record of its own, in a frame of its own (not
// inlined, so the usual step's frame does not carry it).
__attribute__((noinline)) uint8_t step_discarding(uint8_t* image, uint32_t image_bytes, const tinydsm::WorldIO& io) {
    StepInfo discarded{};
    return code(tinydsm::agent_step(config(), Image{image, image_bytes}, io, discarded));
}

uint8_t step_with(uint8_t* image, uint32_t image_bytes, const tinydsm::WorldIO& io, dsm_step_info* info) {
    if (info == nullptr) {
        return step_discarding(image, image_bytes, io);
    }
    return code(tinydsm::agent_step(config(), Image{image, image_bytes}, io, *info));
}

}  // namespace

static_assert(sizeof(dsm_pose) == sizeof(Pose), "dsm_pose");
static_assert(sizeof(dsm_command) == sizeof(Command) && offsetof(dsm_command, value) == offsetof(Command, value) &&
                  offsetof(dsm_command, tau_ms) == offsetof(Command, tau_ms),
              "dsm_command");
static_assert(sizeof(dsm_scalar) == sizeof(ScalarPacket), "dsm_scalar");

extern "C" {

uint32_t dsm_runtime_abi(void) { return TDSM_RUNTIME_ABI; }

uint32_t dsm_image_bytes(void) { return config().image_bytes; }

uint32_t dsm_plan_hash(void) { return config().plan_hash; }

uint32_t dsm_n_actuators(void) { return config().n_actuators; }

uint8_t dsm_init(uint8_t* image, uint32_t image_bytes, uint64_t seed) {
    if (image == nullptr) {
        return code(StepError::ARGUMENT);
    }
    return code(tinydsm::agent_init(config(), Image{image, image_bytes}, seed));
}

uint8_t dsm_check_image(const uint8_t* image, uint32_t image_bytes) {
    if (image == nullptr) {
        return code(StepError::ARGUMENT);
    }
    // the check reads only; Image carries a mutable pointer for the units it binds
    return tinydsm::agent_check(config(), Image{const_cast<uint8_t*>(image), image_bytes});
}

uint8_t dsm_step(uint8_t* image, uint32_t image_bytes, const dsm_io* io, dsm_step_info* info) {
    if (image == nullptr || io == nullptr || io->read_pose == nullptr || io->execute == nullptr) {
        return code(StepError::ARGUMENT);
    }
    CallbackIO ctx{io};
    return step_with(image, image_bytes,
                     tinydsm::WorldIO{&ctx, callback_read_pose, callback_read_scalar, callback_execute}, info);
}

uint8_t dsm_replay_step(uint8_t* image, uint32_t image_bytes, const dsm_pose* poses, uint32_t n_poses,
                        const dsm_scalar* scalars, uint32_t n_scalars, dsm_command* actions, uint32_t max_actions,
                        dsm_step_info* info) {
    if (image == nullptr || (poses == nullptr && n_poses != 0) || (scalars == nullptr && n_scalars != 0) ||
        (actions == nullptr && max_actions != 0)) {
        return code(StepError::ARGUMENT);
    }
    ReplayIO ctx{poses, n_poses, 0, scalars, n_scalars, 0, actions, max_actions, 0};
    return step_with(image, image_bytes,
                     tinydsm::WorldIO{&ctx, replay_read_pose, replay_read_scalar, replay_execute}, info);
}

}  // extern "C"
