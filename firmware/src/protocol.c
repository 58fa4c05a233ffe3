/* The network plant protocol's codec (protocol.h). */
#include "cpdip_fw/protocol.h"

static void put16(uint8_t* p, uint16_t v) {
  p[0] = (uint8_t)v;
  p[1] = (uint8_t)(v >> 8);
}
static void put32(uint8_t* p, uint32_t v) {
  int i;
  for (i = 0; i < 4; ++i) p[i] = (uint8_t)(v >> (8 * i));
}
static void put64(uint8_t* p, uint64_t v) {
  int i;
  for (i = 0; i < 8; ++i) p[i] = (uint8_t)(v >> (8 * i));
}
static uint16_t get16(const uint8_t* p) { return (uint16_t)(p[0] | (p[1] << 8)); }
static uint32_t get32(const uint8_t* p) {
  uint32_t v = 0;
  int i;
  for (i = 0; i < 4; ++i) v |= (uint32_t)p[i] << (8 * i);
  return v;
}
static uint64_t get64(const uint8_t* p) {
  uint64_t v = 0;
  int i;
  for (i = 0; i < 8; ++i) v |= (uint64_t)p[i] << (8 * i);
  return v;
}
/* a float's bits through a union (C99 TC3 6.5.2.3: the bytes reinterpreted) */
static uint32_t float_bits(float f) {
  union {
    float f;
    uint32_t u;
  } x;
  x.f = f;
  return x.u;
}
static float bits_float(uint32_t u) {
  union {
    float f;
    uint32_t u;
  } x;
  x.u = u;
  return x.f;
}

uint32_t cpdip_fw_crc32(const uint8_t* bytes, size_t n) {
  uint32_t crc = 0xFFFFFFFFu;
  size_t i;
  int b;
  for (i = 0; i < n; ++i) {
    crc ^= bytes[i];
    for (b = 0; b < 8; ++b) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return crc ^ 0xFFFFFFFFu;
}

static void header(uint8_t* p, uint8_t type, uint16_t size, uint32_t seq) {
  put32(p, CPDIP_FW_MAGIC);
  p[4] = (uint8_t)CPDIP_FW_VERSION;
  p[5] = type;
  put16(p + 6, size);
  put32(p + 8, seq);
}

static int check_header(const uint8_t* p, size_t n, uint8_t type, size_t size) {
  if (n != size) return CPDIP_FW_DECODE_SIZE;
  if (get32(p) != CPDIP_FW_MAGIC) return CPDIP_FW_DECODE_MAGIC;
  if (p[4] != CPDIP_FW_VERSION) return CPDIP_FW_DECODE_VERSION;
  if (p[5] != type) return CPDIP_FW_DECODE_TYPE;
  if (get16(p + 6) != size) return CPDIP_FW_DECODE_SIZE;
  if (get32(p + size - 4) != cpdip_fw_crc32(p, size - 4)) return CPDIP_FW_DECODE_CRC;
  return CPDIP_FW_DECODE_OK;
}

void cpdip_fw_encode_measurement(const cpdip_fw_measurement* m,
                                 uint8_t out[CPDIP_FW_MEASUREMENT_SIZE]) {
  int i;
  header(out, (uint8_t)CPDIP_FW_TYPE_MEASUREMENT, (uint16_t)CPDIP_FW_MEASUREMENT_SIZE, m->sequence);
  put32(out + 12, m->status);
  put64(out + 16, m->plant_time_ns);
  for (i = 0; i < 3; ++i) put32(out + 24 + 4 * i, (uint32_t)m->counts[i]);
  put32(out + 36, m->command_sequence);
  put32(out + 40, float_bits(m->applied_v));
  put32(out + 44, cpdip_fw_crc32(out, 44));
}

void cpdip_fw_encode_command(const cpdip_fw_command* c, uint8_t out[CPDIP_FW_COMMAND_SIZE]) {
  header(out, (uint8_t)CPDIP_FW_TYPE_COMMAND, (uint16_t)CPDIP_FW_COMMAND_SIZE, c->sequence);
  put32(out + 12, c->flags);
  put64(out + 16, c->runner_time_ns);
  put32(out + 24, float_bits(c->command_v));
  put32(out + 28, cpdip_fw_crc32(out, 28));
}

int cpdip_fw_decode_measurement(const uint8_t* p, size_t n, cpdip_fw_measurement* out) {
  int i;
  const int e = check_header(p, n, (uint8_t)CPDIP_FW_TYPE_MEASUREMENT, CPDIP_FW_MEASUREMENT_SIZE);
  if (e != CPDIP_FW_DECODE_OK) return e;
  out->sequence = get32(p + 8);
  out->status = get32(p + 12);
  out->plant_time_ns = get64(p + 16);
  /* two's complement on the wire; the conversion of a value above INT32_MAX
   * is implementation-defined in C99, so it is done by arithmetic */
  for (i = 0; i < 3; ++i) {
    const uint32_t u = get32(p + 24 + 4 * i);
    out->counts[i] = u <= 0x7FFFFFFFu ? (int32_t)u : -(int32_t)(~u) - 1;
  }
  out->command_sequence = get32(p + 36);
  out->applied_v = bits_float(get32(p + 40));
  return CPDIP_FW_DECODE_OK;
}

int cpdip_fw_decode_command(const uint8_t* p, size_t n, cpdip_fw_command* out) {
  const int e = check_header(p, n, (uint8_t)CPDIP_FW_TYPE_COMMAND, CPDIP_FW_COMMAND_SIZE);
  if (e != CPDIP_FW_DECODE_OK) return e;
  out->sequence = get32(p + 8);
  out->flags = get32(p + 12);
  out->runner_time_ns = get64(p + 16);
  out->command_v = bits_float(get32(p + 24));
  return CPDIP_FW_DECODE_OK;
}

void cpdip_fw_window_reset(cpdip_fw_window* w) {
  w->any = 0;
  w->first = w->newest = 0;
  w->seen = 0;
}

int cpdip_fw_window_accept(cpdip_fw_window* w, uint32_t seq) {
  uint32_t ahead, behind;
  uint64_t bit;
  if (!w->any) {
    w->any = 1;
    w->first = w->newest = seq;
    w->seen = 1;
    return CPDIP_FW_SEQ_NEWEST;
  }
  /* serial-number arithmetic: seq is ahead when seq - newest, mod 2^32, is in (0, 2^31) */
  ahead = seq - w->newest;
  if (ahead != 0u && ahead < 0x80000000u) {
    w->seen = ahead >= 64u ? 0u : w->seen << ahead;
    w->seen |= 1u;
    w->newest = seq;
    return CPDIP_FW_SEQ_NEWEST;
  }
  behind = w->newest - seq; /* 0 (the newest itself) or 2^31 and more behind */
  if (behind >= 64u) return CPDIP_FW_SEQ_TOO_OLD;
  bit = (uint64_t)1u << behind;
  if (w->seen & bit) return CPDIP_FW_SEQ_DUPLICATE;
  w->seen |= bit;
  return CPDIP_FW_SEQ_LATE;
}
