// log_lines.cpp: the firmware's log lines (log_lines.hpp; formats from tinydsm/protocol/log.py).
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
// Every value is cast to long or unsigned long for %ld / %lu, so the same format strings
// print the same text on the Cortex-M0+ (32-bit long) and the host.
//
// The act and step lines (a group of fields per actuator) are formatted into one static
// buffer and written with one puts: each printf call costs about 10 us of the SDK's stdio on
// the target, and these lines are printed at every action and step. The formatting is this
// file's own, of %lu and %ld only: newlib's snprintf, which the bare test firmware would link
// (tinydsm/toolchain/testfw/), reaches malloc.
#include "log_lines.hpp"

#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>

#include "dsm_firmware.hpp"

namespace tinydsm::firmware {

namespace {

long s(int32_t v) { return static_cast<long>(v); }
unsigned long u(uint32_t v) { return static_cast<unsigned long>(v); }

// The act and step lines in parts (tinydsm.protocol.log's LineFormat.c_formats): the head, one
// command per actuator (its number first), the tail. puts adds the newline.
constexpr char ACT_HEAD[] = "act step=%lu k=%lu";
constexpr char STEP_HEAD[] = "step step=%lu skill=%ld f=%ld learning=%lu accepted=%lu actions=%lu";
constexpr char COMMAND[] = " force%lu=%ld tau%lu=%lu duty%lu=%lu";
constexpr char STEP_TAIL[] = " frames_ok=%lu bad_crc=%lu bad_length=%lu skipped=%lu overruns=%lu";

// The most characters `format` prints: a %lu of a 32-bit value at most 10 digits
// (4294967295), a %ld 11 characters (-2147483648), every other character itself.
constexpr size_t widest(const char* format) {
    size_t n = 0;
    while (*format != '\0') {
        if (format[0] == '%' && format[1] == 'l' && (format[2] == 'u' || format[2] == 'd')) {
            n += format[2] == 'u' ? 10u : 11u;
            format += 3;
        } else {
            ++n;
            ++format;
        }
    }
    return n;
}

// The longest act or step line of the robot's N_ACTUATORS commands, and its NUL: the step
// line's (an act line's head is shorter than a step line's head and tail).
constexpr size_t LINE_BYTES = widest(STEP_HEAD) + N_ACTUATORS * widest(COMMAND) + widest(STEP_TAIL) + 1u;
static_assert(widest(ACT_HEAD) <= widest(STEP_HEAD) + widest(STEP_TAIL),
              "an act line is never longer than a step line");

// One line being formatted, in the static buffer (no allocation: a line is written before the
// next begins). A line longer than LINE_BYTES - 1, which only more than N_ACTUATORS commands
// could make, is cut at the buffer's end, never past it.
class Line {
public:
    // `format`'s text, each %lu the next argument (unsigned long), each %ld the next (long).
    void add(const char* format, ...) {
        va_list args;
        va_start(args, format);
        for (const char* p = format; *p != '\0'; ++p) {
            if (p[0] == '%' && p[1] == 'l' && p[2] == 'u') {
                put_digits(va_arg(args, unsigned long));
                p += 2;
            } else if (p[0] == '%' && p[1] == 'l' && p[2] == 'd') {
                const long v = va_arg(args, long);
                if (v < 0) {
                    put('-');
                }
                put_digits(v < 0 ? 0ul - static_cast<unsigned long>(v) : static_cast<unsigned long>(v));
                p += 2;
            } else {
                put(*p);
            }
        }
        va_end(args);
    }

    // The line and its newline, written at once.
    void write() {
        text_[end_] = '\0';
        puts(text_);
    }

private:
    void put(char c) {
        if (end_ + 1u < LINE_BYTES) {
            text_[end_++] = c;
        }
    }

    void put_digits(unsigned long v) {
        char digits[20];  // unsigned long's decimal digits, least significant first
        size_t n = 0;
        do {
            digits[n++] = static_cast<char>('0' + v % 10u);
            v /= 10u;
        } while (v != 0u);
        while (n > 0u) {
            put(digits[--n]);
        }
    }

    static char text_[LINE_BYTES];
    size_t end_ = 0;
};

char Line::text_[LINE_BYTES];

// The lines' group: one command per actuator, numbered from 0.
void add_commands(Line& line, const LoggedCommand* cmd, uint32_t n) {
    for (uint32_t k = 0; k < n; ++k) {
        line.add(COMMAND, u(k), s(cmd[k].force), u(k), u(cmd[k].tau_ms), u(k), u(cmd[k].duty));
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
    Line line;
    line.add(ACT_HEAD, u(step), u(k));
    add_commands(line, cmd, n);
    line.write();
}

void log_step(const StepLine& l, const LinkCounters& c) {
    Line line;
    line.add(STEP_HEAD, u(l.step), s(l.skill), s(l.f), u(l.learning), u(l.accepted), u(l.actions));
    add_commands(line, l.cmd, l.n_cmd);
    line.add(STEP_TAIL, u(c.frames_ok), u(c.bad_crc), u(c.bad_length), u(c.skipped), u(c.overruns));
    line.write();
}

void log_timeout(uint32_t step, uint32_t ms, const LinkCounters& c) {
    printf("timeout step=%lu ms=%lu frames_ok=%lu bad_crc=%lu bad_length=%lu skipped=%lu overruns=%lu\n", u(step),
           u(ms), u(c.frames_ok), u(c.bad_crc), u(c.bad_length), u(c.skipped), u(c.overruns));
}

void log_error(uint32_t step, uint32_t call, uint32_t code) {
    printf("error step=%lu call=%lu code=%lu\n", u(step), u(call), u(code));
}

}  // namespace tinydsm::firmware
