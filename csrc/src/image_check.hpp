// The rules a saved image meets before a step may run on it (tinydsm/model/image_check.py).
//
// The model's check_image is the specification: the same rules, in the same order, and the
// same images refused (tests/csrc/test_image_check_equality.py). An image that passes is one a
// run of this config could have written, as far as a step can tell: every record lies where
// an allocator could have put it, every allocator's state says so, and every field a step
// reads holds a value of its documented domain (docs/fixed-point.md). The step's own checks
// (agent.cpp) stay: they keep a step total on an image nobody checked.
#ifndef TINYDSM_IMAGE_CHECK_HPP
#define TINYDSM_IMAGE_CHECK_HPP

#include <stdint.h>

#include "agent.hpp"
#include "fixed.hpp"

namespace tinydsm {

/// Scheduler domains by the config caps (image_check.py: PROGRESS_MIN ... MOTIVATION_MAX;
/// IM_MAX = 1000): p in [-999, 2000], d = log2(2 + sum of pred fitness) in [1, 16),
/// |m| <= 1000 * 2000 * 16 (Q48.16).
constexpr int32_t PROGRESS_MIN = -999 * Q16_ONE;
constexpr int32_t PROGRESS_MAX = 2000 * Q16_ONE;
constexpr int32_t DIFFICULTY_MIN = Q16_ONE;
constexpr int32_t DIFFICULTY_MAX = 16 * Q16_ONE - 1;
constexpr int64_t MOTIVATION_MAX = int64_t{1000} * 2000 * 16 * Q16_ONE;
/// |Q| <= 1 (image_check.Q_MAX).
constexpr int32_t Q_MAX = Q16_ONE;

/// Every rule after the header's (docs/image.md, "Checking an image"), on an image of the
/// config's size whose header agent_check has accepted: 0, or the code of the first rule
/// broken: an allocator's Invariant (or CORRUPT for a header outside the image), BOOKKEEPING
/// for MemoryStats or a learner slot's live bit, CORRUPT for any other record or field. Reads
/// only. O(image / min_block + records^2): the records are compared pairwise, as no memory is
/// at hand to sort them.
[[nodiscard]] uint8_t check_image(const AgentConfig& cfg, Image image);

}  // namespace tinydsm

#endif
