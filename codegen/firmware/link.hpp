// link.hpp: the pose link's UART, owned by the firmware: its receive side by interrupt.
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
// The UART, its pins and baud are dsm_firmware.hpp's LINK_* (the config's [pins]). The RX
// interrupt moves every received byte into a ring buffer, so the 32-byte hardware FIFO
// never fills while the core sleeps or drives the motors; the loop pops the bytes.
#ifndef TINYDSM_FIRMWARE_LINK_HPP
#define TINYDSM_FIRMWARE_LINK_HPP

#include <stdint.h>

namespace tinydsm::firmware {

// uart_init on LINK_UART at LINK_BAUD, 8N1, its TX and RX pins, the RX interrupt on.
void link_init();
// Drop every byte received so far (what arrived during a motion is stale).
void link_discard();
// The oldest received byte into *byte; false when none is waiting. Thread only.
bool link_pop(uint8_t* byte);
// A byte is waiting.
bool link_ready();
// Bytes lost: the hardware FIFO overran (its OE flag), or the ring was full.
uint32_t link_overruns();

}  // namespace tinydsm::firmware

#endif
