/* Reset and the vector table of the Cortex-M port (the test image under
 * qemu's mps2-an386; a board's startup does the same, plus copying .data
 * from flash and its clock set-up: docs/firmware.md). */
#include <stdint.h>

extern uint32_t __stack, __bss_start__, __bss_end__;
extern void __libc_init_array(void);
extern void initialise_monitor_handles(void); /* newlib's semihosting (rdimon) */
extern void exit(int);
int main(void);

void cpdip_reset(void);
void cpdip_fault(void);

/* the initial stack pointer, then the 15 system exceptions (reset, NMI, hard
 * fault, memory, bus and usage faults, reserved, SVC, debug monitor,
 * reserved, PendSV, SysTick): any but reset stops the image as a fault; then
 * the first 32 external interrupts, each a weak alias of the fault that an
 * image defines when it uses the line (the MPS2 boards' UART0 receive is
 * line 0: cpdip_irq0; a board adds its timer's and Ethernet's) */
#define CPDIP_IRQ(n) void cpdip_irq##n(void) __attribute__((weak, alias("cpdip_fault")))
CPDIP_IRQ(0);
CPDIP_IRQ(1);
#define F ((uintptr_t)cpdip_fault)
__attribute__((section(".vectors"), used))
const uintptr_t cpdip_vector_table[48] = {(uintptr_t)&__stack,
                                          (uintptr_t)cpdip_reset,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          (uintptr_t)cpdip_irq0,
                                          (uintptr_t)cpdip_irq1,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F,
                                          F};
#undef F

/* newlib's __libc_init_array calls these (crti.o's, left out with -nostartfiles) */
void _init(void) {}
void _fini(void) {}

void cpdip_reset(void) {
  uint32_t* p;
  /* the FPU: full access to CP10 and CP11 before any floating-point instruction */
  *(volatile uint32_t*)0xE000ED88u |= 0xFu << 20;
  __asm volatile("dsb\n\tisb" ::: "memory");
  for (p = &__bss_start__; p < &__bss_end__; ++p) *p = 0u;
  initialise_monitor_handles();
  __libc_init_array();
  exit(main());
}

/* any fault: say so through semihosting's SYS_EXIT (ADP_Stopped_RunTimeError),
 * so the emulator stops with a failure instead of spinning */
void cpdip_fault(void) {
  __asm volatile(
      "mov r0, #0x18\n\t"
      "ldr r1, =0x20023\n\t"
      "bkpt 0xAB\n\t"
      "1: b 1b" ::
          : "r0", "r1");
}
