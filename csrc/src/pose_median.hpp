// A pose reading of several camera packets taken at rest: their component-wise median
// (tinydsm/sas.py, pose_median). Integers only; at most POSE_SAMPLES_MAX packets.
#ifndef TINYDSM_POSE_MEDIAN_HPP
#define TINYDSM_POSE_MEDIAN_HPP

#include <stdint.h>

#include "tinydsm/fixed.hpp"
#include "tinydsm/sas.hpp"

namespace tinydsm {

/// Most packets one reading may take (sas.POSE_SAMPLES): the sort buffer's size.
constexpr uint32_t POSE_SAMPLES_MAX = 9;

/// True for a packet count the model allows: odd, 1..POSE_SAMPLES_MAX.
constexpr bool pose_samples_valid(uint32_t k) { return k % 2u == 1u && k <= POSE_SAMPLES_MAX; }

/// The middle of v[0..n) for odd n <= POSE_SAMPLES_MAX, by insertion sort of v in place.
/// O(n^2), n <= 9.
inline int32_t median_i32(int32_t* v, uint32_t n) {
    for (uint32_t i = 1; i < n; ++i) {
        const int32_t x = v[i];
        uint32_t j = i;
        for (; j > 0 && v[j - 1] > x; --j) {
            v[j] = v[j - 1];
        }
        v[j] = x;
    }
    return v[n / 2u];
}

/// The median of p[0..n) (odd n <= POSE_SAMPLES_MAX, every packet in the pose domain): x and
/// y the plain median, psi the median of the wrapped differences to p[0] added back and
/// wrapped (so readings across +-180 deg work), seq the last packet's. The differences lie in
/// (-360, 360) deg and the sum in [-360, 360): no int32 overflow. O(n^2). Pure.
inline Pose pose_median(const Pose* p, uint32_t n) {
    if (n == 1u) {
        return p[0];  // the formula's value for one in-domain packet: psi + 0, already wrapped
    }
    int32_t x[POSE_SAMPLES_MAX] = {}, y[POSE_SAMPLES_MAX] = {}, d[POSE_SAMPLES_MAX] = {};
    for (uint32_t i = 0; i < n; ++i) {
        x[i] = p[i].x;
        y[i] = p[i].y;
        d[i] = q16_wrap_deg(p[i].psi - p[0].psi);
    }
    const int32_t psi = q16_wrap_deg(p[0].psi + median_i32(d, n));
    return Pose{median_i32(x, n), median_i32(y, n), psi, p[n - 1u].seq};
}

}  // namespace tinydsm

#endif
