/* cpdip firmware: BLAKE2s (RFC 7693), keyed or not, in C99 with 32-bit
 * arithmetic only (a Cortex-M's own word), allocating nothing: the message
 * authentication code of the protocol's version 2 (docs/protocol.md). The
 * key is at most 32 bytes, the digest 1 to 32 bytes; a keyed BLAKE2s is a
 * MAC by itself (RFC 7693 section 2.9: no HMAC construction around it). */
#ifndef CPDIP_FW_BLAKE2S_H_
#define CPDIP_FW_BLAKE2S_H_

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  uint32_t h[8]; /* the chained state */
  uint32_t t[2]; /* bytes compressed so far, low word first */
  uint8_t b[64]; /* the block being filled */
  size_t c;      /* its bytes */
  size_t outlen; /* the digest's length */
} cpdip_fw_blake2s_state;

/* Starts a digest of `outlen` bytes (1 to 32) under `key` (`keylen` 0 to 32
 * bytes; 0: unkeyed, `key` may be NULL). CPDIP_FW_OK, or CPDIP_FW_E_INVALID
 * for a length out of range (s then unusable). */
int cpdip_fw_blake2s_init(cpdip_fw_blake2s_state* s, size_t outlen, const uint8_t* key,
                          size_t keylen);
/* Adds `n` bytes of message. */
void cpdip_fw_blake2s_update(cpdip_fw_blake2s_state* s, const uint8_t* in, size_t n);
/* Ends the message and writes the digest's `outlen` bytes to `out`. */
void cpdip_fw_blake2s_final(cpdip_fw_blake2s_state* s, uint8_t* out);
/* All three at once: CPDIP_FW_OK or CPDIP_FW_E_INVALID as init. */
int cpdip_fw_blake2s(uint8_t* out, size_t outlen, const uint8_t* key, size_t keylen,
                     const uint8_t* in, size_t n);

/* A key made ready once: a keyed BLAKE2s begins with the key, padded with
 * zeros, as a block of its own (RFC 7693 section 3.3), so that block's
 * compression is the same for every message under the key and is done here.
 * A MAC of a datagram (64 bytes or fewer) under it then costs one
 * compression, not two. */
typedef struct {
  cpdip_fw_blake2s_state keyed; /* the state after the key's block */
} cpdip_fw_blake2s_key;

/* `keylen` 1 to 32 bytes, `outlen` 1 to 32: CPDIP_FW_OK or
 * CPDIP_FW_E_INVALID. */
int cpdip_fw_blake2s_key_init(cpdip_fw_blake2s_key* k, size_t outlen, const uint8_t* key,
                              size_t keylen);
/* The keyed digest of the `n` bytes at `in` (n >= 1: an empty message's
 * digest ends on the key's block, which is then the last) into `out`, as
 * cpdip_fw_blake2s under the same key: CPDIP_FW_OK, or CPDIP_FW_E_INVALID
 * for n = 0. */
int cpdip_fw_blake2s_keyed(const cpdip_fw_blake2s_key* k, const uint8_t* in, size_t n,
                           uint8_t* out);

#ifdef __cplusplus
}
#endif

#endif /* CPDIP_FW_BLAKE2S_H_ */
