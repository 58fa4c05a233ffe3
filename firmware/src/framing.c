/* cpdip firmware: COBS framing of the protocol's datagrams (framing.h). */
#include "cpdip_fw/framing.h"

long cpdip_fw_frame_encode(const uint8_t* datagram, size_t n, uint8_t* out, size_t cap) {
  size_t code_at = 0; /* where the current block's code byte goes */
  size_t w = 1;       /* the next byte written */
  size_t i;
  if (datagram == NULL || out == NULL || n == 0u || n > CPDIP_FW_FRAME_MAX_DATAGRAM ||
      cap < CPDIP_FW_FRAME_SIZE(n)) {
    return CPDIP_FW_E_INVALID;
  }
  /* the datagram with a zero after it, cut at its zeros: each piece a block
   * of its length + 1 then its bytes (no piece reaches 254 bytes: n <= 64) */
  for (i = 0; i < n; ++i) {
    if (datagram[i] == 0u) {
      out[code_at] = (uint8_t)(w - code_at);
      code_at = w++;
    } else {
      out[w++] = datagram[i];
    }
  }
  out[code_at] = (uint8_t)(w - code_at);
  out[w++] = 0u; /* the delimiter */
  return (long)w;
}

void cpdip_fw_deframer_reset(cpdip_fw_deframer* d) {
  size_t i;
  for (i = 0; i < CPDIP_FW_FRAME_MAX_DATAGRAM; ++i) d->buf[i] = 0u;
  d->n = 0u;
  d->left = 0u;
  d->zero_after = 0u;
  d->in_frame = 0u;
  d->discarding = 0u;
  d->frames = 0u;
  d->truncated = 0u;
  d->oversize = 0u;
  d->discarded = 0u;
}

/* the next frame starts with the next byte */
static void start_frame(cpdip_fw_deframer* d) {
  d->n = 0u;
  d->left = 0u;
  d->zero_after = 0u;
  d->in_frame = 0u;
}

/* one more datagram byte: 0, or the frame is too long (counted, and the
 * rest up to the delimiter dropped) */
static int append(cpdip_fw_deframer* d, uint8_t byte) {
  if (d->n >= CPDIP_FW_FRAME_MAX_DATAGRAM) {
    ++d->oversize;
    d->discarding = 1u;
    return CPDIP_FW_E_FRAME;
  }
  d->buf[d->n++] = byte;
  return CPDIP_FW_OK;
}

int cpdip_fw_deframer_push(cpdip_fw_deframer* d, uint8_t byte, size_t* n) {
  if (d->discarding) {
    if (byte == 0u) {
      d->discarding = 0u;
      start_frame(d);
    } else {
      ++d->discarded;
    }
    return 0;
  }
  if (byte == 0u) {
    /* the delimiter: a frame whole when its last block is (zeros in a row
     * are empty frames, skipped) */
    const int whole = d->in_frame && d->left == 0u;
    const int cut = d->in_frame && d->left != 0u;
    const size_t got = d->n;
    start_frame(d);
    if (whole && got == 0u) {
      ++d->truncated; /* (a frame of no datagram: 01 00) */
      return CPDIP_FW_E_FRAME;
    }
    if (whole) {
      ++d->frames;
      if (n != NULL) *n = got;
      return 1;
    }
    if (cut) {
      ++d->truncated;
      return CPDIP_FW_E_FRAME;
    }
    return 0;
  }
  if (d->left > 0u) {
    --d->left;
    return append(d, byte);
  }
  /* a code byte: the zero the block before implied, then a block of
   * byte - 1 data bytes */
  if (d->in_frame && d->zero_after) {
    const int r = append(d, 0u);
    if (r != CPDIP_FW_OK) return r;
  }
  d->in_frame = 1u;
  d->left = (uint8_t)(byte - 1u);
  d->zero_after = byte != 0xFFu;
  return 0;
}
