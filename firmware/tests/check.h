/* The firmware tests' one check, on every port (the host's
 * firmware.protocol.host, the emulated Cortex-M's image): a failed check is
 * counted and said as "FILE:LINE: what". */
#ifndef CPDIP_FW_CHECK_H_
#define CPDIP_FW_CHECK_H_

/* where a failure is said (one line each); the count starts again at 0 */
void cpdip_fw_check_begin(void (*say)(const char* line));
/* the failures since cpdip_fw_check_begin */
int cpdip_fw_check_failures(void);
void cpdip_fw_check_at(int ok, const char* what, const char* file, int line);

#define CPDIP_FW_CHECK(ok, what) cpdip_fw_check_at((ok) != 0, (what), __FILE__, __LINE__)

#endif
