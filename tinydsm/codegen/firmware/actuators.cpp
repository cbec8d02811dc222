// actuators.cpp: an action's commands routed to the drivers (actuators.hpp).
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
#include "actuators.hpp"

#include "dsm_firmware.hpp"
#include "led.hpp"
#include "motors.hpp"
#include "pico/time.h"
#include "wait.hpp"

namespace tinydsm::firmware {

void actuators_init() {
    motors_init();
    leds_init();
}

void actuate(const dsm_command* cmd) {
    const absolute_time_t start = get_absolute_time();
    uint32_t longest = 0;
    bool running[N_ACTUATORS];  // the motors still to stop
    for (uint32_t k = 0; k < N_ACTUATORS; ++k) {
        const ActuatorRoute r = ACTUATORS[k];
        if (r.driver == Driver::MOTOR) {
            motor_drive(r.unit, cmd[k].value);
        } else if (r.driver == Driver::LED) {
            led_set(r.unit, cmd[k].value);
        }
        running[k] = r.driver == Driver::MOTOR;
        longest = cmd[k].tau_ms > longest ? cmd[k].tau_ms : longest;
    }
    for (;;) {
        uint32_t next = longest;  // the earliest motor stop still to come, or the action's end
        for (uint32_t k = 0; k < N_ACTUATORS; ++k) {
            if (running[k] && cmd[k].tau_ms < next) {
                next = cmd[k].tau_ms;
            }
        }
        sleep_fed_until(delayed_by_ms(start, next));
        for (uint32_t k = 0; k < N_ACTUATORS; ++k) {
            if (running[k] && cmd[k].tau_ms <= next) {
                motor_drive(ACTUATORS[k].unit, 0);
                running[k] = false;
            }
        }
        if (next == longest) {  // every tau is at most the longest: every motor is at rest
            return;
        }
    }
}

void actuators_stop() {
    motors_stop();
    leds_off();
}

}  // namespace tinydsm::firmware
