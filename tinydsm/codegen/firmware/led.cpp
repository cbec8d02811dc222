// led.cpp: the LEDs (led.hpp).
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
#include "led.hpp"

#include "dsm_firmware.hpp"
#include "hardware/gpio.h"
#include "hardware/pwm.h"

namespace tinydsm::firmware {

namespace {

uint32_t pwm_top = 1u;

}  // namespace

void leds_init(const PwmSetup& setup) {
    pwm_top = setup.top;
    for (const LedPins& led : LEDS) {
        gpio_set_function(led.pwm, GPIO_FUNC_PWM);
        // GPIO 0..29 (the config checks; dsm_firmware.hpp asserts): the mask says so to the
        // compiler, which otherwise sees the RP2350's slices 8..11 and warns
        const uint slice = pwm_gpio_to_slice_num(led.pwm & 31u);
        pwm_set_clkdiv_int_frac(slice, static_cast<uint8_t>(setup.div), 0);
        pwm_set_wrap(slice, static_cast<uint16_t>(setup.top - 1u));
        pwm_set_gpio_level(led.pwm, 0);
        pwm_set_enabled(slice, true);
    }
}

void led_set(uint32_t k, int32_t duty) {
    pwm_set_gpio_level(LEDS[k].pwm, static_cast<uint16_t>(led_level(duty, pwm_top)));
}

void leds_off() {
    for (const LedPins& led : LEDS) {
        pwm_set_gpio_level(led.pwm, 0);
    }
}

}  // namespace tinydsm::firmware
