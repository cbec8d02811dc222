"""The RP2040's memory map, as the target image is linked and the emulator maps it.

One source of truth for the linker script (tinydsm/codegen/templates/target/link.ld.j2) and the
unicorn target (tinydsm/toolchain/target.py). Addresses from the RP2040 datasheet §2.2 (address map)
and §2.5.2 (SRAM banks); the RAM / SCRATCH split and the stack reservation are those of the
Pico SDK's default linker script (memmap_default.ld, PICO_STACK_SIZE).
"""

from __future__ import annotations

__all__ = ["ROM_BASE", "ROM_BYTES", "FLASH_BASE", "FLASH_BYTES", "SRAM_BASE", "RAM_BYTES", "SCRATCH_X_BASE",
           "SCRATCH_Y_BASE", "SCRATCH_BYTES", "SRAM_END", "STACK_TOP", "STACK_BYTES", "CPU",
           "SDK_CLOCK_HZ"]

#: The bootrom (16 KiB at 0); the emulator parks its return sentinel there.
ROM_BASE = 0x0000_0000
ROM_BYTES = 16 * 1024
#: XIP flash: the Pico's 2 MiB W25Q16 behind the XIP cache.
FLASH_BASE = 0x1000_0000
FLASH_BYTES = 2 * 1024 * 1024
#: Striped main SRAM (four 64 KiB banks) ...
SRAM_BASE = 0x2000_0000
RAM_BYTES = 256 * 1024
#: ... and the two 4 KiB banks after it; core 0's stack sits at the top of SCRATCH_Y.
SCRATCH_X_BASE = 0x2004_0000
SCRATCH_Y_BASE = 0x2004_1000
SCRATCH_BYTES = 4 * 1024
SRAM_END = SCRATCH_Y_BASE + SCRATCH_BYTES
STACK_TOP = SRAM_END
#: The SDK's stack reservation (PICO_STACK_SIZE = 0x800).
STACK_BYTES = 0x800
#: The compiler's name of the core.
CPU = "cortex-m0plus"
#: clk_sys as the Pico SDK 2.x sets it at boot on the RP2040 (SYS_CLK_HZ, platform_defs.h): the
#: clock the generated firmware runs at, every step time tinydsm quotes is at, and rp2040js's
#: virtual clock (8 ns a cycle). The RP2040 is rated for up to 133 MHz (datasheet §1.2).
SDK_CLOCK_HZ = 125_000_000
