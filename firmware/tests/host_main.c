/* The firmware's protocol tests on the host (CTest firmware.protocol.host). */
#include <stdio.h>

#include "board.h"
#include "framing_tests.h"
#include "protocol_tests.h"

static void say(const char* line) { printf("%s\n", line); }

int main(void) {
  const int failures =
      cpdip_fw_protocol_tests(say) + cpdip_fw_framing_tests(say) + cpdip_board_tests(say);
  return failures == 0 ? 0 : 1;
}
