// pwm.hpp: the PWM period from the real clock, a motor force's and an LED duty's level, the
// one set-up every PWM output runs at, and one output's set-up.
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
// The integers are tinydsm/protocol/pwm.py's (pwm_setup, duty_level, led_level), checked on the host by
// tests/codegen/test_generate_frame.py. No HAL here: the firmware passes clock_get_hz(clk_sys),
// and pwm_start, pwm_top and pwm_output_init are pwm.cpp's (the SDK's hardware_pwm), which the
// host never links.
#ifndef TINYDSM_FIRMWARE_PWM_HPP
#define TINYDSM_FIRMWARE_PWM_HPP

#include <stdint.h>

namespace tinydsm::firmware {

// A slice counts 0..top - 1 at clk_sys / div; the output is high while the count is below
// the level, so a level of top is always high.
struct PwmSetup {
    uint32_t div;  // integer clock divider, 1..255 (0: the frequency is out of reach)
    uint32_t top;  // the period in divided counts, 2..65535 (the wrap register is top - 1)
};

constexpr uint32_t PWM_TOP_MAX = 65535u;  // a 16-bit level register: a level of top (always high) fits
constexpr uint32_t PWM_DIV_MAX = 255u;    // the divider's 8-bit integer part

// The smallest integer divider whose period fits the counter, for the most duty steps; top
// rounded. {0, 0} when the hardware cannot make pwm_hz at clk_hz. O(1).
constexpr PwmSetup pwm_setup(uint32_t clk_hz, uint32_t pwm_hz) {
    if (clk_hz == 0u || pwm_hz == 0u) {
        return {0u, 0u};
    }
    const uint32_t period = clk_hz / pwm_hz + (clk_hz % pwm_hz >= pwm_hz - pwm_hz / 2u ? 1u : 0u);
    uint32_t div = period / PWM_TOP_MAX + (period % PWM_TOP_MAX != 0u ? 1u : 0u);
    div = div == 0u ? 1u : div;
    uint32_t top = (period + div / 2u) / div;
    top = top > PWM_TOP_MAX ? PWM_TOP_MAX : top;
    return div > PWM_DIV_MAX || top < 2u ? PwmSetup{0u, 0u} : PwmSetup{div, top};
}

// The PWM level of a Q16.16 force: |force| of top, truncated; |force| >= 1 is top. O(1).
constexpr uint32_t duty_level(int32_t force, uint32_t top) {
    const uint32_t magnitude = force < 0 ? 0u - static_cast<uint32_t>(force) : static_cast<uint32_t>(force);
    return magnitude >= 0x10000u ? top : (magnitude * top) >> 16;
}

// The PWM level of an LED's Q16.16 duty: duty_level of a positive duty, dark at <= 0 (an LED
// has no direction pin). O(1).
constexpr uint32_t led_level(int32_t duty, uint32_t top) { return duty > 0 ? duty_level(duty, top) : 0u; }

// The set-up of every PWM output, made once at boot: pwm_setup(clk_hz, pwm_hz), kept and
// returned. The one home of the period: the motors' and LEDs' levels (motors.cpp, led.cpp) and
// the log's (main.cpp) are all of pwm_top(), so a driver cannot drive another period than the
// boot line reports. pwm.cpp.
PwmSetup pwm_start(uint32_t clk_hz, uint32_t pwm_hz);
// The kept set-up's period: the level of an always-high output; 0 before pwm_start (every
// level then 0). pwm.cpp.
uint32_t pwm_top();
// GPIO `gpio` as a PWM output at the kept set-up's divider and period, level 0, its slice
// running: what every motor's and LED's pin needs (motors.cpp, led.cpp). pwm.cpp.
void pwm_output_init(uint32_t gpio);

static_assert(pwm_setup(125000000u, 20000u).div == 1u && pwm_setup(125000000u, 20000u).top == 6250u,
              "20 kHz at the RP2040's default 125 MHz: 6,250 steps");
static_assert(duty_level(0x8000, 6250u) == 3125u && duty_level(-0x7FFFFFFF - 1, 6250u) == 6250u,
              "half duty at 0.5, saturation beyond 1");
static_assert(led_level(0x8000, 6250u) == 3125u && led_level(-0x8000, 6250u) == 0u, "an LED is dark at a duty <= 0");

}  // namespace tinydsm::firmware

#endif
