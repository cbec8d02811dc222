// The runtime's codes: what an allocator operation returns (an offset, or the reason it failed;
// tinydsm/model/memory/result.py), an allocator's broken invariant, and why the agent refused
// an image or a step.
//
// The codes are the values of the Python enums (AllocError, Invariant); the equality tests
// compare them as numbers after every operation. The code spaces never overlap, so any
// one-byte return of the C API names exactly one condition: AllocError 0..15, SpecError
// 16..31, Invariant 32..63, StepError 64..95 (and persist.hpp's PersistError 96..127,
// program.hpp's ProgramError 128..159). The C API names each value once more, as DSM_OK /
// DSM_E_* (csrc/include/tinydsm.h); csrc/api/codes.cpp asserts the two agree.
//
// Every code type is [[nodiscard]], so no call that can fail is ignored unseen; a function
// that returns a code as a plain uint8_t says [[nodiscard]] itself. A failure is passed up
// with TINYDSM_TRY, the one early return.
#ifndef TINYDSM_RESULT_HPP
#define TINYDSM_RESULT_HPP

#include <stdint.h>

namespace tinydsm {

/// Why an allocator refused an operation (tinydsm.model.memory.AllocError).
enum class [[nodiscard]] AllocError : uint8_t {
    OK = 0,              ///< success (no Python member: Python returns Ok)
    ZERO_SIZE = 1,       ///< a request of zero bytes
    TOO_LARGE = 2,       ///< the request exceeds the whole heap
    OUT_OF_MEMORY = 3,   ///< no free block is large enough
    DOUBLE_FREE = 4,     ///< the offset is not live: it was freed already
    FOREIGN_OFFSET = 5,  ///< the offset is not the start of a block of this allocator
    MISALIGNED = 6,      ///< the offset is not a multiple of the block alignment
    NOT_SUPPORTED = 7,   ///< arenas do not free single blocks (they only reset)
    CORRUPT = 8,         ///< C++ only: an index read from the image is out of range; the
                         ///< state was already inconsistent (check_invariants says where)
};

/// Why an allocator's settings or placement were refused; the Python model raises
/// BudgetError naming the key in the comment instead.
enum class [[nodiscard]] SpecError : uint8_t {
    OK = 0,
    ALIGNMENT = 16,  ///< memory.alignment: not a power of two
    MIN_BLOCK = 17,  ///< memory.buddy_min_block: not a power of two, or below max(alignment, 4)
    HEAP_BYTES = 18, ///< memory.buddy_heap_bytes: not a power of two, < min block, > 2^15 blocks
    PLACEMENT = 19,  ///< header or heap outside the image, misaligned, or overlapping
    SHAPE = 20,      ///< a learner record's parameter count k is none a skill kind has
    DOMAIN = 21,     ///< a unit's argument outside the model's domain (the model raises
                     ///< ValueError): a pose outside the pose domain, a sequence's actions
};

/// Which rule of an allocator's state is broken (tinydsm.model.memory.Invariant).
enum class [[nodiscard]] Invariant : uint8_t {
    OK = 0,
    HEADER = 32,
    UNUSED_TREE_BITS = 33,
    NONE_UNDER_SPLIT = 34,
    BLOCK_UNDER_BLOCK = 35,
    LEAF_SPLIT = 36,
    UNCOALESCED = 37,
    // 38 (TILING) and 44 (LEDGER) are Python-only checks.
    LIST_INDEX = 39,
    LIST_NOT_FREE = 40,
    LIST_CYCLE = 41,
    LIST_PREV = 42,
    LIST_COUNT = 43,
    ARENA_ALIGN = 45,
    ARENA_ORDER = 46,
};

/// Why the agent refused an image or a step (csrc/src/agent.hpp). The model raises in the
/// same places (ImageError, RuntimeError, ReplayError, IndexError on a corrupt record); the
/// runtime returns the code, and the image may hold the step's writes up to that point.
enum class [[nodiscard]] StepError : uint8_t {
    OK = 0,
    IO = 64,                ///< read_pose or execute reported a failure
    REPLAY_EXHAUSTED = 65,  ///< the step read more packets than were recorded (ReplayError)
    ACTIONS_FULL = 66,      ///< the step executed more actions than the replay buffer holds
    IMAGE_SIZE = 67,        ///< image_bytes is not this config's image size
    IMAGE_MAGIC = 68,       ///< AgentState.magic is not "TDSM"
    IMAGE_VERSION = 69,     ///< AgentState.version is not this format's
    PLAN_HASH = 70,         ///< AgentState.plan_hash (or image_bytes) is not this config's
    POOL_EMPTY = 71,        ///< the skill pool is empty: nothing to develop (RuntimeError)
    CORRUPT = 72,           ///< an offset or index read from the image is out of range
    ARGUMENT = 73,          ///< a null pointer where the API needs an object
    BOOKKEEPING = 74,       ///< MemoryStats.in_use or a learner slot's live bit disagrees with
                            ///< the records the skill table holds (MemoryMap.check_invariants)
};

/// The result of alloc/free: `error == AllocError::OK` and the block's offset from the
/// allocator's heap base, or the reason and offset 0.
struct [[nodiscard]] AllocResult {
    AllocError error;
    uint32_t offset;

    bool ok() const { return error == AllocError::OK; }
    static AllocResult success(uint32_t offset) { return AllocResult{AllocError::OK, offset}; }
    static AllocResult failure(AllocError error) { return AllocResult{error, 0}; }
};

/// True when `code` (any of the four enums, or one as a uint8_t) is a failure: not 0. O(1).
template <typename Code>
constexpr bool failed(Code code) {
    return static_cast<uint8_t>(code) != 0u;
}

}  // namespace tinydsm

/// Evaluate `expr`, a call that returns a code, and return that code from the enclosing
/// function (of the same code type) unless it is success.
#define TINYDSM_TRY(expr)                               \
    do {                                                \
        const auto tinydsm_try_code_ = (expr);          \
        if (::tinydsm::failed(tinydsm_try_code_)) {     \
            return tinydsm_try_code_;                   \
        }                                               \
    } while (false)

#endif
