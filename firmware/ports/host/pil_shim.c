/* The host's build of the generated controller for processor in the loop
 * (docs/codegen.md): the same cpdip_ctl.c the target runs, compiled for this
 * machine into a shared library that `cpdip pil` loads, behind an interface
 * that depends neither on the precision nor on the generated structs'
 * layout. One controller, its state here. */
#include <stdint.h>

#include "cpdip_ctl.h"

static cpdip_ctl_state state;
static cpdip_ctl_output out;

void cpdip_pil_host_reset(const int32_t counts[3]) { cpdip_ctl_reset(&state, counts); }
void cpdip_pil_host_arm(void) { cpdip_ctl_arm(&state); }
/* real: u_v, u_controller_v, the estimate's six (widened to double, exactly);
 * ints: saturated, mode, trip */
void cpdip_pil_host_step(const int32_t counts[3], int healthy, double real[8], int ints[3]) {
  int i;
  cpdip_ctl_step(&state, counts, healthy, &out);
  real[0] = (double)out.u_v;
  real[1] = (double)out.u_controller_v;
  for (i = 0; i < 6; ++i) real[2 + i] = (double)out.estimate[i];
  ints[0] = out.saturated != 0;
  ints[1] = out.mode;
  ints[2] = out.trip;
}
