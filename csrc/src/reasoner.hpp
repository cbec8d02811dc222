// The reasoners (Sec. IV-B; tinydsm/model/reasoner.py): what a skill observes between a start
// and an end reading. `motion`: the kinematic reasoner of Eq. 2, the motion between two pose
// readings, end minus start in the start pose's frame (docs/paper-notes.md). `scalar`: the
// end value b and its change db of a one-field packet.
#ifndef TINYDSM_REASONER_HPP
#define TINYDSM_REASONER_HPP

#include <stdint.h>

#include "sas.hpp"

namespace tinydsm {

/// One execution's motion: Q16.16 mm forward (dx) and left (dy) in the start frame, and
/// Q16.16 degrees counter-clockwise (dpsi) in [-180, 180).
struct Motion {
    int32_t dx;
    int32_t dy;
    int32_t dpsi;
};

/// The motion from `start` to `end`: the difference rotated by -start.psi (q16_rotate_deg),
/// and wrap(end.psi - start.psi). O(1) (24 CORDIC steps). Precondition: both packets
/// pose_in_domain (the model raises otherwise; the agent checks every packet first). Outside
/// it the result is still defined (saturating differences, -INT32_MIN saturated), never UB.
Motion observe(const Pose& start, const Pose& end);

/// A scalar sensor's observation: the end reading b and db = end - start.
struct Scalar {
    int32_t b;
    int32_t db;
};

/// The scalar reasoner (observe_scalar). O(1). Both readings lie in the sensor type's range,
/// within +-2^29 (sas_types.SCALAR_MAX), so db is exact in int32.
inline Scalar observe_scalar(int32_t start, int32_t end) { return Scalar{end, end - start}; }

}  // namespace tinydsm

#endif
