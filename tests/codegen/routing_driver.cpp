// routing_driver.cpp: the firmware's routing (src/actuators.cpp, src/sensors.cpp) on the host,
// over stub drivers that print what they are told, for tests/codegen/test_firmware_routing.py.
//
// Built with a stub "pico/time.h" (absolute times in ms) ahead of the SDK on the include path.
// argv: "act" then value tau_ms per actuator, or "read" then sensor indices.
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "actuators.hpp"
#include "adc.hpp"
#include "dsm_firmware.hpp"
#include "led.hpp"
#include "motors.hpp"
#include "pico/time.h"
#include "sensors.hpp"
#include "wait.hpp"

namespace {
absolute_time_t now_ms = 0;
}

absolute_time_t get_absolute_time() { return now_ms; }
absolute_time_t delayed_by_ms(absolute_time_t t, uint32_t ms) { return t + ms; }

namespace tinydsm::firmware {
void motors_init() {}
void motors_stop() { printf("motors_stop\n"); }
void motor_drive(uint32_t k, int32_t force) { printf("t=%llu motor %lu %ld\n", (unsigned long long)now_ms, (unsigned long)k, (long)force); }
void leds_init() {}
void leds_off() { printf("leds_off\n"); }
void led_set(uint32_t k, int32_t duty) { printf("t=%llu led %lu %ld\n", (unsigned long long)now_ms, (unsigned long)k, (long)duty); }
void sleep_fed_until(absolute_time_t until) {
    if (until > now_ms) {
        now_ms = until;
    }
}
void adc_setup() {}
int32_t adc_read_q16(uint32_t k) { return adc_q16(static_cast<uint16_t>(1000u + k)); }  // ADCS[k] reads 1000 + k counts
}  // namespace tinydsm::firmware

namespace fw = tinydsm::firmware;

int main(int argc, char** argv) {
    if (argc > 1 && strcmp(argv[1], "act") == 0) {
        dsm_command cmd[fw::N_ACTUATORS];
        for (uint32_t k = 0; k < fw::N_ACTUATORS; ++k) {
            cmd[k] = {static_cast<int32_t>(atol(argv[2 + 2 * k])), static_cast<uint32_t>(atol(argv[3 + 2 * k]))};
        }
        fw::actuate(cmd);
        printf("done t=%llu\n", (unsigned long long)now_ms);
        return 0;
    }
    for (int i = 2; i < argc; ++i) {
        dsm_scalar s = {-1, 0};
        const uint8_t rc = fw::read_scalar(nullptr, static_cast<uint8_t>(atoi(argv[i])), &s);
        printf("read %s rc=%u value=%ld seq=%lu\n", argv[i], rc, (long)s.value, (unsigned long)s.seq);
    }
    return 0;
}
