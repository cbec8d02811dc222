// Kinematic reasoner (Sec. IV-B, Eq. 1; tinydsm/reasoner.py): the motion between two pose
// readings, end minus start in the start pose's frame (docs/paper-notes.md).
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

}  // namespace tinydsm

#endif
