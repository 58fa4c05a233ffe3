/* The firmware's protocol tests (protocol_tests.h). The reference bytes are
 * not this code's: the two datagrams of fuzz/datagram_corpus, built by
 * Python's struct and zlib.crc32 from docs/protocol.md's tables, and the
 * CRC-32 check value of the standard (0xCBF43926 for "123456789"). */
#include "protocol_tests.h"

#include "check.h"

#include "cpdip_fw/plant.h"
#include "cpdip_fw/protocol.h"

/* fuzz/datagram_corpus/command.bin: sequence 8, armed, 2 ms, -1.25 V */
static const uint8_t kCommand[32] = {
    0x43, 0x50, 0x44, 0x50, 0x01, 0x02, 0x20, 0x00, 0x08, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00,
    0x80, 0x84, 0x1e, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xa0, 0xbf, 0xd8, 0x93, 0xac, 0xa2};
/* fuzz/datagram_corpus/measurement.bin: sequence 7, healthy and armed, 1 ms,
 * counts 120, -340, 5, command 6 applied, 1.5 V */
static const uint8_t kMeasurement[48] = {
    0x43, 0x50, 0x44, 0x50, 0x01, 0x01, 0x30, 0x00, 0x07, 0x00, 0x00, 0x00, 0x03, 0x00, 0x00, 0x00,
    0x40, 0x42, 0x0f, 0x00, 0x00, 0x00, 0x00, 0x00, 0x78, 0x00, 0x00, 0x00, 0xac, 0xfe, 0xff, 0xff,
    0x05, 0x00, 0x00, 0x00, 0x06, 0x00, 0x00, 0x00, 0x00, 0x00, 0xc0, 0x3f, 0x5a, 0xdc, 0x76, 0x83};

static int same(const uint8_t* a, const uint8_t* b, int n) {
  int i;
  for (i = 0; i < n; ++i)
    if (a[i] != b[i]) return 0;
  return 1;
}

static void codec(void) {
  static const uint8_t digits[9] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  cpdip_fw_command c;
  cpdip_fw_measurement m;
  uint8_t bytes[48], bad[48];
  int i;
  CPDIP_FW_CHECK(cpdip_fw_crc32(digits, 9) == 0xCBF43926u, "crc32 of 123456789 is not 0xCBF43926");
  CPDIP_FW_CHECK(cpdip_fw_decode_command(kCommand, 32, &c) == CPDIP_FW_OK,
                 "corpus command rejected");
  CPDIP_FW_CHECK(
      c.sequence == 8u && c.flags == 1u && c.runner_time_ns == 2000000u && c.command_v == -1.25f,
      "corpus command's fields");
  cpdip_fw_encode_command(&c, bytes);
  CPDIP_FW_CHECK(same(bytes, kCommand, 32), "command encoded differs from Python's bytes");
  CPDIP_FW_CHECK(cpdip_fw_decode_measurement(kMeasurement, 48, &m) == CPDIP_FW_OK,
                 "corpus measurement rejected");
  CPDIP_FW_CHECK(m.sequence == 7u && m.status == 3u && m.plant_time_ns == 1000000u &&
                     m.counts[0] == 120 && m.counts[1] == -340 && m.counts[2] == 5 &&
                     m.command_sequence == 6u && m.applied_v == 1.5f,
                 "corpus measurement's fields");
  cpdip_fw_encode_measurement(&m, bytes);
  CPDIP_FW_CHECK(same(bytes, kMeasurement, 48), "measurement encoded differs from Python's bytes");
  /* every check, in the order of docs/protocol.md */
  CPDIP_FW_CHECK(cpdip_fw_decode_command(kCommand, 31, &c) == CPDIP_FW_E_SIZE,
                 "truncated: not size");
  CPDIP_FW_CHECK(cpdip_fw_decode_command(kMeasurement, 48, &c) == CPDIP_FW_E_SIZE,
                 "a measurement as a command: not size");
  for (i = 0; i < 32; ++i) bad[i] = kCommand[i];
  bad[0] ^= 1u;
  CPDIP_FW_CHECK(cpdip_fw_decode_command(bad, 32, &c) == CPDIP_FW_E_MAGIC, "magic");
  bad[0] ^= 1u;
  bad[4] = 2u;
  CPDIP_FW_CHECK(cpdip_fw_decode_command(bad, 32, &c) == CPDIP_FW_E_VERSION, "version");
  bad[4] = 1u;
  bad[5] = 1u;
  CPDIP_FW_CHECK(cpdip_fw_decode_command(bad, 32, &c) == CPDIP_FW_E_TYPE, "type");
  bad[5] = 2u;
  bad[6] = 48u;
  CPDIP_FW_CHECK(cpdip_fw_decode_command(bad, 32, &c) == CPDIP_FW_E_SIZE, "size field");
  bad[6] = 32u;
  /* every single-bit flip of the body is caught by the CRC */
  for (i = 8 * 8; i < 28 * 8; ++i) {
    bad[i / 8] ^= (uint8_t)(1u << (i % 8));
    CPDIP_FW_CHECK(cpdip_fw_decode_command(bad, 32, &c) == CPDIP_FW_E_CRC, "a flipped bit passed");
    bad[i / 8] ^= (uint8_t)(1u << (i % 8));
  }
  CPDIP_FW_CHECK(cpdip_fw_decode_command(bad, 32, &c) == CPDIP_FW_OK, "restored command");
}

static void window(void) {
  cpdip_fw_window w;
  uint32_t s;
  cpdip_fw_window_reset(&w);
  CPDIP_FW_CHECK(cpdip_fw_window_accept(&w, 100u) == CPDIP_FW_SEQ_NEWEST, "first");
  CPDIP_FW_CHECK(cpdip_fw_window_accept(&w, 100u) == CPDIP_FW_SEQ_DUPLICATE, "duplicate");
  CPDIP_FW_CHECK(cpdip_fw_window_accept(&w, 102u) == CPDIP_FW_SEQ_NEWEST, "newer");
  CPDIP_FW_CHECK(cpdip_fw_window_accept(&w, 101u) == CPDIP_FW_SEQ_LATE, "late");
  CPDIP_FW_CHECK(cpdip_fw_window_accept(&w, 101u) == CPDIP_FW_SEQ_DUPLICATE, "late replayed");
  CPDIP_FW_CHECK(cpdip_fw_window_accept(&w, 102u - 64u) == CPDIP_FW_SEQ_TOO_OLD, "64 behind");
  CPDIP_FW_CHECK(cpdip_fw_window_accept(&w, 102u - 63u) == CPDIP_FW_SEQ_LATE, "63 behind");
  /* across the wrap of 32 bits (RFC 1982) */
  cpdip_fw_window_reset(&w);
  for (s = 0xFFFFFFF0u; s != 0x10u; ++s)
    CPDIP_FW_CHECK(cpdip_fw_window_accept(&w, s) == CPDIP_FW_SEQ_NEWEST, "wrap: newer");
  CPDIP_FW_CHECK(cpdip_fw_window_accept(&w, 0xFFFFFFFFu) == CPDIP_FW_SEQ_DUPLICATE, "wrap: replay");
  CPDIP_FW_CHECK(cpdip_fw_window_accept(&w, 0x8000000Fu) == CPDIP_FW_SEQ_TOO_OLD, "2^31 away");
}

static void command(cpdip_fw_plant* p, const cpdip_fw_peer* from, uint32_t seq, int arm, float v,
                    uint64_t k, int expect, const char* what) {
  cpdip_fw_command c;
  uint8_t b[32];
  c.sequence = seq;
  c.flags = arm ? CPDIP_FW_FLAG_ARM : 0u;
  c.runner_time_ns = k * 1000000u;
  c.command_v = v;
  cpdip_fw_encode_command(&c, b);
  CPDIP_FW_CHECK(cpdip_fw_plant_receive(p, b, 32, from, k) == expect, what);
}

static uint32_t status_of(cpdip_fw_plant* p) {
  static const int32_t counts[3] = {1, -2, 3};
  uint8_t b[48];
  cpdip_fw_measurement m;
  const uint32_t said = cpdip_fw_plant_measure(p, counts, 5u, 1, b);
  if (cpdip_fw_decode_measurement(b, 48, &m) != CPDIP_FW_OK) return 0xFFFFFFFFu;
  CPDIP_FW_CHECK(said == m.status, "the status returned is the status sent");
  return m.status;
}

static void plant(void) {
  cpdip_fw_plant p;
  cpdip_fw_plant_config cfg;
  cpdip_fw_peer a, b;
  const float zero = 0.0f;
  uint64_t k;
  uint8_t garbage[32];
  int i;
  a.size = b.size = 16;
  for (i = 0; i < 16; ++i) a.bytes[i] = b.bytes[i] = (uint8_t)i;
  b.bytes[3] = 99u; /* another port */
  cfg.watchdog_periods = 0u;
  cfg.max_voltage_v = 10.0f;
  CPDIP_FW_CHECK(cpdip_fw_plant_init(&p, &cfg) == CPDIP_FW_E_INVALID, "watchdog 0 accepted");
  cfg.watchdog_periods = 20u;
  CPDIP_FW_CHECK(cpdip_fw_plant_init(&p, &cfg) == CPDIP_FW_OK, "init");
  CPDIP_FW_CHECK(status_of(&p) == (CPDIP_FW_STATUS_HEALTHY | CPDIP_FW_STATUS_HELD),
                 "held before arming");
  /* garbage and truncated datagrams are rejected and counted, and act on nothing */
  for (i = 0; i < 32; ++i) garbage[i] = (uint8_t)(i * 37);
  CPDIP_FW_CHECK(cpdip_fw_plant_receive(&p, garbage, 32, &a, 0u) == CPDIP_FW_PLANT_REJECTED,
                 "garbage");
  CPDIP_FW_CHECK(cpdip_fw_plant_receive(&p, kCommand, 20, &a, 0u) == CPDIP_FW_PLANT_REJECTED,
                 "truncated");
  CPDIP_FW_CHECK(!p.has_peer && p.counts.rejected == 2u, "rejected before a peer");
  command(&p, &a, 1u, 1, 3.0f, 0u, CPDIP_FW_PLANT_APPLIED, "first armed command");
  CPDIP_FW_CHECK(p.armed && p.released && p.drive_v == 3.0f, "armed at 3 V");
  CPDIP_FW_CHECK(status_of(&p) == (CPDIP_FW_STATUS_HEALTHY | CPDIP_FW_STATUS_ARMED),
                 "armed status");
  command(&p, &a, 1u, 1, 5.0f, 1u, CPDIP_FW_PLANT_REJECTED, "replayed command");
  command(&p, &b, 9u, 1, 5.0f, 1u, CPDIP_FW_PLANT_FOREIGN, "foreign sender while the peer lives");
  CPDIP_FW_CHECK(p.drive_v == 3.0f && p.counts.rejected == 4u, "neither acted on");
  command(&p, &a, 3u, 1, 25.0f, 2u, CPDIP_FW_PLANT_APPLIED, "newer");
  CPDIP_FW_CHECK(p.drive_v == 10.0f, "clamped to +10 V");
  command(&p, &a, 2u, 1, -4.0f, 2u, CPDIP_FW_PLANT_LATE, "late: counted, not used");
  CPDIP_FW_CHECK(p.drive_v == 10.0f && p.counts.late == 1u, "late not used");
  command(&p, &a, 4u, 1, zero / zero, 3u, CPDIP_FW_PLANT_REJECTED, "NaN command");
  CPDIP_FW_CHECK(p.drive_v == 10.0f, "NaN not used");
  /* the watchdog: the last valid command in period 2 (period 3's was NaN);
   * the 19 periods 3..21 without one keep the drive, the 20th (22) zeroes it */
  for (k = 3u; k < 22u; ++k)
    CPDIP_FW_CHECK(cpdip_fw_plant_watchdog(&p, k) == 0, "watchdog too early");
  CPDIP_FW_CHECK(p.armed && p.drive_v == 10.0f, "still driving in the 19th period");
  CPDIP_FW_CHECK(cpdip_fw_plant_watchdog(&p, 22u) == 1,
                 "the watchdog did not fire in the 20th period");
  CPDIP_FW_CHECK(!p.armed && p.drive_v == 0.0f && p.counts.watchdog_trips == 1u,
                 "0 V after the watchdog");
  CPDIP_FW_CHECK(status_of(&p) == (CPDIP_FW_STATUS_HEALTHY | CPDIP_FW_STATUS_WATCHDOG),
                 "watchdog status");
  CPDIP_FW_CHECK(cpdip_fw_plant_watchdog(&p, 23u) == 0, "fires once");
  /* the peer gone quiet for the watchdog's time: another sender takes over */
  command(&p, &b, 1u, 1, -2.0f, 24u, CPDIP_FW_PLANT_APPLIED, "new peer after the watchdog");
  CPDIP_FW_CHECK(same(p.peer.bytes, b.bytes, 16) && p.drive_v == -2.0f && !p.watchdog,
                 "re-armed by b");
  command(&p, &a, 5u, 1, 1.0f, 25u, CPDIP_FW_PLANT_FOREIGN, "the old peer is foreign now");
  command(&p, &b, 2u, 0, 7.0f, 26u, CPDIP_FW_PLANT_APPLIED, "disarm");
  CPDIP_FW_CHECK(!p.armed && p.drive_v == 0.0f, "disarmed: 0 V");
}

int cpdip_fw_protocol_tests(void (*say)(const char* line)) {
  int failures;
  cpdip_fw_check_begin(say);
  codec();
  window();
  plant();
  failures = cpdip_fw_check_failures();
  say(failures == 0 ? "protocol tests: all passed" : "protocol tests: FAILED");
  return failures;
}
