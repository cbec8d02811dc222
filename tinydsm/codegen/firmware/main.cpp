// main.cpp: the firmware's DSM loop and its dsm_io: the pose link in, the actuators out.
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
// Everything that varies per robot is in generated/dsm_firmware.hpp. The DSM runs through
// the same dsm_io as on the host (csrc/include/tinydsm.h): read_pose sleeps until a good frame
// arrives on the link, or gives up after LINK_TIMEOUT_MS; execute routes each command to its
// actuator's driver (actuators.hpp: motors for their tau, LEDs latched); a scalar sensor's
// reading is sensors.hpp's read_scalar (the ADC), logged. The log (tinydsm/protocol/log.py's
// lines) goes where the config's [firmware] log says: USB, the link's TX, or nowhere. Each
// read and action is logged for the host: the pose's seq, the scalar's packet, the commands.
// A hardware watchdog resets a loop that hangs. At
// boot the flash store (store.hpp) restores the newest valid snapshot of the image, and
// between steps, with the motors off, a snapshot is written as the policy says.
#include <stdint.h>

#include <array>

#include "tinydsm.h"
#include "dsm_firmware.hpp"
#include "hardware/clocks.h"
#include "hardware/sync.h"
#include "hardware/uart.h"
#include "hardware/watchdog.h"
#include "actuators.hpp"
#include "link.hpp"
#include "log_lines.hpp"
#include "motors.hpp"
#include "pico/stdio.h"
#include "pico/time.h"
#include "pwm.hpp"
#include "store.hpp"
#include "persist.hpp"
#include "result.hpp"
#include "sensors.hpp"
#include "uart_frame.hpp"
#include "wait.hpp"
#if LIB_PICO_STDIO_UART
#include "pico/stdio_uart.h"
#endif
#if LIB_PICO_STDIO_USB
#include "pico/stdio_usb.h"
#endif

namespace fw = tinydsm::firmware;

namespace {

// The DSM image: exactly the memory model's total (tinydsm budget), in static RAM.
alignas(8) uint8_t dsm_image[fw::IMAGE_BYTES];
dsm_frame_state link_frames;
dsm_step_info step_info;
dsm_persist store;
uint32_t step_now;                // the step in progress: the last finished one's + 1
fw::StepLine step_line;           // the step in progress: its actions so far, its last
std::array<fw::LoggedCommand, fw::N_ACTUATORS> logged;  // its last action, as its act line said
constexpr uint8_t STEP_IO = static_cast<uint8_t>(tinydsm::StepError::IO);

fw::LinkCounters link_counters() {
    return {link_frames.frames_ok, link_frames.frames_bad_crc, link_frames.frames_bad_length,
            link_frames.bytes_skipped, fw::link_overruns()};
}

// The log's stdio: USB, or the link's TX (the link owns the UART: stdio takes no pins and
// never reads RX), or none ([firmware] log; CMakeLists.txt links the one it needs).
void log_init() {
#if LIB_PICO_STDIO_USB
    stdio_usb_init();
#elif LIB_PICO_STDIO_UART
    stdio_uart_init_full(uart_get_instance(fw::LINK_UART), fw::LINK_BAUD, -1, -1);
#endif
}

// -- the dsm_io callbacks -------------------------------------------------------------------

// A pose sent after the call: what arrived before (during a motion) is stale, dropped by
// the link while it was not listening.
// Bad frames are counted and dropped; the frame taken is logged (its seq). Sleeps between bytes; 1 (the step then ends with the
// runtime's IO code) when no good frame arrived within LINK_TIMEOUT_MS.
uint8_t read_pose(void*, dsm_pose* out) {
    fw::link_listen();
    dsm_frame_resync(&link_frames);
    const absolute_time_t deadline = make_timeout_time_ms(fw::LINK_TIMEOUT_MS);
    for (;;) {
        uint8_t byte = 0;
        while (fw::link_pop(&byte)) {
            if (dsm_frame_feed(&link_frames, byte, out) == DSM_FRAME_POSE) {
                fw::link_ignore();
                fw::log_pose(step_now, out->seq);  // which frame this read took, for the host
                return 0;
            }
        }
        if (time_reached(deadline)) {
            fw::link_ignore();
            return 1;
        }
        fw::doze_until(deadline, fw::link_ready);
    }
}

// Logs the action, one command per actuator with the PWM level its driver drives, then drives
// every actuator (actuators.hpp): the motors for their tau_ms, the LEDs latched at their duty;
// returns when the action's longest tau is over.
uint8_t execute(void*, const dsm_command* cmd) {
    for (uint32_t k = 0; k < fw::N_ACTUATORS; ++k) {
        const fw::Driver d = fw::ACTUATORS[k].driver;  // an actuator with no driver drives no level
        const uint32_t level = d == fw::Driver::MOTOR ? fw::duty_level(cmd[k].value, fw::pwm_top())
                               : d == fw::Driver::LED ? fw::led_level(cmd[k].value, fw::pwm_top()) : 0u;
        logged[k] = {cmd[k].value, cmd[k].tau_ms, level};
    }
    fw::log_act(step_now, step_line.actions++, logged.data(), fw::N_ACTUATORS);
    fw::actuate(cmd);
    return 0;
}

// dsm_io's read_scalar: the sensor's reading (sensors.hpp: the ADC), logged as it returns,
// its seq and value: the packet the step took, for the host.
uint8_t read_scalar(void* ctx, uint8_t sensor, dsm_scalar* out) {
    const uint8_t rc = fw::read_scalar(ctx, sensor, out);
    if (rc == 0) {
        fw::log_scalar(step_now, sensor, out->seq, out->value);
    }
    return rc;
}

// A new step's line: no action yet (its commands all 0 until the first).
void begin_step() {
    logged = {};
    step_line = fw::StepLine{};
    step_line.cmd = logged.data();
    step_line.n_cmd = fw::N_ACTUATORS;
}

// A runtime call failed for good: motors and LEDs off, the error line, no more resets; sleep.
[[noreturn]] void halt(uint32_t call, uint32_t code) {
    fw::actuators_stop();
    fw::log_error(step_now, call, code);
    watchdog_disable();
    for (;;) {
        __wfi();
    }
}

}  // namespace

int main() {
    // The watchdog of watchdog_enable caused this boot (its magic in scratch[4]; plain
    // watchdog_caused_reboot would also say so after a picotool or bootrom reboot). Read
    // before the watchdog is enabled again.
    const bool watchdog_reset = watchdog_enable_caused_reboot();
    log_init();
    fw::link_init();
    const uint32_t clk_sys_hz = clock_get_hz(clk_sys);
    const fw::PwmSetup pwm = fw::pwm_start(clk_sys_hz, fw::PWM_HZ);  // every motor's and LED's
    fw::log_budget(fw::BUDGET_LINE);
    fw::log_boot(watchdog_reset, clk_sys_hz, pwm.div, pwm.top, fw::LINK_TIMEOUT_MS, fw::WATCHDOG_MS);
    if (pwm.top == 0u) {
        halt(fw::CALL_PWM, 0);
    }
    fw::actuators_init();
    fw::sensors_init();
    dsm_frame_init(&link_frames);
    uint8_t rc = dsm_init(dsm_image, sizeof dsm_image, fw::SEED);
    if (rc != 0) {
        halt(fw::CALL_INIT, rc);
    }
    // the store must lie past the firmware: the linker knows where the firmware ends
    if (!fw::store_clear_of_firmware()) {
        halt(fw::CALL_STORE_CHECK, fw::firmware_end() >> 10);
    }
    rc = fw::store_boot(dsm_image, sizeof dsm_image, &store);
    if (rc != 0) {
        halt(fw::CALL_PERSIST_BOOT, rc);
    }
    if (store.restored >= 0) {
        fw::log_restored(fw::restored_generation(store), fw::SLOT_NAMES[store.restored]);
    } else {
        fw::log_clean(fw::BOOT_REASONS[store.outcome]);
    }
    watchdog_enable(fw::WATCHDOG_MS, true);
    const dsm_io io = {nullptr, read_pose, read_scalar, execute};
    for (;;) {
        watchdog_update();
#ifdef TINYDSM_HANG_AT_STEP
        // a test build only (cmake -DTINYDSM_HANG_AT_STEP=N): hang before step N, so the
        // watchdog's reset and the next boot's report can be shown
        if (step_now == TINYDSM_HANG_AT_STEP) {
            for (;;) {
                __asm volatile("" ::: "memory");  // a side effect: the compiler keeps the loop
            }
        }
#endif
        begin_step();
        rc = dsm_step(dsm_image, sizeof dsm_image, &io, &step_info);
        if (rc == 0) {
            step_line.step = step_info.step;
            step_line.skill = step_info.selected;
            step_line.f = step_info.f_new;
            step_line.learning = step_info.learning;
            step_line.accepted = step_info.accepted;
            fw::log_step(step_line, link_counters());
            step_now = step_info.step + 1u;
            if (fw::snapshot_due(step_info)) {
                // between steps, the motors off: interrupts stay off for each sector erase
                // (about 45 ms) and page program (0.4 ms); a refused image is not written
                fw::motors_stop();
                watchdog_update();
                rc = fw::store_save(dsm_image, sizeof dsm_image, &store);
                if (rc != 0 && rc != static_cast<uint8_t>(tinydsm::persist::PersistError::IMAGE_REFUSED)) {
                    halt(fw::CALL_PERSIST_SAVE, rc);
                }
                fw::snapshot_saved();
            }
            continue;
        }
        fw::motors_stop();
        if (rc != STEP_IO) {
            halt(fw::CALL_STEP, rc);
        }
        // the link went silent: the motors are stopped, say so, and try the step again
        fw::log_timeout(step_now, fw::LINK_TIMEOUT_MS, link_counters());
    }
}
