/* The firmware's protocol tests, in C99, for every port: the host runs them
 * (CTest firmware.protocol.host), the emulated Cortex-M runs them
 * (firmware.cortex_m4f.qemu). `say` prints one line. Returns the failures. */
#ifndef CPDIP_FW_PROTOCOL_TESTS_H_
#define CPDIP_FW_PROTOCOL_TESTS_H_

int cpdip_fw_protocol_tests(void (*say)(const char* line));

#endif
