/* QEMU mps2-an386 (Cortex-M4F): ZBT SSRAM1 at 0x0000_0000 (4 MiB) holds code, SSRAM2/3 at
 * 0x2000_0000 (4 MiB) data. We declare what a real Cortex-M4F part offers (1 MiB flash,
 * 256 KiB SRAM) so that a firmware that fits here fits there. The stack grows down from the top
 * of RAM towards the end of .bss (cortex-m-rt's `_stack_end`). */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 1M
  RAM   : ORIGIN = 0x20000000, LENGTH = 256K
}
