// main.cpp: the HIL test firmware: the generated firmware's DSM loop on bare registers.
//
// What the Pico SDK firmware (tinydsm/codegen/firmware/main.cpp) does, with no SDK and no
// ROM call, so the HIL's bridge, pacing, PWM and pin measurement and its lockstep with the
// world and the model run wherever arm-none-eabi-g++ and node are (tinydsm's CI):
//   - the link: the config's UART at its baud, received by interrupt into a ring buffer;
//     read_pose sleeps (WFI) until a byte arrives and gives up after LINK_TIMEOUT_MS;
//   - frames through the generated parser (uart_frame.cpp), poses into the DSM;
//   - the motors: a PWM slice per motor at the config's wrap, a direction pin, each stopped
//     after its tau (the timer's alarm 0 wakes the core);
//   - the log on the link's TX, through the firmware's own log_lines.cpp, which formats every
//     line itself (its puts is linked to __wrap_puts below with --wrap, so newlib's stdio,
//     which allocates, is not).
// The HAL implements the firmware's link.hpp, pwm.hpp's set-up (pwm_start, pwm_top) and
// motors.hpp, so the loop below is main.cpp's.
#include <stdint.h>

#include "tinydsm.h"
#include "dsm_firmware.hpp"
#include "link.hpp"
#include "log_lines.hpp"
#include "motors.hpp"
#include "pwm.hpp"
#include "result.hpp"
#include "uart_frame.hpp"

namespace fw = tinydsm::firmware;

namespace {

// -- registers (RP2040 datasheet chapter 2 and 4) --------------------------------------------
inline volatile uint32_t& reg(uint32_t address) { return *reinterpret_cast<volatile uint32_t*>(address); }

constexpr uint32_t IO_BANK0 = 0x40014000u;       // GPIOn_CTRL at 8n + 4
constexpr uint32_t SIO = 0xd0000000u;            // single-cycle IO
constexpr uint32_t SIO_GPIO_OUT_SET = SIO + 0x14u;
constexpr uint32_t SIO_GPIO_OUT_CLR = SIO + 0x18u;
constexpr uint32_t SIO_GPIO_OE_SET = SIO + 0x24u;
constexpr uint32_t PWM = 0x40050000u;            // slice n at 0x14 n: CSR, DIV, CTR, CC, TOP
constexpr uint32_t TIMER = 0x40054000u;
constexpr uint32_t TIMER_ALARM0 = TIMER + 0x10u;
constexpr uint32_t TIMER_TIMERAWL = TIMER + 0x28u;
constexpr uint32_t TIMER_INTR = TIMER + 0x34u;
constexpr uint32_t TIMER_INTE = TIMER + 0x38u;
constexpr uint32_t NVIC_ISER = 0xe000e100u;
constexpr uint32_t FUNC_UART = 2u;
constexpr uint32_t FUNC_PWM = 4u;
constexpr uint32_t FUNC_SIO = 5u;
constexpr uint32_t CLK_SYS_HZ = 125000000u;  // the RP2040's default, which rp2040js runs at

constexpr uint32_t uart_base() { return fw::LINK_UART == 0u ? 0x40034000u : 0x40038000u; }
constexpr uint32_t UART_DR = 0x00u;
constexpr uint32_t UART_FR = 0x18u;
constexpr uint32_t UART_IBRD = 0x24u;
constexpr uint32_t UART_FBRD = 0x28u;
constexpr uint32_t UART_LCR_H = 0x2cu;
constexpr uint32_t UART_CR = 0x30u;
constexpr uint32_t UART_IMSC = 0x38u;
constexpr uint32_t UART_FR_RXFE = 1u << 4;
constexpr uint32_t UART_FR_TXFF = 1u << 5;

// -- time: the 1 MHz timer, sleeping until alarm 0 -------------------------------------------
uint32_t now_us() { return reg(TIMER_TIMERAWL); }
bool reached(uint32_t deadline) { return static_cast<int32_t>(now_us() - deadline) >= 0; }

// Sleeps until an interrupt: the alarm at ``deadline`` or any other (a received byte).
// The alarm is set a microsecond late: rp2040js truncates its delay to whole microseconds
// from a fractional now, so an alarm at the deadline itself may fire just before it, and the
// core would sleep again with no alarm left.
void sleep_once(uint32_t deadline) {
    reg(TIMER_ALARM0) = deadline + 1u;
    if (!reached(deadline)) {
        __asm__ volatile("wfi");
    }
}

void sleep_until(uint32_t deadline) {
    while (!reached(deadline)) {
        sleep_once(deadline);
    }
}

// -- the link: RX by interrupt into a ring buffer; TX by polling ------------------------------
constexpr uint32_t RING = 256u;  // a power of two
volatile uint8_t ring[RING];
volatile uint32_t ring_head;  // written by the interrupt
volatile uint32_t ring_overruns;
volatile bool listening;      // bytes are kept only while read_pose listens
uint32_t ring_tail;           // read by the loop

void put_char(char c) {
    while ((reg(uart_base() + UART_FR) & UART_FR_TXFF) != 0u) {
    }
    reg(uart_base() + UART_DR) = static_cast<uint8_t>(c);
}

void put_str(const char* s) {
    for (; *s != '\0'; ++s) {
        put_char(*s);
    }
}

uint32_t slice_of(uint32_t pin) { return (pin >> 1) & 7u; }
fw::PwmSetup pwm_kept = {0u, 0u};  // pwm_start's

}  // namespace

// -- the firmware's HAL interfaces (link.hpp, pwm.hpp's set-up, motors.hpp) on bare registers -
namespace tinydsm::firmware {

void link_init() {
    reg(IO_BANK0 + 8u * LINK_TX_PIN + 4u) = FUNC_UART;
    reg(IO_BANK0 + 8u * LINK_RX_PIN + 4u) = FUNC_UART;
    const uint32_t div = 8u * CLK_SYS_HZ / LINK_BAUD;  // 128 x the baud divisor
    reg(uart_base() + UART_IBRD) = div >> 7;
    reg(uart_base() + UART_FBRD) = ((div & 0x7fu) + 1u) / 2u;
    reg(uart_base() + UART_LCR_H) = (3u << 5) | (1u << 4);  // 8N1, FIFOs on
    reg(uart_base() + UART_CR) = (1u << 9) | (1u << 8) | 1u;  // RX, TX, enabled
    reg(uart_base() + UART_IMSC) = 1u << 4;                   // RX interrupt
    reg(NVIC_ISER) = (1u << (20u + LINK_UART)) | 1u;          // the UART's IRQ and TIMER_IRQ_0
    reg(TIMER_INTE) = 1u;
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
    if (ring_tail == ring_head) {
        return false;
    }
    *byte = ring[ring_tail % RING];
    ++ring_tail;
    return true;
}

bool link_ready() { return ring_tail != ring_head; }

uint32_t link_overruns() { return ring_overruns; }

PwmSetup pwm_start(uint32_t clk_hz, uint32_t pwm_hz) {
    pwm_kept = pwm_setup(clk_hz, pwm_hz);
    return pwm_kept;
}

uint32_t pwm_top() { return pwm_kept.top; }

void motors_init() {
    for (const MotorPins& m : MOTORS) {
        const uint32_t slice = PWM + 0x14u * slice_of(m.pwm);
        reg(IO_BANK0 + 8u * m.pwm + 4u) = FUNC_PWM;
        reg(slice + 0x10u) = pwm_kept.top - 1u;  // TOP: the wrap
        reg(slice + 0x04u) = pwm_kept.div << 4;  // DIV, integer
        reg(slice + 0x0cu) = 0u;              // CC
        reg(slice + 0x00u) = 1u;              // CSR: enabled
        reg(IO_BANK0 + 8u * m.dir + 4u) = FUNC_SIO;
        reg(SIO_GPIO_OUT_CLR) = 1u << m.dir;
        reg(SIO_GPIO_OE_SET) = 1u << m.dir;
    }
}

void motor_drive(uint32_t k, int32_t force) {
    const MotorPins& m = MOTORS[k];
    const uint32_t level = duty_level(force, pwm_top());
    if (level != 0u) {  // a stop leaves the direction (codegen/firmware/motors.cpp)
        reg(force < 0 ? SIO_GPIO_OUT_SET : SIO_GPIO_OUT_CLR) = 1u << m.dir;
    }
    volatile uint32_t& cc = reg(PWM + 0x14u * slice_of(m.pwm) + 0x0cu);
    cc = (m.pwm & 1u) != 0u ? (cc & 0xffffu) | (level << 16) : (cc & 0xffff0000u) | level;
}

void motors_stop() {
    for (uint32_t k = 0; k < N_MOTORS; ++k) {
        motor_drive(k, 0);
    }
}

}  // namespace tinydsm::firmware

// The puts of log_lines.cpp: each line and its newline.
extern "C" int __wrap_puts(const char* s) {
    put_str(s);
    put_char('\n');
    return 0;
}

namespace {

// -- the DSM: main.cpp's loop and dsm_io -----------------------------------------------------
dsm_frame_state link_frames;
dsm_step_info step_info;
uint32_t step_now;
fw::StepLine step_line;
fw::LoggedCommand logged[fw::N_ACTUATORS];  // the step's last action, as its act line said
constexpr uint8_t STEP_IO = static_cast<uint8_t>(tinydsm::StepError::IO);

fw::LinkCounters link_counters() {
    return {link_frames.frames_ok, link_frames.frames_bad_crc, link_frames.frames_bad_length,
            link_frames.bytes_skipped, fw::link_overruns()};
}

uint8_t read_pose(void*, dsm_pose* out) {
    fw::link_listen();
    dsm_frame_resync(&link_frames);
    const uint32_t deadline = now_us() + 1000u * fw::LINK_TIMEOUT_MS;
    for (;;) {
        uint8_t byte = 0;
        while (fw::link_pop(&byte)) {
            if (dsm_frame_feed(&link_frames, byte, out) == DSM_FRAME_POSE) {
                fw::link_ignore();
                fw::log_pose(step_now, out->seq);  // which frame this read took, for the host
                return 0;
            }
        }
        if (reached(deadline)) {
            fw::link_ignore();
            return 1;
        }
        sleep_once(deadline);  // a byte's interrupt wakes the core before it
    }
}

uint8_t execute(void*, const dsm_command* all) {
    dsm_command cmd[fw::N_MOTORS] = {};  // the motors' commands of the action (ACTUATORS' motor rows)
    for (uint32_t j = 0; j < fw::N_ACTUATORS; ++j) {
        if (fw::ACTUATORS[j].driver == fw::Driver::MOTOR) {
            cmd[fw::ACTUATORS[j].unit] = all[j];
        }
    }
    for (uint32_t j = 0; j < fw::N_ACTUATORS; ++j) {  // every command; only the motors are driven here
        const bool motor = fw::ACTUATORS[j].driver == fw::Driver::MOTOR;
        logged[j] = {all[j].value, all[j].tau_ms, motor ? fw::duty_level(all[j].value, fw::pwm_top()) : 0u};
    }
    fw::log_act(step_now, step_line.actions++, logged, fw::N_ACTUATORS);
    const uint32_t start = now_us();
    bool running[fw::N_MOTORS];
    for (uint32_t k = 0; k < fw::N_MOTORS; ++k) {
        fw::motor_drive(k, cmd[k].value);
        running[k] = true;
    }
    for (;;) {
        uint32_t next = UINT32_MAX;
        for (uint32_t k = 0; k < fw::N_MOTORS; ++k) {
            if (running[k] && cmd[k].tau_ms < next) {
                next = cmd[k].tau_ms;
            }
        }
        if (next == UINT32_MAX) {
            return 0;
        }
        sleep_until(start + 1000u * next);
        for (uint32_t k = 0; k < fw::N_MOTORS; ++k) {
            if (running[k] && cmd[k].tau_ms <= next) {
                fw::motor_drive(k, 0);
                running[k] = false;
            }
        }
    }
}

[[noreturn]] void halt(uint32_t call, uint8_t code) {
    fw::motors_stop();
    fw::log_error(step_now, call, code);
    for (;;) {
        __asm__ volatile("wfi");
    }
}

}  // namespace

// The DSM image: exactly the memory model's total, in static RAM (the HIL reads it here).
alignas(8) uint8_t dsm_image[fw::IMAGE_BYTES];

extern "C" void hil_uart_irq() {
    while ((reg(uart_base() + UART_FR) & UART_FR_RXFE) == 0u) {
        const uint32_t head = ring_head;
        const uint8_t byte = static_cast<uint8_t>(reg(uart_base() + UART_DR));
        if (!listening) {
            continue;  // a motion's frames are stale: dropped, not overruns
        }
        if (head - ring_tail >= RING) {
            ring_overruns = ring_overruns + 1u;  // the loop is a whole ring behind: drop
            continue;
        }
        ring[head % RING] = byte;
        ring_head = head + 1u;
    }
}

extern "C" void hil_timer_irq() { reg(TIMER_INTR) = 1u; }

int main() {
    fw::link_init();
    const fw::PwmSetup pwm = fw::pwm_start(CLK_SYS_HZ, fw::PWM_HZ);
    fw::log_budget(fw::BUDGET_LINE);
    fw::log_boot(false, CLK_SYS_HZ, pwm.div, pwm.top, fw::LINK_TIMEOUT_MS, fw::WATCHDOG_MS);
    if (pwm.top == 0u) {
        halt(fw::CALL_PWM, 0);
    }
    fw::motors_init();
    dsm_frame_init(&link_frames);
    uint8_t rc = dsm_init(dsm_image, sizeof dsm_image, fw::SEED);
    if (rc != 0) {
        halt(fw::CALL_INIT, rc);
    }
    const dsm_io io = {nullptr, read_pose, nullptr, execute};  // no scalar sensor read here
    for (;;) {
        for (fw::LoggedCommand& c : logged) {
            c = {0, 0u, 0u};
        }
        step_line = fw::StepLine{};
        step_line.cmd = logged;
        step_line.n_cmd = fw::N_ACTUATORS;
        rc = dsm_step(dsm_image, sizeof dsm_image, &io, &step_info);
        if (rc == 0) {
            step_line.step = step_info.step;
            step_line.skill = step_info.selected;
            step_line.f = step_info.f_new;
            step_line.learning = step_info.learning;
            step_line.accepted = step_info.accepted;
            fw::log_step(step_line, link_counters());
            step_now = step_info.step + 1u;
            continue;
        }
        fw::motors_stop();
        if (rc != STEP_IO) {
            halt(fw::CALL_STEP, rc);
        }
        fw::log_timeout(step_now, fw::LINK_TIMEOUT_MS, link_counters());
    }
}
