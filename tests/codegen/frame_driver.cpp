// A host driver of the generated firmware's HAL-free parts (src/uart_frame.cpp, pwm.hpp,
// src/log_lines.cpp), two ways:
// - a program: with no argument it feeds stdin to dsm_frame_feed byte by byte and prints
//   each result but MORE, then the counters; `layout` prints the parser's constants and
//   state layout; `log` prints one line of each log function for fixed values; `widest` the
//   act and step lines of the robot's N_ACTUATORS commands with every field at its widest,
//   then a step line of two commands more than the log's buffer is sized for;
// - a shared library (-DFRAME_DRIVER_LIBRARY, loaded with cffi): frame_driver_feed parses a
//   whole stream in one call, frame_driver_pwm gives pwm_setup and duty_level.
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "dsm_firmware.hpp"
#include "log_lines.hpp"
#include "pwm.hpp"
#include "uart_frame.hpp"

namespace fw = tinydsm::firmware;

extern "C" {

// One result of a stream: the result code and, for a pose, the packet.
struct frame_event {
    uint32_t result;
    int32_t x, y, psi;
    uint32_t seq;
};

// Feeds data[0, n) to a fresh parser; writes at most cap events (every result but MORE) and
// the four counters; returns the number of events.
uint32_t frame_driver_feed(const uint8_t* data, uint32_t n, frame_event* events, uint32_t cap, uint32_t* counters) {
    dsm_frame_state state;
    dsm_frame_init(&state);
    dsm_pose pose = {0, 0, 0, 0};
    uint32_t count = 0;
    for (uint32_t i = 0; i < n; ++i) {
        const uint8_t result = dsm_frame_feed(&state, data[i], &pose);
        if (result != DSM_FRAME_MORE && count < cap) {
            events[count++] = {result, pose.x, pose.y, pose.psi, pose.seq};
        }
    }
    counters[0] = state.frames_ok;
    counters[1] = state.frames_bad_crc;
    counters[2] = state.frames_bad_length;
    counters[3] = state.bytes_skipped;
    return count;
}

// pwm_setup(clk_hz, pwm_hz) into out[0], out[1] (div, top), and duty_level(force, top).
uint32_t frame_driver_pwm(uint32_t clk_hz, uint32_t pwm_hz, int32_t force, uint32_t top, uint32_t* out) {
    const fw::PwmSetup setup = fw::pwm_setup(clk_hz, pwm_hz);
    out[0] = setup.div;
    out[1] = setup.top;
    return fw::duty_level(force, top);
}

// led_level(duty, top).
uint32_t frame_driver_led(int32_t duty, uint32_t top) { return fw::led_level(duty, top); }

}  // extern "C"

#ifndef FRAME_DRIVER_LIBRARY

namespace {

void print_layout() {
    printf("layout delimiter=%u payload=%u coded_bytes=%u bytes=%lu results=%u,%u,%u,%u,%u size=%lu",
           static_cast<unsigned>(DSM_FRAME_DELIMITER), static_cast<unsigned>(DSM_FRAME_PAYLOAD),
           static_cast<unsigned>(DSM_FRAME_CODED), static_cast<unsigned long>(DSM_FRAME_BYTES),
           static_cast<unsigned>(DSM_FRAME_MORE), static_cast<unsigned>(DSM_FRAME_POSE),
           static_cast<unsigned>(DSM_FRAME_BAD_CRC), static_cast<unsigned>(DSM_FRAME_BAD_LENGTH),
           static_cast<unsigned>(DSM_FRAME_ARGUMENT), static_cast<unsigned long>(sizeof(dsm_frame_state)));
    printf(" frames_ok=%lu frames_bad_crc=%lu frames_bad_length=%lu bytes_skipped=%lu count=%lu coded=%lu/%lu\n",
           static_cast<unsigned long>(offsetof(dsm_frame_state, frames_ok)),
           static_cast<unsigned long>(offsetof(dsm_frame_state, frames_bad_crc)),
           static_cast<unsigned long>(offsetof(dsm_frame_state, frames_bad_length)),
           static_cast<unsigned long>(offsetof(dsm_frame_state, bytes_skipped)),
           static_cast<unsigned long>(offsetof(dsm_frame_state, count)),
           static_cast<unsigned long>(offsetof(dsm_frame_state, coded)),
           static_cast<unsigned long>(sizeof(dsm_frame_state::coded)));
}

// Every log line once, each field a distinct value (the test knows them: 1000 * line + k).
void print_log() {
    fw::log_budget("tinydsm probe: DSM image 1 B = Agent 1 (budget 2 B, policy compact)");
    fw::log_boot(true, 1001u, 1002u, 1003u, 1004u, 1005u);
    const fw::LoggedCommand cmd[3] = {{-2002, 2003u, 2004u}, {2005, 2006u, 2007u}, {-2008, 2009u, 2010u}};
    fw::log_act(2000u, 2001u, cmd, 3u);
    const fw::LoggedCommand last[2] = {{-3006, 3007u, 3008u}, {3009, 3010u, 3011u}};
    const fw::StepLine line = {3000u, -3001, -3002, 3003u, 3004u, 3005u, last, 2u};
    const fw::LinkCounters counters = {4000u, 4001u, 4002u, 4003u, 4004u};
    fw::log_step(line, counters);
    fw::log_timeout(5000u, 5001u, counters);
    fw::log_error(6000u, 6001u, 6002u);
    fw::log_pose(7000u, 7001u);
    const fw::LoggedCommand none[1] = {{0, 0u, 0u}};
    fw::log_step(fw::StepLine{0xFFFFFFFFu, -0x7FFFFFFF - 1, 0x7FFFFFFF, 0u, 0u, 0u, none, 1u},
                 fw::LinkCounters{0u, 0u, 0u, 0u, 0xFFFFFFFFu});
    fw::log_scalar(8000u, 8001u, 8002u, -8003);
    fw::log_restored(9000u, "B2");
    fw::log_clean("no snapshot in flash");
}

// The longest lines the robot's log can print: every unsigned field 2^32 - 1, every signed one
// -2^31; then a step line of N_ACTUATORS + 2 commands, longer than the buffer's bound: cut, not
// overrun.
void print_widest() {
    constexpr uint32_t U = 0xFFFFFFFFu;
    constexpr int32_t S = -0x7FFFFFFF - 1;
    fw::LoggedCommand cmd[fw::N_ACTUATORS + 2];
    for (fw::LoggedCommand& c : cmd) {
        c = {S, U, U};
    }
    const fw::LinkCounters counters = {U, U, U, U, U};
    fw::log_act(U, U, cmd, fw::N_ACTUATORS);
    fw::log_step(fw::StepLine{U, S, S, U, U, U, cmd, fw::N_ACTUATORS}, counters);
    fw::log_step(fw::StepLine{U, S, S, U, U, U, cmd, fw::N_ACTUATORS + 2u}, counters);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc > 1 && strcmp(argv[1], "layout") == 0) {
        print_layout();
        return 0;
    }
    if (argc > 1 && strcmp(argv[1], "log") == 0) {
        print_log();
        return 0;
    }
    if (argc > 1 && strcmp(argv[1], "widest") == 0) {
        print_widest();
        return 0;
    }
    dsm_frame_state state;
    dsm_frame_init(&state);
    dsm_pose pose = {0, 0, 0, 0};
    int c;
    while ((c = getchar()) != EOF) {
        const uint8_t result = dsm_frame_feed(&state, static_cast<uint8_t>(c), &pose);
        if (result == DSM_FRAME_POSE) {
            printf("pose %ld %ld %ld %lu\n", static_cast<long>(pose.x), static_cast<long>(pose.y),
                   static_cast<long>(pose.psi), static_cast<unsigned long>(pose.seq));
        } else if (result != DSM_FRAME_MORE) {
            printf("drop %u\n", static_cast<unsigned>(result));
        }
    }
    printf("counters %lu %lu %lu %lu\n", static_cast<unsigned long>(state.frames_ok),
           static_cast<unsigned long>(state.frames_bad_crc), static_cast<unsigned long>(state.frames_bad_length),
           static_cast<unsigned long>(state.bytes_skipped));
    return dsm_frame_feed(nullptr, 0, &pose) == DSM_FRAME_ARGUMENT ? 0 : 1;
}

#endif
