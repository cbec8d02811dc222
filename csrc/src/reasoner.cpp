#include "reasoner.hpp"

#include "fixed.hpp"

namespace tinydsm {

Motion observe(const Pose& start, const Pose& end) {
    const int32_t gx = q16_sub(end.x, start.x);  // in the domain: |gx| <= 2^30 - 2, exact
    const int32_t gy = q16_sub(end.y, start.y);
    Motion m{0, 0, 0};
    q16_rotate_deg(gx, gy, q16_sub(0, start.psi), &m.dx, &m.dy);  // -psi fits int32 in the domain
    m.dpsi = q16_wrap_deg(q16_sub(end.psi, start.psi));           // |difference| < 360 deg
    return m;
}

}  // namespace tinydsm
