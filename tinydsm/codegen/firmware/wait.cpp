// wait.cpp: waiting sleeps (wait.hpp).
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
#include "wait.hpp"

#include "dsm_firmware.hpp"
#include "hardware/sync.h"
#include "hardware/watchdog.h"

namespace tinydsm::firmware {

namespace {

constexpr uint32_t FEED_MS = WATCHDOG_MS / 4u;
static_assert(FEED_MS > 0u, "the watchdog is fed four times per timeout");

// The alarm's interrupt is what wakes the core; it has nothing else to do.
int64_t on_wake(alarm_id_t, void*) { return 0; }

}  // namespace

void doze_until(absolute_time_t until, bool (*ready)()) {
    watchdog_update();
    absolute_time_t wake = make_timeout_time_ms(FEED_MS);
    if (absolute_time_diff_us(until, wake) > 0) {
        wake = until;
    }
    const alarm_id_t alarm = add_alarm_at(wake, on_wake, nullptr, false);
    if (alarm <= 0) {
        return;  // already past (0), or no alarm slot: the caller looks again
    }
    const uint32_t saved = save_and_disable_interrupts();
    if ((ready == nullptr || !ready()) && !time_reached(wake)) {
        __wfi();  // a masked interrupt still ends it; its handler runs on the restore
    }
    restore_interrupts(saved);
    cancel_alarm(alarm);
}

void sleep_fed_until(absolute_time_t until) {
    while (!time_reached(until)) {
        doze_until(until, nullptr);
    }
}

}  // namespace tinydsm::firmware
