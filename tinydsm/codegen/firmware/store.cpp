// store.cpp: the snapshot store in the board's flash (store.hpp).
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
#include "store.hpp"

#include <stddef.h>
#include <string.h>

#include "dsm_config.hpp"
#include "dsm_layouts.hpp"
#include "dsm_firmware.hpp"
#include "hardware/flash.h"
#include "hardware/regs/addressmap.h"
#include "pico/error.h"
#include "pico/flash.h"
#include "persist.hpp"

extern "C" char __flash_binary_end;  // the linker script's: the end of the firmware in XIP

namespace tinydsm::firmware {

namespace cfg = tinydsm::config;

static_assert(cfg::PERSIST_OFFSET % FLASH_SECTOR_SIZE == 0u, "the store starts at a sector");
static_assert(cfg::PERSIST_OFFSET + cfg::PERSIST_SECTORS * FLASH_SECTOR_SIZE <= PICO_FLASH_SIZE_BYTES,
              "the store ends inside the board's flash");

namespace {

// flash_safe_execute's wait to park the other core and its own lockout, ms
constexpr uint32_t SAFE_TIMEOUT_MS = 100u;

struct FlashOp {
    uint32_t offset;
    const uint8_t* page;  // nullptr: erase the sector at offset
};

// Runs with interrupts off; flash_range_* are RAM functions that leave XIP on again.
void flash_op(void* arg) {
    const FlashOp* op = static_cast<const FlashOp*>(arg);
    if (op->page == nullptr) {
        flash_range_erase(op->offset, FLASH_SECTOR_SIZE);
    } else {
        flash_range_program(op->offset, op->page, FLASH_PAGE_SIZE);
    }
}

uint8_t erase(void*, uint32_t offset) {
    FlashOp op{offset, nullptr};
    return flash_safe_execute(flash_op, &op, SAFE_TIMEOUT_MS) == PICO_OK ? 0u : 1u;
}

uint8_t program(void*, uint32_t offset, const uint8_t* page) {
    FlashOp op{offset, page};
    return flash_safe_execute(flash_op, &op, SAFE_TIMEOUT_MS) == PICO_OK ? 0u : 1u;
}

const dsm_flash flash = {nullptr, reinterpret_cast<const uint8_t*>(XIP_BASE), cfg::PERSIST_OFFSET,
                         cfg::PERSIST_SECTORS, erase, program};

uint32_t steps_since = 0u;

}  // namespace

uint32_t firmware_end() {
    return static_cast<uint32_t>(reinterpret_cast<uintptr_t>(&__flash_binary_end) - XIP_BASE);
}

bool store_clear_of_firmware() { return firmware_end() <= cfg::PERSIST_OFFSET; }

uint8_t store_boot(uint8_t* image, uint32_t image_bytes, dsm_persist* st) {
    return dsm_persist_boot(&flash, image, image_bytes, st);
}

uint32_t restored_generation(const dsm_persist& st) {
    tinydsm::persist::Geometry g{};
    if (st.restored < 0 ||
        !tinydsm::persist::geometry(cfg::PERSIST_OFFSET, cfg::PERSIST_SECTORS, cfg::IMAGE_BYTES, g)) {
        return 0u;
    }
    uint32_t generation = 0;
    const uint8_t* header = flash.xip + g.slot_offset(static_cast<uint32_t>(st.restored));
    memcpy(&generation, header + offsetof(tinydsm::layout::SnapshotHeader, generation), sizeof generation);
    return generation;
}

uint8_t store_save(const uint8_t* image, uint32_t image_bytes, dsm_persist* st) {
    return dsm_persist_save(&flash, image, image_bytes, st);
}

bool snapshot_due(const dsm_step_info& info) {
    ++steps_since;
    bool learning = false;
    const uint32_t stored = info.n_events < DSM_MAX_EVENTS ? info.n_events : DSM_MAX_EVENTS;
    for (uint32_t i = 0; i < stored; ++i) {
        learning = learning || (SNAPSHOT_EVENTS & (1u << info.events[i].code)) != 0u;
    }
    return steps_since >= cfg::PERSIST_EVERY_STEPS || learning;
}

void snapshot_saved() { steps_since = 0u; }

}  // namespace tinydsm::firmware
