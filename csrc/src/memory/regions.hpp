// Per-module memory regions on the image, under the two policies (tinydsm/model/memory/regions.py).
//
// The region plan is fixed before the first step (tinydsm/model/memory/sizing.py sizes it; codegen
// writes it into dsm_config.cpp): every planned record, each arena's header offset and span,
// the buddy heap of `paper`, and where the LearnerSlots and MemoryStats records lie in MM.
// MemoryMap writes into the image exactly what the model's MemoryMap writes: the allocators'
// headers and free lists, a record's zeros on alloc and reacquire, the learner slots' live
// bits and the in-use and peak bytes. The model's Python-only bookkeeping (which tag is live
// where) is no state: the agent's skill table and flags say it.
#ifndef TINYDSM_REGIONS_HPP
#define TINYDSM_REGIONS_HPP

#include <stdint.h>

#include "memory/arena.hpp"
#include "memory/buddy.hpp"
#include "image.hpp"
#include "result.hpp"

namespace tinydsm {

/// The modules a plan allocates in (tinydsm.model.memory.requests.PLAN_MODULES, in that order).
enum class Module : uint8_t { agent = 0, skills = 1, learners = 2, sas = 3, scheduler = 4 };
constexpr uint32_t N_MODULES = 5;
/// "No arena": the module lives in the buddy heap (paper policy).
constexpr uint8_t NO_ARENA = 0xFF;
/// "No learner slot": the record is not releasable.
constexpr uint16_t NO_SLOT = 0xFFFF;
/// "No record" in a plan index.
constexpr uint32_t NO_PLAN = 0xFFFFFFFFu;

/// Which record a planned request is: the six startup records (tinydsm.model.agent.plan_allocations,
/// in its order), then the parts of a skill's creation (tinydsm.model.agent.skill_requests).
enum class RecordPart : uint8_t {
    agent_state = 0, kg = 1, kg_work = 2, skill_table = 3, pose_buffer = 4, command_buffer = 5,
    state = 6, fitness = 7, steps = 8, scheduler = 9, learner = 10,
};

/// One planned request (tinydsm.model.memory.requests.Request) as the runtime needs it.
struct PlannedRecord {
    uint32_t size;       ///< layout size, bytes
    Module module;       ///< the owning module
    uint8_t releasable;  ///< a learner record resource balancing may release
    uint16_t slot;       ///< its learner slot (releasable records in plan order), or NO_SLOT
    uint16_t skill;      ///< the phase: the skill whose creation allocates it, or 0xFFFF (startup)
    RecordPart part;     ///< which record of its phase it is
};

/// The region plan of a config (codegen: dsm_config.cpp).
struct RegionPlan {
    const PlannedRecord* records;  ///< every planned request, plan order
    uint32_t n_records;
    const ArenaSpec* arenas;       ///< the arenas, in the order the model builds them
    uint32_t n_arenas;
    uint8_t arena_of[N_MODULES];   ///< index into arenas per module, or NO_ARENA (buddy heap)
    uint8_t has_buddy;             ///< the paper policy's heap exists
    BuddySpec buddy;
    uint32_t slots;                ///< image offset of LearnerSlots, or NO_PLAN (none)
    uint32_t n_slots;              ///< learner slots (bits)
    uint32_t stats;                ///< image offset of MemoryStats (in_use, peak)
    uint32_t mm_bytes;             ///< the MM region's size: in_use before any record
    uint8_t resource_balancing;
};

/// True when [offset, offset + size) lies inside [lo, lo + bytes). O(1); no overflow.
constexpr bool span_holds(uint32_t lo, uint32_t bytes, uint32_t offset, uint32_t size) {
    return offset >= lo && image_holds(bytes, offset - lo, size);
}

/// True when planned record `r` (plan index) can lie at image offset `offset`: 4-aligned and
/// inside the region its module allocates from (its arena, or the buddy heap). A record so
/// placed never overlaps another module's region or the MM metadata (check_plan keeps the
/// regions apart). O(1).
constexpr bool record_placed(const RegionPlan& plan, uint32_t r, uint32_t offset, uint32_t size) {
    if (r >= plan.n_records || offset % 4u != 0) {
        return false;
    }
    const uint8_t a = plan.arena_of[static_cast<uint8_t>(plan.records[r].module)];
    if (a == NO_ARENA) {
        return plan.has_buddy != 0u && span_holds(plan.buddy.heap, plan.buddy.heap_bytes, offset, size);
    }
    return a < plan.n_arenas && span_holds(plan.arenas[a].base, plan.arenas[a].size, offset, size);
}

/// MemoryStats field offsets (tinydsm.model.memory.sizing.MEMORY_STATS; pinned by dsm_config.hpp).
constexpr uint32_t STATS_IN_USE = 0;
constexpr uint32_t STATS_PEAK = 4;

/// The regions of one plan bound to one image.
class MemoryMap {
public:
    /// The plan's placement in an image of `image_bytes`: every arena's and the heap's spec,
    /// MemoryStats and the learner slots inside it, no two spans overlapping (`disjoint`).
    /// O(arenas + log heap). CORRUPT when one fails. A constant expression for a constant plan:
    /// the generated config proves its own plan with it at build time (dsm_config.cpp), so
    /// the agent binds with `bind`, unchecked.
    static constexpr StepError check_plan(const RegionPlan& plan, uint32_t image_bytes) {
        for (uint32_t a = 0; a < plan.n_arenas; ++a) {
            if (ArenaAllocator::check_spec(image_bytes, plan.arenas[a]) != SpecError::OK ||
                !image_holds(image_bytes, plan.arenas[a].base, plan.arenas[a].size)) {
                return StepError::CORRUPT;
            }
        }
        if (plan.has_buddy != 0u && BuddyAllocator::check_spec(image_bytes, plan.buddy) != SpecError::OK) {
            return StepError::CORRUPT;
        }
        if (!image_holds(image_bytes, plan.stats, 8) ||
            (plan.slots != NO_PLAN && !image_holds(image_bytes, plan.slots, 4u * ((plan.n_slots + 31u) / 32u)))) {
            return StepError::CORRUPT;
        }
        return disjoint(plan) ? StepError::OK : StepError::CORRUPT;
    }

    /// True when no two of the plan's spans overlap: the arenas' regions, the heap, and the
    /// MM metadata (arena headers, the heap's header, MemoryStats, the learner slots). What
    /// record_placed relies on: a record inside its region touches no other. O(spans^2).
    static constexpr bool disjoint(const RegionPlan& plan) {
        if (plan.n_arenas > N_MODULES) {
            return false;
        }
        constexpr uint32_t MAX_SPANS = 2u * N_MODULES + 4u;
        uint32_t lo[MAX_SPANS] = {};
        uint32_t hi[MAX_SPANS] = {};
        uint32_t n = 0;
        const auto add = [&](uint32_t at, uint32_t bytes) {
            if (n < MAX_SPANS && bytes != 0u) {
                lo[n] = at;
                hi[n] = at + bytes;  // inside the image (checked before): no wrap
                ++n;
            }
        };
        for (uint32_t a = 0; a < plan.n_arenas; ++a) {
            add(plan.arenas[a].base, plan.arenas[a].size);
            add(plan.arenas[a].meta, ARENA_HEADER_BYTES);
        }
        if (plan.has_buddy != 0u) {
            add(plan.buddy.heap, plan.buddy.heap_bytes);
            add(plan.buddy.meta, buddy_meta_bytes(log2_pow2(plan.buddy.heap_bytes / plan.buddy.min_block)));
        }
        add(plan.stats, 8);
        if (plan.slots != NO_PLAN) {
            add(plan.slots, 4u * ((plan.n_slots + 31u) / 32u));
        }
        for (uint32_t i = 0; i < n; ++i) {
            for (uint32_t j = i + 1; j < n; ++j) {
                if (lo[i] < hi[j] && lo[j] < hi[i]) {
                    return false;
                }
            }
        }
        return true;
    }

    /// Bind to `image`, without checks: for a plan `check_plan` accepted for an image of
    /// `image.bytes` bytes. O(1).
    static void bind(Image image, const RegionPlan& plan, MemoryMap& out) {
        out.image_ = image;
        out.plan_ = &plan;
    }

    /// Write what the model's MemoryMap constructor writes: each arena's fresh header (in plan
    /// order), the buddy heap's header, in_use = peak = MM bytes. The rest of the image is as
    /// the caller left it (dsm_init zeroes it first). O(heap / min_block).
    StepError init();

    /// Allocate planned record `r` (once), zeroed; `*addr` = its image offset. O(1) arena,
    /// O(log N) buddy. Returns CORRUPT for an index out of range or an allocator refusal
    /// (impossible for the plan the map was sized from; the model raises PlanError).
    StepError alloc(uint32_t r, uint32_t* addr);

    /// Give back learner record `r` at `addr` (its skill reached the threshold): the buddy
    /// block is freed (paper), the slot's live bit cleared (compact), in_use lowered.
    /// O(log N). CORRUPT for a record that is not releasable or a heap refusal.
    StepError release(uint32_t r, uint32_t addr);

    /// Hold learner record `r` again, zeroed (its skill regressed): a fresh buddy block
    /// (paper, possibly elsewhere) or the same slot `slot_addr` (compact). O(log N).
    StepError reacquire(uint32_t r, uint32_t slot_addr, uint32_t* addr);

    /// Every allocator's check_invariants, in the model's order: 0, an Invariant, or CORRUPT
    /// when a header lies outside the image. O(heap / min_block). Reads only.
    [[nodiscard]] uint8_t check_invariants() const;

    /// Bytes record `r` occupies as allocated (its arena's rounding or its buddy block), 0
    /// for an index out of range. O(log N).
    uint32_t block_bytes(uint32_t r) const { return r < plan_->n_records ? used_bytes(plan_->records[r]) : 0u; }

    /// The live bit of record `r`'s learner slot (compact); true when the plan keeps none. O(1).
    bool slot_live(uint32_t r) const;

    /// MemoryStats.in_use: bytes of live blocks as allocated plus the MM region. O(1).
    uint32_t in_use_bytes() const;

    /// MemoryStats.peak. O(1).
    uint32_t peak_bytes() const;

    /// The largest in_use the plan allows: MM plus every planned record as allocated. O(plan).
    uint64_t worst_in_use() const;

    /// True when planned record `r` can lie at image offset `addr` as its allocator hands
    /// blocks out (tinydsm/model/image_check.py, `placed`): a USED buddy block of exactly its size
    /// in the heap (the heap modules of `paper`), else a block at the arena's grain inside its
    /// arena's used part [base, base + top). O(log N). Reads only; for a map whose allocators'
    /// invariants hold (check_invariants).
    bool block_placed(uint32_t r, uint32_t addr) const;

    /// The arena record `r` lives in (an index into plan().arenas), or NO_ARENA for the heap.
    uint8_t arena_of(uint32_t r) const;

    /// The used part (top) of arena `a`. O(1).
    uint32_t arena_top(uint32_t a) const;

    /// USED blocks of the buddy heap, 0 without one. O(heap / min_block).
    uint32_t used_blocks() const;

    const RegionPlan& plan() const { return *plan_; }

private:
    StepError take(const PlannedRecord& r, uint32_t* addr, uint32_t* used);
    uint32_t used_bytes(const PlannedRecord& r) const;
    void set_slot(const PlannedRecord& r, bool live);
    void hold(uint32_t addr, uint32_t size, uint32_t used);

    Image image_{};
    const RegionPlan* plan_ = nullptr;
};

}  // namespace tinydsm

#endif
