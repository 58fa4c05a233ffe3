/* cpdip firmware, the host port: the hardware layer's link over a serial
 * line on a POSIX machine (a UART, a USB-CDC port, a pseudo-terminal),
 * opened raw (termios: 8N1, no flow control, no echo, no translation), the
 * datagrams framed by COBS (cpdip_fw/framing.h, docs/protocol.md "Over a
 * serial line"). `cpdip plant serve --serial` runs the firmware's period over
 * it, and cpdip's runner talks through the same code; a Linux board can too.
 * Results follow error.h: 0 or a negative code. */
#ifndef CPDIP_FW_HOST_SERIAL_H_
#define CPDIP_FW_HOST_SERIAL_H_

#include <stddef.h>
#include <stdint.h>

#include "cpdip_fw/framing.h"
#include "cpdip_fw/hal.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  int fd;
  cpdip_fw_deframer deframer;
  uint8_t in[256];         /* bytes read off the line, not yet deframed */
  size_t in_n, in_at;      /* how many, and the next one */
  uint32_t send_failed;    /* frames not written whole (the device refused or failed) */
  uint32_t receive_failed; /* reads in error: the device gone (unplugged, hung up) */
} cpdip_fw_serial;

/* The termios speed constant of `baud` (bits/s), 0 when the host has none
 * (a rate the line cannot be set to). */
unsigned long cpdip_fw_serial_speed(long baud);

/* Opens `path` non-blocking and raw at `baud`, 8N1, no flow control, and
 * sends one zero (ending whatever the other end had half read). 0;
 * CPDIP_FW_E_INVALID for a baud rate with no speed constant; -ENOTTY when
 * `path` is not a terminal; or minus the errno of the failed open() or
 * tcsetattr(). */
int cpdip_fw_serial_open(cpdip_fw_serial* s, const char* path, long baud);
void cpdip_fw_serial_close(cpdip_fw_serial* s);
/* The next whole frame's datagram into buf: its length (more than cap: the
 * rest was cut off), CPDIP_FW_E_EMPTY when no whole frame is queued,
 * CPDIP_FW_E_LINK when the device failed (counted). Malformed frames are
 * counted in s->deframer and skipped. Never blocks. */
long cpdip_fw_serial_receive(cpdip_fw_serial* s, uint8_t* buf, size_t cap);
/* Frames the datagram and writes the frame: CPDIP_FW_OK when all of it went
 * out, CPDIP_FW_E_INVALID for a datagram no frame carries, CPDIP_FW_E_LINK
 * otherwise (counted; part of a frame may have gone out, which the other
 * end drops as malformed). Never blocks. */
int cpdip_fw_serial_send(cpdip_fw_serial* s, const uint8_t* buf, size_t n);

/* The serial line as a hardware layer's link (hal.h): its receive and send,
 * one peer (the line's other end: an empty address). Join it to a board's
 * encoders, drive and clock with cpdip_fw_hal_join. `s` must outlive the
 * link. */
cpdip_fw_link cpdip_fw_serial_as_link(cpdip_fw_serial* s);

#ifdef __cplusplus
}
#endif

#endif /* CPDIP_FW_HOST_SERIAL_H_ */
