/* The processor-in-the-loop image (docs/codegen.md): the
 * generated controller (cpdip_ctl.h, `codegen controller`'s default name)
 * on the target, its counts coming from the host over UART0 and its output
 * going back, a period at a time (cpdip_fw/pil.h: the messages, COBS-framed
 * as the protocol's datagrams are). The host simulates the rig and applies
 * what comes back: the controller is in the loop.
 *
 * Each step is timed by SysTick (the core's 24-bit down-counter, clocked
 * with the processor; under qemu's -icount a fixed number of ticks an
 * instruction), and the hello carries a calibration loop's ticks for a known
 * count of instructions, so the host turns ticks into instructions. The
 * stack below the caller's frame is painted at start; the finish's report
 * carries the deepest word the run changed (the high-water mark). */
#include <stdint.h>

#include "cpdip_ctl.h"
#include "cpdip_fw/pil.h"
#include "systick.h"
#include "uart.h"

extern uint32_t __stack, __bss_end__;

/* the stack the controller may use: the image's own (the RAM above .bss),
 * painted this deep below main's frame */
#define PIL_STACK_BYTES 32768u
#define PIL_PAINT 0xA5C3A5C3u

#define CPUID (*(volatile uint32_t*)0xE000ED00u)

static uint32_t* paint_bottom;
static uint32_t* paint_top;

/* paints the PIL_STACK_BYTES below the stack pointer of the caller (inlined
 * into main: the loop keeps to registers, so nothing it paints is in use) */
static inline __attribute__((always_inline)) void paint_stack(void) {
  uint32_t* sp;
  uint32_t* p;
  __asm volatile("mov %0, sp" : "=r"(sp));
  paint_top = sp;
  paint_bottom = paint_top - PIL_STACK_BYTES / 4u;
  if ((uintptr_t)paint_bottom < (uintptr_t)&__bss_end__) paint_bottom = &__bss_end__;
  for (p = paint_bottom; p < paint_top; ++p) *p = PIL_PAINT;
}

/* the bytes of the painted region the run wrote, from its top down to the
 * deepest word changed */
static uint32_t stack_used(void) {
  const uint32_t* p = paint_bottom;
  while (p < paint_top && *p == PIL_PAINT) ++p;
  return (uint32_t)((uintptr_t)paint_top - (uintptr_t)p);
}

static cpdip_fw_cmsdk_uart uart;

/* UART0's receive line (the MPS2 boards' external interrupt 0) */
void cpdip_irq0(void) { cpdip_fw_cmsdk_uart_irq(&uart); }

#define NVIC_ISER0 (*(volatile uint32_t*)0xE000E100u)

/* the next message's bytes: the core asleep until the UART's interrupt has
 * brought a byte (interrupts masked around the check, so that none comes
 * between it and the sleep: a pending one wakes the core all the same) */
static long wait_for(cpdip_fw_cmsdk_uart* u, uint8_t* buf, size_t cap) {
  for (;;) {
    const long n = cpdip_fw_cmsdk_uart_receive(u, buf, cap);
    if (n != CPDIP_FW_E_EMPTY) return n;
    __asm volatile("cpsid i" ::: "memory");
    if (!cpdip_fw_cmsdk_uart_pending(u)) __asm volatile("wfi" ::: "memory");
    __asm volatile("cpsie i" ::: "memory");
  }
}

static int send(cpdip_fw_cmsdk_uart* u, const cpdip_fw_pil_message* m) {
  uint8_t buf[CPDIP_FW_PIL_MAX_SIZE];
  const long n = cpdip_fw_pil_encode(m, buf, sizeof buf);
  if (n < 0) return (int)n;
  return cpdip_fw_cmsdk_uart_send(u, buf, (size_t)n);
}

int main(void) {
  static cpdip_ctl_state state;
  static cpdip_ctl_output out;
  cpdip_fw_pil_message m, reply;
  uint8_t buf[CPDIP_FW_PIL_MAX_SIZE];
  uint32_t t0, t1;
  const cpdip_fw_pil_message zero = {0};
  paint_stack();
  if (cpdip_fw_cmsdk_uart_init(&uart, CPDIP_FW_MPS2_UART0, CPDIP_FW_MPS2_APB_HZ, 921600u) != 0) {
    return 1;
  }
  cpdip_fw_cmsdk_uart_enable_interrupt(&uart);
  NVIC_ISER0 = 1u; /* line 0 */
  cpdip_systick_start();
  reply = zero;
  reply.type = CPDIP_FW_PIL_HELLO;
  reply.real_bytes = (uint8_t)sizeof(cpdip_ctl_real);
  reply.state_bytes = (uint32_t)sizeof(cpdip_ctl_state);
  reply.stack_bytes = PIL_STACK_BYTES;
  reply.cpuid = CPUID;
  reply.calibration_instructions = 200000u;
  t0 = cpdip_systick_now();
  cpdip_spin(100000u);
  t1 = cpdip_systick_now();
  reply.calibration_ticks = cpdip_systick_elapsed(t0, t1);
  if (send(&uart, &reply) != 0) return 1;
  for (;;) {
    const long n = wait_for(&uart, buf, sizeof buf);
    if (n < 0 || n > (long)sizeof buf || cpdip_fw_pil_decode(buf, (size_t)n, &m) != CPDIP_FW_OK) {
      continue; /* the host, hearing nothing, names the period */
    }
    reply = zero;
    if (m.type == CPDIP_FW_PIL_STEP) {
      if (m.flags & CPDIP_FW_PIL_FLAG_RESET) cpdip_ctl_reset(&state, m.counts);
      if (m.flags & CPDIP_FW_PIL_FLAG_ARM) cpdip_ctl_arm(&state);
      t0 = cpdip_systick_now();
      cpdip_ctl_step(&state, m.counts, (m.flags & CPDIP_FW_PIL_FLAG_HEALTHY) != 0u, &out);
      t1 = cpdip_systick_now();
      reply.type = CPDIP_FW_PIL_RESULT;
      reply.period = m.period;
      reply.mode = (uint8_t)out.mode;
      reply.trip = (uint8_t)out.trip;
      reply.u_v = (double)out.u_v;
      reply.u_controller_v = (double)out.u_controller_v;
      reply.saturated = (uint8_t)(out.saturated != 0);
      reply.ticks = cpdip_systick_elapsed(t0, t1);
      if (send(&uart, &reply) != 0) return 1;
    } else if (m.type == CPDIP_FW_PIL_FINISH) {
      reply.type = CPDIP_FW_PIL_REPORT;
      reply.stack_used = stack_used();
      return send(&uart, &reply) != 0;
    }
  }
}
