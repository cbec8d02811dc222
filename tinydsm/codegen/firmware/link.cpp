// link.cpp: the pose link's UART and its receive ring (link.hpp).
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
#include "link.hpp"

#include "dsm_firmware.hpp"
#include "hardware/gpio.h"
#include "hardware/irq.h"
#include "hardware/uart.h"

namespace tinydsm::firmware {

namespace {

// A power of two, room for a dozen frames: the loop drains it between a step's reads.
constexpr uint32_t RING_BYTES = 256u;
static_assert((RING_BYTES & (RING_BYTES - 1u)) == 0u, "a power of two: the indices wrap freely");

uint8_t ring[RING_BYTES];
volatile uint32_t ring_head;  // bytes ever written: the interrupt's
volatile uint32_t ring_tail;  // bytes ever read: the thread's
volatile uint32_t overruns;
volatile bool listening;      // the thread's: keep the bytes, or drop them

uart_inst_t* link_uart() { return uart_get_instance(LINK_UART); }

// RX and RX-timeout interrupt: drain the FIFO into the ring.
void on_link_rx() {
    uart_hw_t* hw = uart_get_hw(link_uart());
    while ((hw->fr & UART_UARTFR_RXFE_BITS) == 0u) {
        const uint32_t dr = hw->dr;  // the byte and its error flags
        if (!listening) {
            continue;
        }
        if ((dr & UART_UARTDR_OE_BITS) != 0u) {
            ++overruns;  // the FIFO was full: bytes before this one were lost
        }
        const uint32_t head = ring_head;
        if (head - ring_tail == RING_BYTES) {
            ++overruns;
            continue;
        }
        ring[head & (RING_BYTES - 1u)] = static_cast<uint8_t>(dr & 0xFFu);
        ring_head = head + 1u;
    }
}

}  // namespace

void link_init() {
    uart_inst_t* uart = link_uart();
    uart_init(uart, LINK_BAUD);
    uart_set_format(uart, 8, 1, UART_PARITY_NONE);
    uart_set_fifo_enabled(uart, true);
    gpio_set_function(LINK_TX_PIN, UART_FUNCSEL_NUM(uart, LINK_TX_PIN));
    gpio_set_function(LINK_RX_PIN, UART_FUNCSEL_NUM(uart, LINK_RX_PIN));
    const uint irq = UART_IRQ_NUM(uart);
    irq_set_exclusive_handler(irq, on_link_rx);
    irq_set_enabled(irq, true);
    uart_set_irqs_enabled(uart, true, false);  // RX at 1/8 full, and the RX timeout for the rest
}

void link_listen() {
    ring_tail = ring_head;
    listening = true;
}

void link_ignore() {
    listening = false;
    ring_tail = ring_head;
}

bool link_pop(uint8_t* byte) {
    const uint32_t tail = ring_tail;
    if (tail == ring_head) {
        return false;
    }
    *byte = ring[tail & (RING_BYTES - 1u)];
    ring_tail = tail + 1u;
    return true;
}

bool link_ready() { return ring_tail != ring_head; }

uint32_t link_overruns() { return overruns; }

}  // namespace tinydsm::firmware
