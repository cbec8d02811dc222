// log_lines.cpp: the firmware's log lines (log_lines.hpp; formats from tinydsm/protocol/log.py).
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
// Every line is formatted by this file's Line, into one static buffer, and written with one
// puts (which adds the newline): each printf call costs about 10 us of the SDK's stdio on the
// target, and the pose, act and step lines are printed at every read, action and step. The
// formatting is this file's own, of %lu, %ld and %s only: newlib's snprintf, which the bare
// test firmware would link (tinydsm/toolchain/testfw/), reaches malloc. A %lu is an unsigned
// 32-bit value and a %ld a signed one, so the text is the same on the Cortex-M0+ and the host.
#include "log_lines.hpp"

#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>

#include "dsm_firmware.hpp"

namespace tinydsm::firmware {

namespace {

long s(int32_t v) { return static_cast<long>(v); }
unsigned long u(uint32_t v) { return static_cast<unsigned long>(v); }

// Every line's format (tinydsm.protocol.log's LineFormat.c_format and STORE_LINES), without
// the newline. The act and step lines in parts (LineFormat.c_formats): the head, one command
// per actuator (its number first), the tail.
constexpr char BOOT[] = "boot watchdog=%lu clk_sys_hz=%lu pwm_div=%lu pwm_top=%lu link_timeout_ms=%lu watchdog_ms=%lu";
constexpr char RESTORED[] = "restored generation %lu from slot %s";
constexpr char CLEAN[] = "clean start: %s";
constexpr char POSE[] = "pose step=%lu seq=%lu";
constexpr char SCALAR[] = "scalar step=%lu sensor=%lu seq=%lu value=%ld";
constexpr char ACT_HEAD[] = "act step=%lu k=%lu";
constexpr char STEP_HEAD[] = "step step=%lu skill=%ld f=%ld learning=%lu accepted=%lu actions=%lu";
constexpr char COMMAND[] = " force%lu=%ld tau%lu=%lu duty%lu=%lu";
constexpr char STEP_TAIL[] = " frames_ok=%lu bad_crc=%lu bad_length=%lu skipped=%lu overruns=%lu";
constexpr char TIMEOUT[] = "timeout step=%lu ms=%lu frames_ok=%lu bad_crc=%lu bad_length=%lu skipped=%lu overruns=%lu";
constexpr char FAILED[] = "error step=%lu call=%lu code=%lu";

// The one reading of a format, for widest and Line::add: the conversion at `p`, 'u' for %lu
// (the next argument an unsigned long), 'd' for %ld (a long), 's' for %s (a C string), or 0
// for a character that is itself.
constexpr char conversion(const char* p) {
    if (p[0] != '%') {
        return '\0';
    }
    if (p[1] == 's') {
        return 's';
    }
    return p[1] == 'l' && (p[2] == 'u' || p[2] == 'd') ? p[2] : '\0';
}

// The characters a conversion takes in its format: %s 2, %lu and %ld 3, a plain character 1.
constexpr size_t spelled(char c) { return c == '\0' ? 1u : c == 's' ? 2u : 3u; }

// The most characters `format` prints: a %lu of a 32-bit value at most 10 digits
// (4294967295), a %ld 11 characters (-2147483648), a %s `text` characters, every other
// character itself.
constexpr size_t widest(const char* format, size_t text = 0u) {
    size_t n = 0;
    while (*format != '\0') {
        const char c = conversion(format);
        n += c == 'u' ? 10u : c == 'd' ? 11u : c == 's' ? text : 1u;
        format += spelled(c);
    }
    return n;
}

// The longest of `n` strings.
constexpr size_t longest(const char* const* texts, size_t n) {
    size_t most = 0;
    for (size_t i = 0; i < n; ++i) {
        size_t len = 0;
        while (texts[i][len] != '\0') {
            ++len;
        }
        most = len > most ? len : most;
    }
    return most;
}

// The longest line of the robot's N_ACTUATORS commands, and its NUL: the step line's.
constexpr size_t LINE_BYTES = widest(STEP_HEAD) + N_ACTUATORS * widest(COMMAND) + widest(STEP_TAIL) + 1u;
constexpr size_t STEP_BOUND = widest(STEP_HEAD) + widest(STEP_TAIL);  // a step line with no command
static_assert(widest(ACT_HEAD) <= STEP_BOUND, "an act line is never longer than a step line");
static_assert(widest(BOOT) <= STEP_BOUND && widest(POSE) <= STEP_BOUND && widest(SCALAR) <= STEP_BOUND &&
                  widest(TIMEOUT) <= STEP_BOUND && widest(FAILED) <= STEP_BOUND,
              "the boot, pose, scalar, timeout and error lines are never longer than a step line");
static_assert(widest(RESTORED, longest(SLOT_NAMES, STORE_SLOTS)) <= STEP_BOUND &&
                  widest(CLEAN, longest(BOOT_REASONS, sizeof BOOT_REASONS / sizeof BOOT_REASONS[0])) <= STEP_BOUND,
              "the store's lines, of the longest slot name and boot reason, are never longer than a step line");

// One line being formatted, in the static buffer (no allocation: a line is written before the
// next begins). A line longer than LINE_BYTES - 1, which only more than N_ACTUATORS commands
// could make, is cut at the buffer's end, never past it.
class Line {
public:
    // `format`'s text, each conversion the next argument (conversion).
    void add(const char* format, ...) {
        va_list args;
        va_start(args, format);
        for (const char* p = format; *p != '\0'; p += spelled(conversion(p))) {
            switch (conversion(p)) {
            case 'u':
                put_digits(va_arg(args, unsigned long));
                break;
            case 'd': {
                const long v = va_arg(args, long);
                if (v < 0) {
                    put('-');
                }
                put_digits(v < 0 ? 0ul - static_cast<unsigned long>(v) : static_cast<unsigned long>(v));
                break;
            }
            case 's':
                for (const char* t = va_arg(args, const char*); *t != '\0'; ++t) {
                    put(*t);
                }
                break;
            default:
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

// The budget line is text the generator wrote (dsm_firmware.hpp), not a format: as it is.
void log_budget(const char* line) { puts(line); }

void log_boot(bool watchdog, uint32_t clk_sys_hz, uint32_t pwm_div, uint32_t pwm_top, uint32_t link_timeout_ms,
              uint32_t watchdog_ms) {
    Line line;
    line.add(BOOT, u(watchdog ? 1u : 0u), u(clk_sys_hz), u(pwm_div), u(pwm_top), u(link_timeout_ms), u(watchdog_ms));
    line.write();
}

void log_restored(uint32_t generation, const char* slot) {
    Line line;
    line.add(RESTORED, u(generation), slot);
    line.write();
}

void log_clean(const char* reason) {
    Line line;
    line.add(CLEAN, reason);
    line.write();
}

void log_pose(uint32_t step, uint32_t seq) {
    Line line;
    line.add(POSE, u(step), u(seq));
    line.write();
}

void log_scalar(uint32_t step, uint32_t sensor, uint32_t seq, int32_t value) {
    Line line;
    line.add(SCALAR, u(step), u(sensor), u(seq), s(value));
    line.write();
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
    Line line;
    line.add(TIMEOUT, u(step), u(ms), u(c.frames_ok), u(c.bad_crc), u(c.bad_length), u(c.skipped), u(c.overruns));
    line.write();
}

void log_error(uint32_t step, uint32_t call, uint32_t code) {
    Line line;
    line.add(FAILED, u(step), u(call), u(code));
    line.write();
}

}  // namespace tinydsm::firmware
