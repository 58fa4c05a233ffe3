/* The Cortex-M port's instruction count: SysTick, the core's 24-bit
 * down-counter on the processor clock (under qemu's -icount a fixed number
 * of ticks an instruction), and a loop of known length to calibrate it by.
 * The test image (main.c) and the PIL image (pil_main.c) time with these. */
#ifndef CPDIP_FW_CORTEX_M_SYSTICK_H_
#define CPDIP_FW_CORTEX_M_SYSTICK_H_

#include <stdint.h>

#define CPDIP_SYST_CSR (*(volatile uint32_t*)0xE000E010u)
#define CPDIP_SYST_RVR (*(volatile uint32_t*)0xE000E014u)
#define CPDIP_SYST_CVR (*(volatile uint32_t*)0xE000E018u)

/* SysTick running free over its 24 bits: enabled, processor clock, no
 * interrupt */
static inline void cpdip_systick_start(void) {
  CPDIP_SYST_RVR = 0xFFFFFFu;
  CPDIP_SYST_CVR = 0u;
  CPDIP_SYST_CSR = 5u;
}
static inline uint32_t cpdip_systick_now(void) { return CPDIP_SYST_CVR; }
/* the ticks from `from` to `to` (it counts down, and wraps at 24 bits) */
static inline uint32_t cpdip_systick_elapsed(uint32_t from, uint32_t to) {
  return (from - to) & 0xFFFFFFu;
}

/* n iterations of two instructions (subs, bne): the calibration */
static inline void cpdip_spin(uint32_t n) {
  __asm volatile(
      "1: subs %0, %0, #1\n\t"
      "bne 1b"
      : "+r"(n)
      :
      : "cc");
}

#endif /* CPDIP_FW_CORTEX_M_SYSTICK_H_ */
