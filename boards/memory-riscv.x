/* QEMU virt (RV32IMAC, -bios none): DRAM at 0x8000_0000. The first MiB plays the part of flash
 * (text, rodata, the .data load image); the next 256 KiB are the RAM of the part (data, bss,
 * stack), the same RAM budget as the Cortex-M4F build. riscv-rt's `.stack` section is a NOLOAD
 * reservation of the rest of RAM; the memory-budget tool leaves it out and uses the measured
 * stack high-water mark instead. */
MEMORY
{
  FLASH : ORIGIN = 0x80000000, LENGTH = 1M
  RAM   : ORIGIN = 0x80100000, LENGTH = 256K
}

REGION_ALIAS("REGION_TEXT", FLASH);
REGION_ALIAS("REGION_RODATA", FLASH);
REGION_ALIAS("REGION_DATA", RAM);
REGION_ALIAS("REGION_BSS", RAM);
REGION_ALIAS("REGION_HEAP", RAM);
REGION_ALIAS("REGION_STACK", RAM);
