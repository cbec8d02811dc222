// motors.hpp: the H-bridges: a PWM pin for the duty and a direction pin per motor.
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
// The pins are dsm_firmware.hpp's MOTORS; the PWM period is pwm.hpp's pwm_top(): pwm_start's
// of the real clk_sys and the config's PWM_HZ, at boot.
#ifndef TINYDSM_FIRMWARE_MOTORS_HPP
#define TINYDSM_FIRMWARE_MOTORS_HPP

#include <stdint.h>

#include "pwm.hpp"

namespace tinydsm::firmware {

// Every motor's slice at pwm_start's divider and period, level 0, direction low.
void motors_init();
// Motor k at duty_level(force, pwm_top()), its direction pin high for a negative force.
void motor_drive(uint32_t k, int32_t force);
// Every motor at level 0.
void motors_stop();

}  // namespace tinydsm::firmware

#endif
