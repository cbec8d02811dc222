// Snapshots of the image in flash (tinydsm/model/persist.py): the format, the store's geometry, boot
// and save. The flash is read through its XIP mapping and written through callbacks (the
// SDK's flash_range_erase / flash_range_program on the firmware, a simulated chip in the
// tests), one 4 KiB sector or one 256-byte page at a time.
#ifndef TINYDSM_PERSIST_HPP
#define TINYDSM_PERSIST_HPP

#include <stdint.h>

#include "tinydsm.h"

namespace tinydsm::persist {

constexpr uint32_t PAGE = 256;     ///< a program's unit: bits go 1 -> 0 only
constexpr uint32_t SECTOR = 4096;  ///< an erase's unit: every byte to 0xFF

/// The persistence codes of the C API (96..127: their own space, after StepError's; ARGUMENT is
/// StepError's own code, one code for one condition).
enum class [[nodiscard]] PersistError : uint8_t {
    OK = 0,
    FLASH = 96,          ///< a flash callback failed (the power was lost): the call stopped there
    GEOMETRY = 97,       ///< the store is not whole sectors or holds fewer than two erase groups
    IMAGE_REFUSED = 98,  ///< dsm_check_image refuses the image to save: nothing was written
    ARGUMENT = 73,       ///< a null pointer where the API needs an object: StepError's code
    GENERATION = 100,    ///< the generation counter is at 2^32 - 1
};

/// Boot outcomes (tinydsm.model.persist.BOOT_*).
enum class BootOutcome : uint8_t { RESTORED = 0, EMPTY = 1, PLAN_HASH = 2, CORRUPT = 3, IMAGE = 4 };

/// Where the slots are (tinydsm.model.persist.StoreGeometry).
struct Geometry {
    uint32_t offset;
    uint32_t image_bytes;
    uint32_t record_bytes;  ///< header + image
    uint32_t slot_bytes;    ///< the record in pages (in sectors past one sector)
    uint32_t group_bytes;   ///< erased together: a sector, or a large slot's sectors
    uint32_t per_group;
    uint32_t groups;

    uint32_t slots() const { return groups * per_group; }
    uint32_t pages() const { return (record_bytes + PAGE - 1u) / PAGE; }
    uint32_t slot_offset(uint32_t i) const {
        return offset + (i / per_group) * group_bytes + (i % per_group) * slot_bytes;
    }
    bool opens_group(uint32_t i) const { return i % per_group == 0u; }
};

/// The geometry of `sectors` sectors at flash `offset` for images of `image_bytes`; false
/// when the store is misaligned or holds fewer than two erase groups. O(1).
bool geometry(uint32_t offset, uint32_t sectors, uint32_t image_bytes, Geometry& out);

/// CRC-32 of p[0..n) continuing from `crc`, by a 16-entry table (64 bytes of flash). O(n).
uint32_t crc32(const uint8_t* p, uint32_t n, uint32_t crc);

/// The snapshot store on `flash` (tinydsm.model.persist.Store): `boot` finds the newest valid
/// snapshot, `save` writes the next. The flash's store is `geo` and the images are this
/// config's; the store's RAM is the caller's dsm_persist (the newest slot and generation, as
/// the model's Store keeps them, and what the boot restored). The C API checks the pointers,
/// the image size and the geometry before it makes one.
class Store {
public:
    Store(const dsm_flash& flash, const Geometry& geo, dsm_persist& st) : flash_(flash), geo_(geo), st_(st) {}

    /// Scan every slot; the valid snapshot of this plan with the highest generation that the
    /// image check accepts is copied into image[0..geo.image_bytes) (else the image is
    /// untouched: a clean start). st.restored and st.outcome say which; a clean start's reason
    /// is the newest valid snapshot's (PLAN_HASH or IMAGE), else CORRUPT or EMPTY. O(store).
    BootOutcome boot(uint8_t* image);
    /// The slot the next snapshot goes to: after the newest, skipping any that is not blank,
    /// up to the next slot that opens an erase group (never the newest's group).
    uint32_t target() const;
    /// Write `image` as the next generation into target(); then st.newest and st.generation
    /// name it. IMAGE_REFUSED or GENERATION before any write, FLASH when a callback fails.
    PersistError save(const uint8_t* image);

private:
    const uint8_t* slot(uint32_t i) const { return flash_.xip + geo_.slot_offset(i); }
    bool blank(uint32_t i) const;

    const dsm_flash& flash_;
    const Geometry geo_;
    dsm_persist& st_;
};

}  // namespace tinydsm::persist

#endif
