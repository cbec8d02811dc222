// wait.hpp: waiting sleeps: the core waits in WFI, and the watchdog is fed while it does.
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
// A motion or a silent link is a long wait, and the core sleeps through it (the robot runs
// on a small battery). Each sleep ends at the next interrupt or at most WATCHDOG_MS / 4
// later, so a wait feeds the watchdog and only a loop that hangs outside a wait is reset.
#ifndef TINYDSM_FIRMWARE_WAIT_HPP
#define TINYDSM_FIRMWARE_WAIT_HPP

#include "pico/time.h"

namespace tinydsm::firmware {

// Feed the watchdog, then sleep until an interrupt, `until` or the next feed, whichever is
// first; return at once if ready() (may be null) already holds. Interrupts are masked
// between the check and the WFI, so a byte arriving in between still wakes it.
void doze_until(absolute_time_t until, bool (*ready)());
// Sleep until `until`, feeding the watchdog.
void sleep_fed_until(absolute_time_t until);

}  // namespace tinydsm::firmware

#endif
