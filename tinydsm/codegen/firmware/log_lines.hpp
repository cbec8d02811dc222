// log_lines.hpp: the firmware's log lines, one function per line.
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
// The formats are tinydsm/protocol/log.py's (LINES, c_format): a tag, then name=value integers in
// a fixed order. tests/codegen/test_generate_frame.py compiles this file on the host and
// parses what it prints with that module. No HAL: the lines go to stdio, wherever the
// firmware's [firmware] log points it.
#ifndef TINYDSM_FIRMWARE_LOG_LINES_HPP
#define TINYDSM_FIRMWARE_LOG_LINES_HPP

#include <stdint.h>

namespace tinydsm::firmware {

// One actuator's command as the log reports it: its dsm_command plus the PWM level its driver
// drove (the act and step lines' force<k> tau<k> duty<k>, one per [sas] actuator).
struct LoggedCommand {
    int32_t force;   // dsm_command.value, Q16.16: a motor's force, an LED's duty
    uint32_t tau_ms;
    uint32_t duty;   // the PWM level: duty_level(value, top); 0 for an actuator with no driver
};

// The link's counters: the frame parser's and the receive ring's overruns.
struct LinkCounters {
    uint32_t frames_ok;
    uint32_t bad_crc;
    uint32_t bad_length;
    uint32_t skipped;
    uint32_t overruns;
};

// What one finished step did (dsm_step_info) and its last action.
struct StepLine {
    uint32_t step;
    int32_t skill;
    int32_t f;
    uint32_t learning;
    uint32_t accepted;
    uint32_t actions;
    const LoggedCommand* cmd;  // the last action's commands, n_cmd of them (none: 0 each)
    uint32_t n_cmd;
};

// The error line's `call` (tinydsm.protocol.log.CALLS).
constexpr uint32_t CALL_INIT = 1u;
constexpr uint32_t CALL_STEP = 2u;
constexpr uint32_t CALL_PWM = 3u;  // pwm_setup: PWM_HZ is out of reach at this clk_sys
constexpr uint32_t CALL_STORE_CHECK = 4u;  // the store overlaps the firmware (code: its end, KiB)
constexpr uint32_t CALL_PERSIST_BOOT = 5u;
constexpr uint32_t CALL_PERSIST_SAVE = 6u;

void log_budget(const char* line);
void log_boot(bool watchdog, uint32_t clk_sys_hz, uint32_t pwm_div, uint32_t pwm_top, uint32_t link_timeout_ms,
              uint32_t watchdog_ms);
void log_restored(uint32_t generation, const char* slot);
void log_clean(const char* reason);
void log_pose(uint32_t step, uint32_t seq);
void log_scalar(uint32_t step, uint32_t sensor, uint32_t seq, int32_t value);
// Every line is formatted into one buffer sized for the step line of dsm_firmware.hpp's
// N_ACTUATORS commands and written at once: n (s.n_cmd) at most N_ACTUATORS, or the line is cut.
void log_act(uint32_t step, uint32_t k, const LoggedCommand* cmd, uint32_t n);
void log_step(const StepLine& s, const LinkCounters& c);
void log_timeout(uint32_t step, uint32_t ms, const LinkCounters& c);
void log_error(uint32_t step, uint32_t call, uint32_t code);

}  // namespace tinydsm::firmware

#endif
