// actuators.hpp: an action's commands, each routed to its actuator's driver.
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
// Command k of an action is the k-th [sas] actuator's: dsm_firmware.hpp's ACTUATORS[k] names
// its driver (a motor's H-bridge, motors.hpp; an LED's PWM, led.hpp) and its index there.
#ifndef TINYDSM_FIRMWARE_ACTUATORS_HPP
#define TINYDSM_FIRMWARE_ACTUATORS_HPP

#include <stdint.h>

#include "tinydsm.h"

namespace tinydsm::firmware {

// Every motor and LED set up at pwm_start's divider and period (pwm.hpp), at rest.
void actuators_init();
// Starts every command together, then waits out the action: a motor runs at its force for its
// tau_ms and then rests (the motor type's pulse); an LED takes its duty and keeps it until its
// next command (the led type's latch). Returns after the longest tau_ms, sleeping meanwhile.
void actuate(const dsm_command* cmd);
// Every motor at rest and every LED dark.
void actuators_stop();

}  // namespace tinydsm::firmware

#endif
