#include "learners/proposal.hpp"

#include "fixed.hpp"

namespace tinydsm::proposal {

int32_t half_width(int32_t lo, int32_t hi, int32_t f_cur, int32_t gain, int32_t step_min) {
    const int32_t shrink = q16_mul(gain, q16_sub(Q16_ONE, f_cur));
    const int32_t scale = shrink > step_min ? shrink : step_min;
    const int32_t w = q16_mul(q16_sub(hi, lo), scale);
    return w > 1 ? w : 1;
}

int32_t clamp(int64_t v, int32_t lo, int32_t hi) {
    return v < lo ? lo : v > hi ? hi : static_cast<int32_t>(v);
}

void widths(const Range* ranges, uint32_t k, int32_t f_cur, int32_t gain, int32_t step_min, int32_t* out) {
    for (uint32_t j = 0; j < k; ++j) {
        out[j] = half_width(ranges[j].lo, ranges[j].hi, f_cur, gain, step_min);
    }
}

}  // namespace tinydsm::proposal
