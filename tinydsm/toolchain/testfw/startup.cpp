// startup.cpp: the vector table and reset of the HIL test firmware (no SDK, no ROM calls).
//
// rp2040js starts the image at its reset vector: SP and PC from this table at the flash base
// (the image has no boot2 and needs no bootrom). The reset points VTOR at the table, copies
// .data, zeroes .bss and runs main(); the two interrupts the firmware uses (the link's UART,
// the timer's alarm 0) have their handlers, every other exception stops at a breakpoint.
#include <stdint.h>

extern "C" {

extern uint32_t __StackTop;
extern uint32_t __data_start__;
extern uint32_t __data_end__;
extern const uint32_t __data_source__;
extern uint32_t __bss_start__;
extern uint32_t __bss_end__;

int main();
void hil_uart_irq();
void hil_timer_irq();
[[noreturn]] void Reset_Handler();

using Handler = void (*)();
constexpr uint32_t N_VECTORS = 16u + 26u;  // the M0+'s exceptions and the RP2040's 26 IRQs
constexpr uint32_t IRQ_TIMER_0 = 0u;
constexpr uint32_t IRQ_UART0 = 20u;
constexpr uint32_t IRQ_UART1 = 21u;
constexpr uint32_t SCB_VTOR = 0xe000ed08u;

struct VectorTable {
    const void* sp;
    Handler vectors[N_VECTORS - 1];
};

void hil_unexpected() {
    for (;;) {
        __asm__ volatile("bkpt #1");
    }
}

constexpr VectorTable make_table() {
    VectorTable t{&__StackTop, {}};
    for (uint32_t i = 0; i < N_VECTORS - 1; ++i) {
        t.vectors[i] = hil_unexpected;
    }
    t.vectors[0] = Reset_Handler;
    t.vectors[15 + IRQ_TIMER_0] = hil_timer_irq;
    t.vectors[15 + IRQ_UART0] = hil_uart_irq;
    t.vectors[15 + IRQ_UART1] = hil_uart_irq;
    return t;
}

__attribute__((section(".vectors"), used)) const VectorTable hil_vectors = make_table();

// Word loops through volatile pointers, so -Os does not turn them into memcpy/memset calls.
void Reset_Handler() {
    // exceptions are taken through VTOR, which is 0 (the ROM's table) out of reset
    *reinterpret_cast<volatile uint32_t*>(SCB_VTOR) = reinterpret_cast<uintptr_t>(&hil_vectors);
    const volatile uint32_t* src = &__data_source__;
    for (volatile uint32_t* dst = &__data_start__; dst < &__data_end__; ++dst, ++src) {
        *dst = *src;
    }
    for (volatile uint32_t* dst = &__bss_start__; dst < &__bss_end__; ++dst) {
        *dst = 0;
    }
    main();
    for (;;) {
        __asm__ volatile("bkpt #0");
    }
}

}  // extern "C"
