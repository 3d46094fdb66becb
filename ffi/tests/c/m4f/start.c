/* Cortex-M4F start-up for the C firmware on QEMU mps2-an386: vector table, FPU enable, .data
 * copy, .bss clear, then main() and newlib's exit() (semihosting SYS_EXIT via librdimon). */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

extern uint32_t __data_start__, __data_end__, __data_load__, __bss_start__, __bss_end__;
extern uint32_t __stack_top;
extern int main(void);

void Reset_Handler(void);
void Fault_Handler(void);

void Reset_Handler(void) {
    /* CPACR: full access to CP10 and CP11 (the FPU) before any floating-point instruction. */
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20;
    __asm volatile("dsb\n\tisb" ::: "memory");
    memcpy(&__data_start__, &__data_load__,
           (size_t)((char *)&__data_end__ - (char *)&__data_start__));
    memset(&__bss_start__, 0, (size_t)((char *)&__bss_end__ - (char *)&__bss_start__));
    exit(main());
}

/* A fault ends the run with a failure status through semihosting (angel SYS_EXIT, reason
 * ADP_Stopped_RunTimeErrorUnknown), so that QEMU exits instead of hanging. */
void Fault_Handler(void) {
    register uint32_t op __asm("r0") = 0x18u;
    register uint32_t arg __asm("r1") = 0x20023u;
    __asm volatile("bkpt 0xab" : : "r"(op), "r"(arg) : "memory");
    for (;;) {
    }
}

__attribute__((section(".vectors"), used)) const void *const vectors[16] = {
    &__stack_top,  Reset_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, 0,             0,             0,             0,             Fault_Handler,
    Fault_Handler, 0,             Fault_Handler, Fault_Handler,
};

/* newlib's exit path calls these; there are no constructors to run. */
void _init(void) {}
void _fini(void) {}
