// pwm.cpp: the PWM set-up every output runs at, and one output's set-up (pwm.hpp), shared by
// the motors and the LEDs.
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
#include "pwm.hpp"

#include "hardware/gpio.h"
#include "hardware/pwm.h"

namespace tinydsm::firmware {

namespace {

PwmSetup kept = {0u, 0u};  // pwm_start's

}  // namespace

PwmSetup pwm_start(uint32_t clk_hz, uint32_t pwm_hz) {
    kept = pwm_setup(clk_hz, pwm_hz);
    return kept;
}

uint32_t pwm_top() { return kept.top; }

void pwm_output_init(uint32_t gpio) {
    gpio_set_function(gpio, GPIO_FUNC_PWM);
    // GPIO 0..29 (the config checks; dsm_firmware.hpp asserts): the mask says so to the
    // compiler, which otherwise sees the RP2350's slices 8..11 and warns
    const uint slice = pwm_gpio_to_slice_num(gpio & 31u);
    pwm_set_clkdiv_int_frac(slice, static_cast<uint8_t>(kept.div), 0);
    pwm_set_wrap(slice, static_cast<uint16_t>(kept.top - 1u));
    pwm_set_gpio_level(gpio, 0);
    pwm_set_enabled(slice, true);
}

}  // namespace tinydsm::firmware
