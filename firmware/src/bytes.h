/* The firmware's little-endian byte order on the wire, byte by byte (no
 * dependence on the host's order or alignment): the codecs' own, not part
 * of the interface (protocol.c, pil.c). */
#ifndef CPDIP_FW_SRC_BYTES_H_
#define CPDIP_FW_SRC_BYTES_H_

#include <stdint.h>

static inline void put16(uint8_t* p, uint16_t v) {
  p[0] = (uint8_t)v;
  p[1] = (uint8_t)(v >> 8);
}
static inline void put32(uint8_t* p, uint32_t v) {
  int i;
  for (i = 0; i < 4; ++i) p[i] = (uint8_t)(v >> (8 * i));
}
static inline void put64(uint8_t* p, uint64_t v) {
  int i;
  for (i = 0; i < 8; ++i) p[i] = (uint8_t)(v >> (8 * i));
}
static inline uint16_t get16(const uint8_t* p) { return (uint16_t)(p[0] | (p[1] << 8)); }
static inline uint32_t get32(const uint8_t* p) {
  uint32_t v = 0;
  int i;
  for (i = 0; i < 4; ++i) v |= (uint32_t)p[i] << (8 * i);
  return v;
}
static inline uint64_t get64(const uint8_t* p) {
  uint64_t v = 0;
  int i;
  for (i = 0; i < 8; ++i) v |= (uint64_t)p[i] << (8 * i);
  return v;
}
/* a float's bits through a union (C99 TC3 6.5.2.3: the bytes reinterpreted) */
static inline uint32_t float_bits(float f) {
  union {
    float f;
    uint32_t u;
  } x;
  x.f = f;
  return x.u;
}
static inline float bits_float(uint32_t u) {
  union {
    float f;
    uint32_t u;
  } x;
  x.u = u;
  return x.f;
}
/* a double's bits, the same way */
static inline uint64_t double_bits(double f) {
  union {
    double f;
    uint64_t u;
  } x;
  x.f = f;
  return x.u;
}
static inline double bits_double(uint64_t u) {
  union {
    double f;
    uint64_t u;
  } x;
  x.u = u;
  return x.f;
}

#endif /* CPDIP_FW_SRC_BYTES_H_ */
