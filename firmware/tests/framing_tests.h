/* The serial framing's tests (framing_tests.c), on every port. */
#ifndef CPDIP_FW_FRAMING_TESTS_H_
#define CPDIP_FW_FRAMING_TESTS_H_

/* runs them, saying each failure: the number of failures */
int cpdip_fw_framing_tests(void (*say)(const char* line));

#endif
