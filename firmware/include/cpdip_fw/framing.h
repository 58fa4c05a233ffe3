/* cpdip firmware: the protocol's datagrams over a byte stream (a UART, a
 * USB-CDC port, a pseudo-terminal), in C99 (docs/protocol.md, "Over a serial
 * line"). One implementation: the boards' serial hardware layer and cpdip's
 * own serial transport both frame and deframe with these.
 *
 * Each datagram, unchanged, is one frame: its bytes encoded by Consistent
 * Overhead Byte Stuffing (COBS: Cheshire and Baker, IEEE/ACM Trans.
 * Networking 7(2), 1999), which leaves no zero byte in them, then one zero
 * byte, the delimiter. The encoding is a sequence of blocks, each a code byte
 * c (1..255) then c - 1 data bytes, none zero; a zero of the datagram follows
 * each block whose code is below 255, except the frame's last. A receiver
 * that starts mid-stream, or loses bytes, is in step again at the next zero.
 * Zeros in a row (an empty frame) are skipped: a sender may send a zero
 * before its first frame to end whatever a receiver had half read.
 *
 * Nothing here allocates, and nothing needs libc beyond <stdint.h> and
 * <stddef.h>. */
#ifndef CPDIP_FW_FRAMING_H_
#define CPDIP_FW_FRAMING_H_

#include <stddef.h>
#include <stdint.h>

#include "cpdip_fw/error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* the longest datagram a frame carries (every datagram of the protocol is
 * shorter); a longer one is refused by the encoder and dropped by the
 * deframer */
#define CPDIP_FW_FRAME_MAX_DATAGRAM 64u
/* the most bytes on the line for a datagram of n bytes (n <= 254): a code
 * byte, the n bytes, the delimiter */
#define CPDIP_FW_FRAME_SIZE(n) ((size_t)(n) + 2u)
/* the most bytes on the line for any frame */
#define CPDIP_FW_FRAME_MAX CPDIP_FW_FRAME_SIZE(CPDIP_FW_FRAME_MAX_DATAGRAM)

/* Encodes the n bytes of a datagram as one frame, its delimiter included,
 * into out (cap bytes): the frame's length, or CPDIP_FW_E_INVALID when n is 0
 * or above CPDIP_FW_FRAME_MAX_DATAGRAM or cap below CPDIP_FW_FRAME_SIZE(n)
 * (out then untouched). */
long cpdip_fw_frame_encode(const uint8_t* datagram, size_t n, uint8_t* out, size_t cap);

/* The receiving end, a byte at a time. Zero-initialise, or
 * cpdip_fw_deframer_reset. */
typedef struct {
  uint8_t buf[CPDIP_FW_FRAME_MAX_DATAGRAM]; /* the datagram decoded so far */
  size_t n;                                 /* its bytes so far */
  uint8_t left;       /* data bytes left in the block being read; 0: a code byte next */
  uint8_t zero_after; /* the block being read is followed by a datagram zero */
  uint8_t in_frame;   /* a code byte of this frame has been read */
  uint8_t discarding; /* after a malformed frame: every byte up to the next zero dropped */
  uint32_t frames;    /* frames decoded whole */
  uint32_t truncated; /* frames cut short by a delimiter inside a block, or of no datagram */
  uint32_t oversize;  /* frames longer than CPDIP_FW_FRAME_MAX_DATAGRAM */
  uint32_t discarded; /* bytes dropped after a malformed frame, up to its delimiter */
} cpdip_fw_deframer;

void cpdip_fw_deframer_reset(cpdip_fw_deframer* d);

/* Takes one byte off the line. Returns 1 when it completed a frame (*n its
 * datagram's length, 1 .. CPDIP_FW_FRAME_MAX_DATAGRAM, the bytes in d->buf
 * until the next call); 0 when no frame completed; CPDIP_FW_E_FRAME when it
 * showed the frame malformed (cut short by a delimiter: counted in
 * d->truncated, the next byte starts a frame; a frame of no datagram
 * counts there too; or longer than the longest
 * datagram: counted in d->oversize, the rest dropped up to the next zero).
 * Never blocks, never reads or writes past d. */
int cpdip_fw_deframer_push(cpdip_fw_deframer* d, uint8_t byte, size_t* n);

#ifdef __cplusplus
}
#endif

#endif /* CPDIP_FW_FRAMING_H_ */
