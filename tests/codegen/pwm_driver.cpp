// pwm_driver.cpp: the firmware's PWM set-up and drivers (src/pwm.cpp, motors.cpp, led.cpp) on
// the host, over a stub SDK (hardware/gpio.h, hardware/pwm.h) whose calls
// print what the registers are told, for tests/codegen/test_firmware_pwm.py.
//
// argv: clk_hz, then values: each value drives motor 0 and LED 0 before pwm_start and after it
// (at clk_hz and the config's PWM_HZ), every output set up in between.
#include <stdio.h>
#include <stdlib.h>

#include "dsm_firmware.hpp"
#include "hardware/pwm.h"
#include "led.hpp"
#include "motors.hpp"
#include "pwm.hpp"

void gpio_set_function(uint gpio, gpio_function fn) { printf("function %u %d\n", gpio, static_cast<int>(fn)); }
void gpio_init(uint) {}
void gpio_set_dir(uint, bool) {}
void gpio_put(uint gpio, bool value) { printf("dir %u %d\n", gpio, value ? 1 : 0); }
void pwm_set_clkdiv_int_frac(uint slice, uint8_t integer, uint8_t fract) {
    printf("div %u %u %u\n", slice, integer, fract);
}
void pwm_set_wrap(uint slice, uint16_t wrap) { printf("wrap %u %u\n", slice, wrap); }
void pwm_set_gpio_level(uint gpio, uint16_t level) { printf("level %u %u\n", gpio, level); }
void pwm_set_enabled(uint slice, bool on) { printf("enabled %u %d\n", slice, on ? 1 : 0); }

namespace fw = tinydsm::firmware;

namespace {

void drive(int argc, char** argv) {
    for (int i = 2; i < argc; ++i) {
        const int32_t v = static_cast<int32_t>(atol(argv[i]));
        printf("drive %ld\n", static_cast<long>(v));
        fw::motor_drive(0, v);
        fw::led_set(0, v);
    }
}

}  // namespace

int main(int argc, char** argv) {
    drive(argc, argv);
    const fw::PwmSetup setup = fw::pwm_start(static_cast<uint32_t>(strtoul(argv[1], nullptr, 10)), fw::PWM_HZ);
    printf("start %lu %lu top=%lu\n", static_cast<unsigned long>(setup.div), static_cast<unsigned long>(setup.top),
           static_cast<unsigned long>(fw::pwm_top()));
    fw::motors_init();  // what actuators_init does
    fw::leds_init();
    drive(argc, argv);
    return 0;
}
