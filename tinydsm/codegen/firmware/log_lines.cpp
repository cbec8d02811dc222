// log_lines.cpp: the firmware's log lines (log_lines.hpp; formats from tinydsm/protocol/log.py).
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
// Every value is cast to long or unsigned long for %ld / %lu, so the same format strings
// print the same text on the Cortex-M0+ (32-bit long) and the host.
#include "log_lines.hpp"

#include <stdio.h>

namespace tinydsm::firmware {

namespace {

long s(int32_t v) { return static_cast<long>(v); }
unsigned long u(uint32_t v) { return static_cast<unsigned long>(v); }

// The lines' group: one command per actuator, numbered from 0.
void log_commands(const LoggedCommand* cmd, uint32_t n) {
    for (uint32_t k = 0; k < n; ++k) {
        printf(" force%lu=%ld tau%lu=%lu duty%lu=%lu", u(k), s(cmd[k].force), u(k), u(cmd[k].tau_ms), u(k),
               u(cmd[k].duty));
    }
}

}  // namespace

void log_budget(const char* line) { printf("%s\n", line); }

void log_boot(bool watchdog, uint32_t clk_sys_hz, uint32_t pwm_div, uint32_t pwm_top, uint32_t link_timeout_ms,
              uint32_t watchdog_ms) {
    printf("boot watchdog=%lu clk_sys_hz=%lu pwm_div=%lu pwm_top=%lu link_timeout_ms=%lu watchdog_ms=%lu\n",
           u(watchdog ? 1u : 0u), u(clk_sys_hz), u(pwm_div), u(pwm_top), u(link_timeout_ms), u(watchdog_ms));
}

void log_restored(uint32_t generation, const char* slot) {
    printf("restored generation %lu from slot %s\n", u(generation), slot);
}

void log_clean(const char* reason) { printf("clean start: %s\n", reason); }

void log_pose(uint32_t step, uint32_t seq) { printf("pose step=%lu seq=%lu\n", u(step), u(seq)); }

void log_scalar(uint32_t step, uint32_t sensor, uint32_t seq, int32_t value) {
    printf("scalar step=%lu sensor=%lu seq=%lu value=%ld\n", u(step), u(sensor), u(seq), s(value));
}

void log_act(uint32_t step, uint32_t k, const LoggedCommand* cmd, uint32_t n) {
    printf("act step=%lu k=%lu", u(step), u(k));
    log_commands(cmd, n);
    printf("\n");
}

void log_step(const StepLine& l, const LinkCounters& c) {
    printf("step step=%lu skill=%ld f=%ld learning=%lu accepted=%lu actions=%lu", u(l.step), s(l.skill), s(l.f),
           u(l.learning), u(l.accepted), u(l.actions));
    log_commands(l.cmd, l.n_cmd);
    printf(" frames_ok=%lu bad_crc=%lu bad_length=%lu skipped=%lu overruns=%lu\n", u(c.frames_ok), u(c.bad_crc),
           u(c.bad_length), u(c.skipped), u(c.overruns));
}

void log_timeout(uint32_t step, uint32_t ms, const LinkCounters& c) {
    printf("timeout step=%lu ms=%lu frames_ok=%lu bad_crc=%lu bad_length=%lu skipped=%lu overruns=%lu\n", u(step),
           u(ms), u(c.frames_ok), u(c.bad_crc), u(c.bad_length), u(c.skipped), u(c.overruns));
}

void log_error(uint32_t step, uint32_t call, uint32_t code) {
    printf("error step=%lu call=%lu code=%lu\n", u(step), u(call), u(code));
}

}  // namespace tinydsm::firmware
