/* BLAKE2s as RFC 7693 specifies it (sections 2 and 3): the initialisation
 * vector and the message schedule of its section 2.6 and 2.7, the mixing
 * function G with rotations 16, 12, 8 and 7 (section 3.1), ten rounds of
 * the compression F (section 3.2), and the parameter block's first word
 * 0x0101kknn (section 2.5: no salt, no personalisation, sequential mode). */
#include "cpdip_fw/blake2s.h"

#include <string.h>

#include "cpdip_fw/error.h"

static const uint32_t kIv[8] = {0x6A09E667u, 0xBB67AE85u, 0x3C6EF372u, 0xA54FF53Au,
                                0x510E527Fu, 0x9B05688Cu, 0x1F83D9ABu, 0x5BE0CD19u};

static const uint8_t kSigma[10][16] = {
    {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15},
    {14, 10, 4, 8, 9, 15, 13, 6, 1, 12, 0, 2, 11, 7, 5, 3},
    {11, 8, 12, 0, 5, 2, 15, 13, 10, 14, 3, 6, 7, 1, 9, 4},
    {7, 9, 3, 1, 13, 12, 11, 14, 2, 6, 5, 10, 4, 0, 15, 8},
    {9, 0, 5, 7, 2, 4, 10, 15, 14, 1, 11, 12, 6, 8, 3, 13},
    {2, 12, 6, 10, 0, 11, 8, 3, 4, 13, 7, 5, 15, 14, 1, 9},
    {12, 5, 1, 15, 14, 13, 4, 10, 0, 7, 6, 3, 9, 2, 8, 11},
    {13, 11, 7, 14, 12, 1, 3, 9, 5, 0, 15, 4, 8, 6, 2, 10},
    {6, 15, 14, 9, 11, 3, 0, 8, 12, 2, 13, 7, 1, 4, 10, 5},
    {10, 2, 8, 4, 7, 6, 1, 5, 15, 11, 9, 14, 3, 12, 13, 0},
};

static uint32_t ror32(uint32_t x, unsigned n) { return (x >> n) | (x << (32u - n)); }

static uint32_t load32(const uint8_t* p) {
  return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

#define CPDIP_FW_B2S_G(a, b, c, d, x, y) \
  do {                                   \
    v[a] = v[a] + v[b] + (x);            \
    v[d] = ror32(v[d] ^ v[a], 16);       \
    v[c] = v[c] + v[d];                  \
    v[b] = ror32(v[b] ^ v[c], 12);       \
    v[a] = v[a] + v[b] + (y);            \
    v[d] = ror32(v[d] ^ v[a], 8);        \
    v[c] = v[c] + v[d];                  \
    v[b] = ror32(v[b] ^ v[c], 7);        \
  } while (0)

/* F: the block in s->b, `last` for the final one */
static void compress(cpdip_fw_blake2s_state* s, int last) {
  uint32_t v[16], m[16];
  int i;
  for (i = 0; i < 8; ++i) {
    v[i] = s->h[i];
    v[i + 8] = kIv[i];
  }
  v[12] ^= s->t[0];
  v[13] ^= s->t[1];
  if (last) v[14] = ~v[14];
  for (i = 0; i < 16; ++i) m[i] = load32(s->b + 4 * i);
    /* the ten rounds unrolled: each message index a constant the compiler
     * folds (no table lookups at run time) */
#define CPDIP_FW_B2S_ROUND(r)                                         \
  do {                                                                \
    CPDIP_FW_B2S_G(0, 4, 8, 12, m[kSigma[r][0]], m[kSigma[r][1]]);    \
    CPDIP_FW_B2S_G(1, 5, 9, 13, m[kSigma[r][2]], m[kSigma[r][3]]);    \
    CPDIP_FW_B2S_G(2, 6, 10, 14, m[kSigma[r][4]], m[kSigma[r][5]]);   \
    CPDIP_FW_B2S_G(3, 7, 11, 15, m[kSigma[r][6]], m[kSigma[r][7]]);   \
    CPDIP_FW_B2S_G(0, 5, 10, 15, m[kSigma[r][8]], m[kSigma[r][9]]);   \
    CPDIP_FW_B2S_G(1, 6, 11, 12, m[kSigma[r][10]], m[kSigma[r][11]]); \
    CPDIP_FW_B2S_G(2, 7, 8, 13, m[kSigma[r][12]], m[kSigma[r][13]]);  \
    CPDIP_FW_B2S_G(3, 4, 9, 14, m[kSigma[r][14]], m[kSigma[r][15]]);  \
  } while (0)
  CPDIP_FW_B2S_ROUND(0);
  CPDIP_FW_B2S_ROUND(1);
  CPDIP_FW_B2S_ROUND(2);
  CPDIP_FW_B2S_ROUND(3);
  CPDIP_FW_B2S_ROUND(4);
  CPDIP_FW_B2S_ROUND(5);
  CPDIP_FW_B2S_ROUND(6);
  CPDIP_FW_B2S_ROUND(7);
  CPDIP_FW_B2S_ROUND(8);
  CPDIP_FW_B2S_ROUND(9);
#undef CPDIP_FW_B2S_ROUND
  for (i = 0; i < 8; ++i) s->h[i] ^= v[i] ^ v[i + 8];
}

int cpdip_fw_blake2s_init(cpdip_fw_blake2s_state* s, size_t outlen, const uint8_t* key,
                          size_t keylen) {
  int i;
  if (outlen == 0 || outlen > 32 || keylen > 32 || (keylen > 0 && key == NULL)) {
    return CPDIP_FW_E_INVALID;
  }
  for (i = 0; i < 8; ++i) s->h[i] = kIv[i];
  s->h[0] ^= 0x01010000u ^ ((uint32_t)keylen << 8) ^ (uint32_t)outlen;
  s->t[0] = 0;
  s->t[1] = 0;
  s->c = 0;
  s->outlen = outlen;
  memset(s->b, 0, sizeof s->b);
  if (keylen > 0) {
    /* the key, padded with zeros to a block, is the message's first block */
    cpdip_fw_blake2s_update(s, key, keylen);
    s->c = 64;
  }
  return CPDIP_FW_OK;
}

void cpdip_fw_blake2s_update(cpdip_fw_blake2s_state* s, const uint8_t* in, size_t n) {
  size_t i;
  for (i = 0; i < n; ++i) {
    if (s->c == 64) {
      /* a full block is compressed only once more bytes come: the last
       * block, full or not, is the final one */
      s->t[0] += 64u;
      if (s->t[0] < 64u) ++s->t[1];
      compress(s, 0);
      s->c = 0;
    }
    s->b[s->c++] = in[i];
  }
}

void cpdip_fw_blake2s_final(cpdip_fw_blake2s_state* s, uint8_t* out) {
  size_t i;
  s->t[0] += (uint32_t)s->c;
  if (s->t[0] < (uint32_t)s->c) ++s->t[1];
  while (s->c < 64) s->b[s->c++] = 0;
  compress(s, 1);
  for (i = 0; i < s->outlen; ++i) out[i] = (uint8_t)(s->h[i >> 2] >> (8u * (i & 3u)));
}

int cpdip_fw_blake2s(uint8_t* out, size_t outlen, const uint8_t* key, size_t keylen,
                     const uint8_t* in, size_t n) {
  cpdip_fw_blake2s_state s;
  const int r = cpdip_fw_blake2s_init(&s, outlen, key, keylen);
  if (r != CPDIP_FW_OK) return r;
  cpdip_fw_blake2s_update(&s, in, n);
  cpdip_fw_blake2s_final(&s, out);
  return CPDIP_FW_OK;
}

int cpdip_fw_blake2s_key_init(cpdip_fw_blake2s_key* k, size_t outlen, const uint8_t* key,
                              size_t keylen) {
  cpdip_fw_blake2s_state* s = &k->keyed;
  if (keylen == 0) return CPDIP_FW_E_INVALID;
  if (cpdip_fw_blake2s_init(s, outlen, key, keylen) != CPDIP_FW_OK) return CPDIP_FW_E_INVALID;
  /* the key's block, not the last (a message follows) */
  s->t[0] = 64u;
  compress(s, 0);
  s->c = 0;
  return CPDIP_FW_OK;
}

int cpdip_fw_blake2s_keyed(const cpdip_fw_blake2s_key* k, const uint8_t* in, size_t n,
                           uint8_t* out) {
  cpdip_fw_blake2s_state s;
  if (n == 0) return CPDIP_FW_E_INVALID;
  s = k->keyed;
  cpdip_fw_blake2s_update(&s, in, n);
  cpdip_fw_blake2s_final(&s, out);
  return CPDIP_FW_OK;
}
