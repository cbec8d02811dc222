// link.hpp: the pose link's UART, owned by the firmware: its receive side by interrupt.
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
// The UART, its pins and baud are dsm_firmware.hpp's LINK_* (the config's [pins]). The RX
// interrupt drains the 32-byte hardware FIFO at once, so it never overruns while the core
// sleeps or drives the motors. While the firmware listens (read_pose), it keeps the bytes
// in a ring buffer for the loop to pop; otherwise (during a motion) it drops them: they
// would be stale by the next read.
#ifndef TINYDSM_FIRMWARE_LINK_HPP
#define TINYDSM_FIRMWARE_LINK_HPP

#include <stdint.h>

namespace tinydsm::firmware {

// uart_init on LINK_UART at LINK_BAUD, 8N1, its TX and RX pins, the RX interrupt on.
void link_init();
// Drop every byte received so far and keep those that arrive from now on.
void link_listen();
// Drop the bytes that arrive from now on (and those not yet popped).
void link_ignore();
// The oldest received byte into *byte; false when none is waiting. Thread only.
bool link_pop(uint8_t* byte);
// A byte is waiting.
bool link_ready();
// Bytes lost while listening: the hardware FIFO overran (its OE flag), or the ring was full.
uint32_t link_overruns();

}  // namespace tinydsm::firmware

#endif
