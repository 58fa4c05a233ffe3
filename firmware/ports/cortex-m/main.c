/* The Cortex-M port's test image (CTest firmware.cortex_m4f.qemu): under
 * qemu-system-arm -M mps2-an386 (a Cortex-M4F) with semihosting, it runs
 *   - the firmware's protocol tests (firmware/tests/protocol_tests.c);
 *   - the serial framing's tests (firmware/tests/framing_tests.c);
 *   - the protocol's period over this port's stub hardware layer (board.c):
 *     a scripted link and encoders where a board's timers and Ethernet go;
 *   - the generated float controllers on the recorded vectors (vectors.c):
 *     every period's command bit for bit the host's and within the float
 *     bound of the C++ double controller;
 *   - the instructions per period of the fig6 controller (SysTick, counting
 *     instructions under qemu's -icount, calibrated on a loop of known length);
 * and prints its code and data size. "ALL PASSED" on success. */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "board.h"
#include "framing_tests.h"
#include "protocol_tests.h"
#include "systick.h"
#include "vectors.h"

extern uint32_t __flash_end, __data_start, __data_end, __bss_start__, __bss_end__;

volatile float cpdip_vector_sink;

static uint32_t f32_bits(float f) {
  union {
    float f;
    uint32_t u;
  } x;
  x.f = f;
  return x.u;
}

int cpdip_vector_check(const cpdip_vector* v, float u, float u_controller, int saturated, int mode,
                       int trip, long period, cpdip_mismatch* first) {
  const double d = (double)u_controller - v->reference_v;
  const int bad = f32_bits(u) != v->u_bits || f32_bits(u_controller) != v->u_controller_bits ||
                  (saturated != 0) != (v->saturated != 0) || mode != v->mode || trip != v->trip ||
                  d > (double)v->bound_v || -d > (double)v->bound_v;
  if (bad && first->period < 0) {
    first->period = period;
    first->got_v = (double)u_controller;
    first->want_v = v->reference_v;
  }
  return bad;
}

static void say(const char* line) { printf("  %s\n", line); }

int main(void) {
  int failures = 0, i;
  long periods = 0;
  printf("cpdip firmware on a Cortex-M4F (qemu mps2-an386)\n");
  printf("protocol:\n");
  failures += cpdip_fw_protocol_tests(say);
  printf("serial framing:\n");
  failures += cpdip_fw_framing_tests(say);
  printf("the protocol's period over the stub hardware layer:\n");
  failures += cpdip_board_tests(say);
  printf("generated controllers (float) on the recorded vectors:\n");
  for (i = 0; i < cpdip_vector_set_count; ++i) {
    const cpdip_vector_set* s = &cpdip_vector_sets[i];
    cpdip_mismatch first = {-1, 0.0, 0.0};
    const long bad = s->check(s->vectors, s->count, &first);
    periods += s->count;
    printf("  %s, %s run: %ld periods, %ld mismatches\n", s->controller, s->run, s->count, bad);
    if (bad) {
      printf("  FAILED: first at period %ld: %.9g V, the C++ %.9g V\n", first.period, first.got_v,
             first.want_v);
      ++failures;
    }
  }
  printf("  %ld periods in all\n", periods);
  {
    /* instructions per period: SysTick ticks of the fig6 controller's
     * recorded run, over ticks per instruction from the calibration loop */
    const cpdip_vector_set* s = &cpdip_vector_sets[0];
    uint32_t t0, t1, t2, t3;
    unsigned long per_period_x100;
    int k;
    for (k = 0; k < cpdip_vector_set_count; ++k) {
      if (strcmp(cpdip_vector_sets[k].controller, "cc_f_fig6") == 0) {
        s = &cpdip_vector_sets[k];
        break;
      }
    }
    cpdip_systick_start();
    t0 = cpdip_systick_now();
    cpdip_spin(400000u);
    t1 = cpdip_systick_now();
    t2 = cpdip_systick_now();
    s->time(s->vectors, 2000);
    t3 = cpdip_systick_now();
    per_period_x100 = (unsigned long)((uint64_t)cpdip_systick_elapsed(t2, t3) * 80000000u /
                                      ((uint64_t)cpdip_systick_elapsed(t0, t1) * 2000u));
    printf("%s: its state %lu bytes of RAM (the caller's)\n", s->controller, s->state_size);
    printf(
        "%s: %lu.%02lu instructions per period (%lu SysTick ticks for 2000 periods, %lu for "
        "800000 instructions)\n",
        s->controller, per_period_x100 / 100u, per_period_x100 % 100u,
        (unsigned long)cpdip_systick_elapsed(t2, t3), (unsigned long)cpdip_systick_elapsed(t0, t1));
  }
  printf(
      "image: flash %lu bytes (code, constants, vectors), RAM %lu bytes (data %lu, bss %lu) "
      "and the stack\n",
      (unsigned long)((uintptr_t)&__flash_end),
      (unsigned long)((uintptr_t)&__bss_end__ - (uintptr_t)&__data_start),
      (unsigned long)((uintptr_t)&__data_end - (uintptr_t)&__data_start),
      (unsigned long)((uintptr_t)&__bss_end__ - (uintptr_t)&__bss_start__));
  if (failures == 0) {
    printf("ALL PASSED\n");
  } else {
    printf("FAILED: %d\n", failures);
  }
  return failures == 0 ? 0 : 1;
}
