// led.hpp: the LEDs: one PWM output each, its duty held until the LED's next command.
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
// The pins are dsm_firmware.hpp's LEDS; the PWM period is the motors' (pwm.hpp's pwm_top():
// pwm_start's of the real clk_sys and the config's PWM_HZ), so an LED may share a slice with a
// motor.
#ifndef TINYDSM_FIRMWARE_LED_HPP
#define TINYDSM_FIRMWARE_LED_HPP

#include <stdint.h>

#include "pwm.hpp"

namespace tinydsm::firmware {

// Every LED's slice at pwm_start's divider and period, dark.
void leds_init();
// LED k at led_level(duty, pwm_top()) (duty Q16.16, 1 is always on; <= 0 is dark). The
// level holds until the next call: the led type's latch.
void led_set(uint32_t k, int32_t duty);
// Every LED dark.
void leds_off();

}  // namespace tinydsm::firmware

#endif
