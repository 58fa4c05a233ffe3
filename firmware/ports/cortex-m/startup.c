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
 * reserved, PendSV, SysTick): any but reset stops the image as a fault (the
 * tests use no interrupt; a board adds its timer's and Ethernet's after these) */
__attribute__((section(".vectors"), used)) const uintptr_t cpdip_vector_table[16] = {
    (uintptr_t)&__stack,    (uintptr_t)cpdip_reset, (uintptr_t)cpdip_fault, (uintptr_t)cpdip_fault,
    (uintptr_t)cpdip_fault, (uintptr_t)cpdip_fault, (uintptr_t)cpdip_fault, (uintptr_t)cpdip_fault,
    (uintptr_t)cpdip_fault, (uintptr_t)cpdip_fault, (uintptr_t)cpdip_fault, (uintptr_t)cpdip_fault,
    (uintptr_t)cpdip_fault, (uintptr_t)cpdip_fault, (uintptr_t)cpdip_fault, (uintptr_t)cpdip_fault};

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
