// The snapshot store, as tinydsm/model/persist.py's Store: the same slots, the same operations in
// the same order, the same bytes. The C API's dsm_persist_* below check their arguments and
// run the Store.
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

}  // namespace

uint32_t crc32(const uint8_t* p, uint32_t n, uint32_t crc) {
    crc = ~crc;
    for (uint32_t i = 0; i < n; ++i) {
        crc ^= p[i];
        crc = (crc >> 4) ^ CRC_NIBBLE[crc & 15u];
        crc = (crc >> 4) ^ CRC_NIBBLE[crc & 15u];
    }
    return ~crc;
}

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

namespace {

/// The header of a snapshot of image[0..image_bytes) as `generation` (tinydsm.model.persist.encode;
/// the image follows it in the slot, and save's pages read it where it is).
void encode(uint8_t* header, const uint8_t* image, uint32_t image_bytes, uint32_t generation) {
    store_u32(header + offsetof(Header, magic), config::SNAPSHOT_MAGIC);
    store_u32(header + offsetof(Header, version), config::SNAPSHOT_VERSION);
    store_u32(header + offsetof(Header, plan_hash), config::PLAN_HASH);
    store_u32(header + offsetof(Header, generation), generation);
    store_u32(header + offsetof(Header, length), image_bytes);
    store_u32(header + CRC_AT, crc32(image, image_bytes, crc32(header, CRC_AT, 0)));
}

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

/// True when p[0..n) is all 0xFF, as an erase leaves it.
bool erased(const uint8_t* p, uint32_t n) {
    for (uint32_t i = 0; i < n; ++i) {
        if (p[i] != 0xFFu) {
            return false;
        }
    }
    return true;
}

}  // namespace

BootOutcome Store::boot(uint8_t* image) {
    st_ = dsm_persist{-1, 0u, -1, 0u, {0u, 0u, 0u}};
    using O = BootOutcome;
    int32_t best = -1;
    uint32_t best_generation = 0;
    O newest_verdict = O::EMPTY;
    bool bad = false;
    for (uint32_t i = 0; i < geo_.slots(); ++i) {
        const uint8_t* raw = slot(i);
        if (!whole(raw, geo_)) {
            bad = bad || !erased(raw, HEADER_BYTES);
            continue;
        }
        const uint32_t generation = word(raw, offsetof(Header, generation));
        const O verdict = word(raw, offsetof(Header, plan_hash)) != config::PLAN_HASH ? O::PLAN_HASH
                          : dsm_check_image(raw + HEADER_BYTES, geo_.image_bytes) != 0u ? O::IMAGE
                                                                                          : O::RESTORED;
        if (st_.newest < 0 || generation > st_.generation) {
            st_.newest = static_cast<int32_t>(i);
            st_.generation = generation;
            newest_verdict = verdict;
        }
        if (verdict == O::RESTORED && (best < 0 || generation > best_generation)) {
            best = static_cast<int32_t>(i);
            best_generation = generation;
        }
    }
    // failing a restore, the newest valid snapshot's reason (persist.py: Store.boot)
    O outcome = st_.newest >= 0 ? newest_verdict : bad ? O::CORRUPT : O::EMPTY;
    if (best >= 0) {
        memcpy(image, slot(static_cast<uint32_t>(best)) + HEADER_BYTES, geo_.image_bytes);
        outcome = O::RESTORED;
    }
    st_.restored = best;
    st_.outcome = static_cast<uint8_t>(outcome);
    return outcome;
}

bool Store::blank(uint32_t i) const { return erased(slot(i), geo_.slot_bytes); }

uint32_t Store::target() const {
    const uint32_t n = geo_.slots();
    uint32_t i = st_.newest < 0 || static_cast<uint32_t>(st_.newest) >= n ? 0u
                                                                          : (static_cast<uint32_t>(st_.newest) + 1u) % n;
    while (!geo_.opens_group(i) && !blank(i)) {
        i = (i + 1u) % n;
    }
    return i;
}

PersistError Store::save(const uint8_t* image) {
    if (dsm_check_image(image, geo_.image_bytes) != 0u) {  // a failed step's partial writes never persist
        return PersistError::IMAGE_REFUSED;
    }
    if (st_.generation == 0xFFFF'FFFFu) {
        return PersistError::GENERATION;
    }
    const uint32_t i = target();
    const uint32_t at = geo_.slot_offset(i);
    if (geo_.opens_group(i)) {
        for (uint32_t s = 0; s < geo_.group_bytes; s += SECTOR) {
            if (flash_.erase(flash_.ctx, at + s) != 0u) {
                return PersistError::FLASH;
            }
        }
    }
    const uint32_t generation = st_.generation + 1u;
    uint8_t header[HEADER_BYTES];
    encode(header, image, geo_.image_bytes, generation);
    // pages 1 .. n-1, then the header's page 0: a torn write never looks whole
    // read once: a byte stored to page[] may alias *this, and geo_ would be read again per byte
    const uint32_t pages = geo_.pages(), record = geo_.record_bytes;
    uint8_t page[PAGE];
    for (uint32_t k = 1; k <= pages; ++k) {
        const uint32_t p = k % pages;
        for (uint32_t b = 0; b < PAGE; ++b) {
            const uint32_t r = p * PAGE + b;  // the record's byte r
            page[b] = r < HEADER_BYTES ? header[r] : r < record ? image[r - HEADER_BYTES] : 0xFFu;
        }
        if (flash_.program(flash_.ctx, at + p * PAGE, page) != 0u) {
            return PersistError::FLASH;
        }
    }
    st_.newest = static_cast<int32_t>(i);
    st_.generation = generation;
    return PersistError::OK;
}

namespace {

[[nodiscard]] uint8_t code(PersistError e) { return static_cast<uint8_t>(e); }

bool store_of(const dsm_flash* f, uint32_t image_bytes, Geometry& g) {
    return f != nullptr && f->xip != nullptr && geometry(f->offset, f->sectors, image_bytes, g);
}

// What boot and save check alike once their pointers are valid: the image is the config's
// size and the store's geometry holds. 0, or the code of the first that fails.
[[nodiscard]] uint8_t check_store(const dsm_flash* f, uint32_t image_bytes, Geometry& g) {
    if (image_bytes != config::IMAGE_BYTES) {
        return static_cast<uint8_t>(StepError::IMAGE_SIZE);
    }
    return store_of(f, image_bytes, g) ? 0u : code(PersistError::GEOMETRY);
}

}  // namespace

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
    (void)tp::Store(*flash, g, *st).boot(image);  // its outcome is st->outcome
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
    return tp::code(tp::Store(*flash, g, *st).save(image));
}

}  // extern "C"
