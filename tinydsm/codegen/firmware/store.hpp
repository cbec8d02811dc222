// store.hpp: the snapshot store in the board's flash (docs/persistence.md).
//
// Part of the tinydsm firmware, copied into the project by `tinydsm generate`; do not edit.
// The runtime's dsm_persist_boot / dsm_persist_save (csrc/include/tinydsm.h) do the format and the
// slots; this file gives them the flash: read through XIP, erased and programmed with the
// SDK's flash_range_erase / flash_range_program inside flash_safe_execute (interrupts off,
// the other core parked), one sector or one page per call.
#ifndef TINYDSM_FIRMWARE_STORE_HPP
#define TINYDSM_FIRMWARE_STORE_HPP

#include <stdint.h>

#include "tinydsm.h"

namespace tinydsm::firmware {

// The flash offset where the firmware's image ends (the linker's __flash_binary_end).
uint32_t firmware_end();

// Whether the store's sectors lie past the firmware (firmware_end() <= PERSIST_OFFSET).
bool store_clear_of_firmware();

// The newest valid snapshot into image (else the image is untouched and *st says why).
uint8_t store_boot(uint8_t* image, uint32_t image_bytes, dsm_persist* st);

// The generation of the snapshot the boot restored (st->restored >= 0), from its header.
uint32_t restored_generation(const dsm_persist& st);

// The image as the next snapshot (the runtime refuses one dsm_check_image refuses).
uint8_t store_save(const uint8_t* image, uint32_t image_bytes, dsm_persist* st);

// The snapshot policy (tinydsm.persist.SnapshotPolicy): count one successful step; true
// when a snapshot is due, after a step with a learning event or PERSIST_EVERY_STEPS steps.
bool snapshot_due(const dsm_step_info& info);
void snapshot_saved();

}  // namespace tinydsm::firmware

#endif
