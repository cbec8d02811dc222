// Sensor and Actuator Space (Sec. III-A-1, Sec. IV-A; tinydsm/sas.py): integers only cross
// between the world and the DSM: a pose packet in, motor commands out.
#ifndef TINYDSM_SAS_HPP
#define TINYDSM_SAS_HPP

#include <stdint.h>

#include "tinydsm/fixed.hpp"

namespace tinydsm {

/// Full-scale motor force, Q16.16 (1.0 = full PWM duty).
constexpr int32_t FORCE_MAX = Q16_ONE;
/// Longest motor activation a command may ask for, in ms.
constexpr uint32_t TAU_MAX_MS = 8000;
/// Largest |x|, |y| of a pose packet: just under 8,192 mm in Q16.16 (2^29 - 1), where the
/// reasoner is exact (docs/fixed-point.md, "Pose packets").
constexpr int32_t POSE_XY_MAX = (1 << 29) - 1;
/// Heading range of a pose packet, Q16.16 degrees: [-180, 180).
constexpr int32_t PSI_MIN = -DEG_180;
constexpr int32_t PSI_MAX = DEG_180 - 1;

/// One camera reading as the robot receives it (Q16.16 mm, mm, degrees; the wire's types).
struct Pose {
    int32_t x;
    int32_t y;
    int32_t psi;
    uint32_t seq;
};

/// c_m(t, f, tau): force f (Q16.16 in [-1, 1]) applied for tau ms (0..TAU_MAX_MS).
struct MotorCommand {
    int32_t force;
    uint32_t tau_ms;
};

/// One element of a skill's action sequence A: the commands of both motors, started together.
struct Action {
    MotorCommand motor[2];
};

/// True when the reasoner may use `p`: |x|, |y| <= POSE_XY_MAX and psi in [-180, 180) (seq
/// is a uint32 by its type). O(1). Pure, never fails.
inline bool pose_in_domain(const Pose& p) {
    return -POSE_XY_MAX <= p.x && p.x <= POSE_XY_MAX && -POSE_XY_MAX <= p.y && p.y <= POSE_XY_MAX &&
           PSI_MIN <= p.psi && p.psi <= PSI_MAX;
}

}  // namespace tinydsm

#endif
