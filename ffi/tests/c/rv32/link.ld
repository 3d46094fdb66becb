/* QEMU virt with -bios none and the parts fw-example declares (fw-example/memory-riscv.x): the
 * first MiB of DRAM at 0x8000_0000 plays the part of flash (text, rodata, the .data load image),
 * the next 256 KiB are the RAM (data, bss, stack), the budget of the Cortex-M4F build. The
 * sections and the symbols picolibc's crt0 needs (__stack, __data_source, __bss_start,
 * __tls_base, __global_pointer$, ...) come from picolibc's own picolibc.ld, which reads the
 * memory map from these symbols. The stack grows down from the top of RAM (__stack); picolibc.ld
 * reserves __stack_size for it after .bss, so the link fails if the statics (the block alone is
 * 160 KiB) and the stack do not fit. 32 KiB: Cuprite's high-water mark in this firmware is
 * 18.9 KB (painted and read back once; the Rust firmware's own is 18.8 KB, baseline.toml),
 * ext78's 3.1 KB, vent's 2.7 KB. */
__flash = 0x80000000;
__flash_size = 1M;
__ram = 0x80100000;
__ram_size = 256K;
__stack_size = 32K;
INCLUDE picolibc.ld
