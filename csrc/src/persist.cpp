// The snapshot store, as tinydsm/model/persist.py's Store: the same slots, the same operations in
// the same order, the same bytes.
#include "persist.hpp"

#include <stddef.h>
#include <string.h>

#include "dsm_config.hpp"
#include "dsm_layouts.hpp"
#include "image.hpp"
#include "result.hpp"

namespace tinydsm::persist {

namespace {

using Header = layout::SnapshotHeader;
constexpr uint32_t HEADER_BYTES = sizeof(Header);
constexpr uint32_t CRC_AT = offsetof(Header, crc);

// CRC-32's reflected polynomial 0xEDB88320, four bits at a time.
constexpr uint32_t CRC_NIBBLE[16] = {
    0x00000000u, 0x1DB71064u, 0x3B6E20C8u, 0x26D930ACu, 0x76DC4190u, 0x6B6B51F4u, 0x4DB26158u, 0x5005713Cu,
    0xEDB88320u, 0xF00F9344u, 0xD6D6A3E8u, 0xCB61B38Cu, 0x9B64C2B0u, 0x86D3D2D4u, 0xA00AE278u, 0xBDBDF21Cu,
};

[[nodiscard]] uint8_t code(PersistError e) { return static_cast<uint8_t>(e); }

uint32_t word(const uint8_t* h, uint32_t at) { return load_u32(h + at); }

/// True when the slot at `raw` holds a whole snapshot of `g`'s image size (tinydsm.model.persist.parse).
bool whole(const uint8_t* raw, const Geometry& g) {
    const uint32_t length = word(raw, offsetof(Header, length));
    if (word(raw, offsetof(Header, magic)) != config::SNAPSHOT_MAGIC ||
        word(raw, offsetof(Header, version)) != config::SNAPSHOT_VERSION || length != g.image_bytes ||
        length > g.slot_bytes - HEADER_BYTES) {
        return false;
    }
    return crc32(raw + HEADER_BYTES, length, crc32(raw, CRC_AT, 0)) == word(raw, CRC_AT);
}

bool blank(const uint8_t* p, uint32_t n) {
    for (uint32_t i = 0; i < n; ++i) {
        if (p[i] != 0xFFu) {
            return false;
        }
    }
    return true;
}

bool store_of(const dsm_flash* f, uint32_t image_bytes, Geometry& g) {
    return f != nullptr && f->xip != nullptr && geometry(f->offset, f->sectors, image_bytes, g);
}

// What boot and save check alike once their pointers are valid: the image is the config's
// size and the store's geometry holds. 0, or the code of the first that fails.
[[nodiscard]] uint8_t check_store(const dsm_flash* f, uint32_t image_bytes, Geometry& g) {
    if (image_bytes != tinydsm::config::IMAGE_BYTES) {
        return static_cast<uint8_t>(tinydsm::StepError::IMAGE_SIZE);
    }
    return store_of(f, image_bytes, g) ? 0u : code(PersistError::GEOMETRY);
}

}  // namespace

bool geometry(uint32_t offset, uint32_t sectors, uint32_t image_bytes, Geometry& out) {
    if (offset % SECTOR != 0u || sectors > 0xFFFFFu || image_bytes > 0x0100'0000u) {
        return false;
    }
    const uint32_t record = HEADER_BYTES + image_bytes;
    uint32_t slot, group;
    if (record <= SECTOR) {
        slot = (record + PAGE - 1u) / PAGE * PAGE;
        group = SECTOR;
    } else {
        slot = group = (record + SECTOR - 1u) / SECTOR * SECTOR;
    }
    const uint32_t groups = sectors * SECTOR / group;
    if (groups < 2u) {
        return false;
    }
    out = Geometry{offset, image_bytes, record, slot, group, group / slot, groups};
    return true;
}

uint32_t crc32(const uint8_t* p, uint32_t n, uint32_t crc) {
    crc = ~crc;
    for (uint32_t i = 0; i < n; ++i) {
        crc ^= p[i];
        crc = (crc >> 4) ^ CRC_NIBBLE[crc & 15u];
        crc = (crc >> 4) ^ CRC_NIBBLE[crc & 15u];
    }
    return ~crc;
}

}  // namespace tinydsm::persist

namespace tp = tinydsm::persist;

extern "C" {

uint32_t dsm_crc32(const uint8_t* data, uint32_t n, uint32_t crc) {
    return data == nullptr ? crc : tp::crc32(data, n, crc);
}

uint32_t dsm_persist_slots(const dsm_flash* flash) {
    tp::Geometry g{};
    return tp::store_of(flash, tinydsm::config::IMAGE_BYTES, g) ? g.slots() : 0u;
}

uint8_t dsm_persist_boot(const dsm_flash* flash, uint8_t* image, uint32_t image_bytes, dsm_persist* st) {
    if (flash == nullptr || image == nullptr || st == nullptr) {
        return tp::code(tp::PersistError::ARGUMENT);
    }
    tp::Geometry g{};
    if (const uint8_t e = tp::check_store(flash, image_bytes, g); e != 0u) {
        return e;
    }
    *st = dsm_persist{-1, 0u, -1, 0u, {0u, 0u, 0u}};
    int32_t best = -1;
    uint32_t best_generation = 0;
    bool other_plan = false, refused = false, bad = false;
    for (uint32_t i = 0; i < g.slots(); ++i) {
        const uint8_t* raw = flash->xip + g.slot_offset(i);
        if (!tp::whole(raw, g)) {
            bad = bad || !tp::blank(raw, tp::HEADER_BYTES);
            continue;
        }
        const uint32_t generation = tp::word(raw, offsetof(tp::Header, generation));
        if (st->newest < 0 || generation > st->generation) {
            st->newest = static_cast<int32_t>(i);
            st->generation = generation;
        }
        if (tp::word(raw, offsetof(tp::Header, plan_hash)) != tinydsm::config::PLAN_HASH) {
            other_plan = true;
        } else if (dsm_check_image(raw + tp::HEADER_BYTES, image_bytes) != 0u) {
            refused = true;
        } else if (best < 0 || generation > best_generation) {
            best = static_cast<int32_t>(i);
            best_generation = generation;
        }
    }
    using O = tp::BootOutcome;
    O outcome = other_plan ? O::PLAN_HASH : refused ? O::IMAGE : bad ? O::CORRUPT : O::EMPTY;
    if (best >= 0) {
        memcpy(image, flash->xip + g.slot_offset(static_cast<uint32_t>(best)) + tp::HEADER_BYTES, image_bytes);
        outcome = O::RESTORED;
    }
    st->restored = best;
    st->outcome = static_cast<uint8_t>(outcome);
    return 0;
}

uint8_t dsm_persist_save(const dsm_flash* flash, const uint8_t* image, uint32_t image_bytes, dsm_persist* st) {
    if (flash == nullptr || image == nullptr || st == nullptr || flash->erase == nullptr ||
        flash->program == nullptr) {
        return tp::code(tp::PersistError::ARGUMENT);
    }
    tp::Geometry g{};
    if (const uint8_t e = tp::check_store(flash, image_bytes, g); e != 0u) {
        return e;
    }
    if (dsm_check_image(image, image_bytes) != 0u) {  // a failed step's partial writes never persist
        return tp::code(tp::PersistError::IMAGE_REFUSED);
    }
    if (st->generation == 0xFFFF'FFFFu) {
        return tp::code(tp::PersistError::GENERATION);
    }
    // the slot after the newest; one that is not blank (a cut write) is passed over, up to
    // the next slot that opens an erase group, which is never the newest's group
    const uint32_t n = g.slots();
    uint32_t i = st->newest < 0 || static_cast<uint32_t>(st->newest) >= n ? 0u
                                                                            : (static_cast<uint32_t>(st->newest) + 1u) % n;
    while (!g.opens_group(i) && !tp::blank(flash->xip + g.slot_offset(i), g.slot_bytes)) {
        i = (i + 1u) % n;
    }
    const uint32_t at = g.slot_offset(i);
    if (g.opens_group(i)) {
        for (uint32_t s = 0; s < g.group_bytes; s += tp::SECTOR) {
            if (flash->erase(flash->ctx, at + s) != 0u) {
                return tp::code(tp::PersistError::FLASH);
            }
        }
    }
    const uint32_t generation = st->generation + 1u;
    uint8_t header[tp::HEADER_BYTES];
    tinydsm::store_u32(header + offsetof(tp::Header, magic), tinydsm::config::SNAPSHOT_MAGIC);
    tinydsm::store_u32(header + offsetof(tp::Header, version), tinydsm::config::SNAPSHOT_VERSION);
    tinydsm::store_u32(header + offsetof(tp::Header, plan_hash), tinydsm::config::PLAN_HASH);
    tinydsm::store_u32(header + offsetof(tp::Header, generation), generation);
    tinydsm::store_u32(header + offsetof(tp::Header, length), image_bytes);
    tinydsm::store_u32(header + tp::CRC_AT, tp::crc32(image, image_bytes, tp::crc32(header, tp::CRC_AT, 0)));
    // pages 1 .. n-1, then the header's page 0: a torn write never looks whole
    const uint32_t pages = g.pages();
    uint8_t page[tp::PAGE];
    for (uint32_t k = 1; k <= pages; ++k) {
        const uint32_t p = k % pages;
        for (uint32_t b = 0; b < tp::PAGE; ++b) {
            const uint32_t r = p * tp::PAGE + b;  // the record's byte r
            page[b] = r < tp::HEADER_BYTES ? header[r] : r < g.record_bytes ? image[r - tp::HEADER_BYTES] : 0xFFu;
        }
        if (flash->program(flash->ctx, at + p * tp::PAGE, page) != 0u) {
            return tp::code(tp::PersistError::FLASH);
        }
    }
    st->newest = static_cast<int32_t>(i);
    st->generation = generation;
    return 0;
}

}  // extern "C"
