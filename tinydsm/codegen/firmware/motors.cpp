// motors.cpp: the H-bridges (motors.hpp).
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
#include "motors.hpp"

#include "dsm_firmware.hpp"
#include "hardware/gpio.h"
#include "hardware/pwm.h"

namespace tinydsm::firmware {

void motors_init() {
    for (const MotorPins& m : MOTORS) {
        pwm_output_init(m.pwm);
        gpio_init(m.dir);
        gpio_set_dir(m.dir, GPIO_OUT);
        gpio_put(m.dir, false);
    }
}

// A slice takes a new level only at its next wrap, so the direction pin changes only while
// the level is already 0: a start sets the direction, then the level; a stop sets the level
// to 0 and leaves the direction, so the slice's last pulse is not driven the other way.
void motor_drive(uint32_t k, int32_t force) {
    if (k < N_MOTORS) {
        const uint32_t level = duty_level(force, pwm_top());
        if (level != 0u) {
            gpio_put(MOTORS[k].dir, force < 0);
        }
        pwm_set_gpio_level(MOTORS[k].pwm, static_cast<uint16_t>(level));
    }
}

void motors_stop() {
    for (uint32_t k = 0; k < N_MOTORS; ++k) {
        motor_drive(k, 0);
    }
}

}  // namespace tinydsm::firmware
