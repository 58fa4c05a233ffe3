/* The Cortex-M port's hardware layer (hal.h), stubbed where a board's goes:
 * docs/firmware.md says what an STM32's would do in each function. */
#ifndef CPDIP_FW_BOARD_H_
#define CPDIP_FW_BOARD_H_

#include "cpdip_fw/hal.h"

/* The stub's own test: the protocol's period over it, with a scripted link.
 * Returns the failures. */
int cpdip_board_tests(void (*say)(const char* line));

#endif
