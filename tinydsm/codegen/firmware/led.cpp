// led.cpp: the LEDs (led.hpp).
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
#include "led.hpp"

#include "dsm_firmware.hpp"
#include "hardware/pwm.h"

namespace tinydsm::firmware {

void leds_init() {
    for (const LedPins& led : LEDS) {
        pwm_output_init(led.pwm);
    }
}

void led_set(uint32_t k, int32_t duty) {
    pwm_set_gpio_level(LEDS[k].pwm, static_cast<uint16_t>(led_level(duty, pwm_top())));
}

void leds_off() {
    for (const LedPins& led : LEDS) {
        pwm_set_gpio_level(led.pwm, 0);
    }
}

}  // namespace tinydsm::firmware
