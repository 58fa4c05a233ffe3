/* The serial framing's tests (framing_tests.h). The reference frames are
 * not this code's: COBS's worked examples as the literature gives them
 * (Cheshire and Baker's encoding, as tabulated in Wikipedia's "Consistent
 * Overhead Byte Stuffing"), each a datagram and its encoding by hand; the
 * protocol's two reference datagrams of fuzz/datagram_corpus. */
#include "framing_tests.h"

#include "check.h"

#include "cpdip_fw/framing.h"
#include "cpdip_fw/protocol.h"

typedef struct {
  uint8_t in[8];
  size_t n;
  uint8_t out[10]; /* the delimiter included */
  size_t m;
} example;

static const example kExamples[] = {
    {{0x00}, 1, {0x01, 0x01, 0x00}, 3},
    {{0x00, 0x00}, 2, {0x01, 0x01, 0x01, 0x00}, 4},
    {{0x00, 0x11, 0x00}, 3, {0x01, 0x02, 0x11, 0x01, 0x00}, 5},
    {{0x11, 0x22, 0x00, 0x33}, 4, {0x03, 0x11, 0x22, 0x02, 0x33, 0x00}, 6},
    {{0x11, 0x22, 0x33, 0x44}, 4, {0x05, 0x11, 0x22, 0x33, 0x44, 0x00}, 6},
    {{0x11, 0x00, 0x00, 0x00}, 4, {0x02, 0x11, 0x01, 0x01, 0x01, 0x00}, 6},
};

static int same(const uint8_t* a, const uint8_t* b, size_t n) {
  size_t i;
  for (i = 0; i < n; ++i)
    if (a[i] != b[i]) return 0;
  return 1;
}

/* feeds n bytes; the number of frames completed, the last one's length in
 * *last, the malformed ones in *bad */
static int feed(cpdip_fw_deframer* d, const uint8_t* bytes, size_t n, size_t* last, int* bad) {
  int frames = 0;
  size_t i;
  for (i = 0; i < n; ++i) {
    size_t got = 0;
    const int r = cpdip_fw_deframer_push(d, bytes[i], &got);
    if (r == 1) {
      ++frames;
      *last = got;
    } else if (r < 0) {
      ++*bad;
    }
  }
  return frames;
}

static void examples(void) {
  size_t e;
  for (e = 0; e < sizeof kExamples / sizeof kExamples[0]; ++e) {
    const example* x = &kExamples[e];
    uint8_t out[CPDIP_FW_FRAME_MAX];
    cpdip_fw_deframer d;
    size_t last = 0;
    int bad = 0;
    const long m = cpdip_fw_frame_encode(x->in, x->n, out, sizeof out);
    CPDIP_FW_CHECK(m == (long)x->m && same(out, x->out, x->m), "a COBS example encodes as given");
    CPDIP_FW_CHECK(m == (long)CPDIP_FW_FRAME_SIZE(x->n), "a frame is its datagram and 2 bytes");
    cpdip_fw_deframer_reset(&d);
    CPDIP_FW_CHECK(feed(&d, x->out, x->m, &last, &bad) == 1 && bad == 0 && last == x->n &&
                       same(d.buf, x->in, x->n),
                   "a COBS example decodes to its datagram");
  }
}

static void datagrams(void) {
  cpdip_fw_command c;
  cpdip_fw_measurement m;
  uint8_t cmd[CPDIP_FW_COMMAND_SIZE], meas[CPDIP_FW_MEASUREMENT_SIZE];
  uint8_t line[2 * CPDIP_FW_FRAME_MAX + 1];
  cpdip_fw_deframer d;
  size_t last = 0, i;
  int bad = 0;
  long a, b;
  c.sequence = 8;
  c.flags = CPDIP_FW_FLAG_ARM;
  c.runner_time_ns = 2000000u;
  c.command_v = -1.25f;
  cpdip_fw_encode_command(&c, cmd);
  m.sequence = 7;
  m.status = CPDIP_FW_STATUS_HEALTHY | CPDIP_FW_STATUS_ARMED;
  m.plant_time_ns = 1000000u;
  m.counts[0] = 120;
  m.counts[1] = -340;
  m.counts[2] = 5;
  m.command_sequence = 6;
  m.applied_v = 1.5f;
  cpdip_fw_encode_measurement(&m, meas);
  /* a zero first (a sender's flush: skipped), then both frames back to back */
  line[0] = 0u;
  a = cpdip_fw_frame_encode(cmd, sizeof cmd, line + 1, sizeof line - 1);
  b = cpdip_fw_frame_encode(meas, sizeof meas, line + 1 + a, sizeof line - 1 - (size_t)a);
  CPDIP_FW_CHECK(
      a == (long)CPDIP_FW_FRAME_SIZE(sizeof cmd) && b == (long)CPDIP_FW_FRAME_SIZE(sizeof meas),
      "each datagram's frame is 2 bytes longer");
  for (i = 1; i + 1 < (size_t)(1 + a + b); ++i) {
    if (i != (size_t)a) CPDIP_FW_CHECK(line[i] != 0u, "no zero inside a frame");
  }
  cpdip_fw_deframer_reset(&d);
  CPDIP_FW_CHECK(feed(&d, line, 1 + (size_t)a, &last, &bad) == 1 && last == sizeof cmd &&
                     same(d.buf, cmd, sizeof cmd),
                 "the command comes out of its frame");
  CPDIP_FW_CHECK(feed(&d, line + 1 + a, (size_t)b, &last, &bad) == 1 && last == sizeof meas &&
                     same(d.buf, meas, sizeof meas),
                 "the measurement comes out of its frame");
  CPDIP_FW_CHECK(bad == 0 && d.frames == 2u && d.truncated == 0u && d.oversize == 0u,
                 "two frames, none malformed");
}

static void refusals(void) {
  uint8_t big[CPDIP_FW_FRAME_MAX_DATAGRAM + 1];
  uint8_t out[CPDIP_FW_FRAME_MAX + 1];
  size_t i;
  for (i = 0; i < sizeof big; ++i) big[i] = (uint8_t)(i + 1u);
  for (i = 0; i < sizeof out; ++i) out[i] = 0xA5u;
  CPDIP_FW_CHECK(cpdip_fw_frame_encode(big, 0, out, sizeof out) == CPDIP_FW_E_INVALID,
                 "no frame of no datagram");
  CPDIP_FW_CHECK(cpdip_fw_frame_encode(big, sizeof big, out, sizeof out) == CPDIP_FW_E_INVALID,
                 "no frame over the longest datagram");
  CPDIP_FW_CHECK(
      cpdip_fw_frame_encode(big, 10, out, CPDIP_FW_FRAME_SIZE(10) - 1u) == CPDIP_FW_E_INVALID,
      "no frame into too little room");
  for (i = 0; i < sizeof out; ++i)
    CPDIP_FW_CHECK(out[i] == 0xA5u, "a refused frame writes nothing");
  CPDIP_FW_CHECK(cpdip_fw_frame_encode(big, CPDIP_FW_FRAME_MAX_DATAGRAM, out,
                                       CPDIP_FW_FRAME_SIZE(CPDIP_FW_FRAME_MAX_DATAGRAM)) ==
                     (long)CPDIP_FW_FRAME_MAX,
                 "the longest datagram fits CPDIP_FW_FRAME_MAX");
}

static void damage(void) {
  static const uint8_t payload[4] = {0x11, 0x22, 0x00, 0x33};
  uint8_t frame[CPDIP_FW_FRAME_MAX];
  uint8_t line[3 * CPDIP_FW_FRAME_MAX];
  cpdip_fw_deframer d;
  size_t last = 0, i, w = 0;
  int bad = 0, frames;
  const long m = cpdip_fw_frame_encode(payload, sizeof payload, frame, sizeof frame);
  /* cut short: the frame's last data byte lost, so the delimiter lands
   * inside its block; the next frame whole */
  for (i = 0; i < (size_t)m; ++i)
    if (i != (size_t)m - 2u) line[w++] = frame[i];
  for (i = 0; i < (size_t)m; ++i) line[w++] = frame[i];
  cpdip_fw_deframer_reset(&d);
  frames = feed(&d, line, w, &last, &bad);
  CPDIP_FW_CHECK(frames == 1 && bad == 1 && d.truncated == 1u && last == sizeof payload &&
                     same(d.buf, payload, sizeof payload),
                 "a frame cut short is counted and the next one decodes");
  /* too long: 70 bytes without a zero, then a frame */
  w = 0;
  line[w++] = 0xFFu;
  for (i = 0; i < 70u; ++i) line[w++] = (uint8_t)(0x41u + i % 26u);
  line[w++] = 0u;
  for (i = 0; i < (size_t)m; ++i) line[w++] = frame[i];
  cpdip_fw_deframer_reset(&d);
  bad = 0;
  frames = feed(&d, line, w, &last, &bad);
  CPDIP_FW_CHECK(
      frames == 1 && bad == 1 && d.oversize == 1u && d.discarded > 0u && last == sizeof payload,
      "a frame over the longest is dropped to its delimiter, the next decodes");
  /* a frame of no datagram (01 00) and zeros in a row */
  w = 0;
  line[w++] = 0u;
  line[w++] = 0u;
  line[w++] = 0x01u;
  line[w++] = 0u;
  cpdip_fw_deframer_reset(&d);
  bad = 0;
  frames = feed(&d, line, w, &last, &bad);
  CPDIP_FW_CHECK(frames == 0 && bad == 1 && d.truncated == 1u,
                 "zeros in a row are skipped, a frame of no datagram is malformed");
}

/* any bytes: a frame is never longer than the longest datagram, and the
 * counts add up (a linear congruential generator: the same bytes on every
 * port) */
static void noise(void) {
  uint32_t x = 12345u;
  cpdip_fw_deframer d;
  long i;
  int over = 0;
  uint32_t zeros = 0, frames = 0, malformed = 0;
  cpdip_fw_deframer_reset(&d);
  for (i = 0; i < 200000L; ++i) {
    size_t got = 0;
    uint8_t byte;
    int r;
    x = x * 1664525u + 1013904223u;
    byte = (uint8_t)(x >> 24);
    if ((x & 0x3Fu) == 0u) byte = 0u; /* a zero every 64 bytes or so */
    zeros += byte == 0u;
    r = cpdip_fw_deframer_push(&d, byte, &got);
    if (r == 1) {
      ++frames;
      if (got == 0u || got > CPDIP_FW_FRAME_MAX_DATAGRAM) over = 1;
    } else if (r < 0) {
      ++malformed;
    } else if (r != 0) {
      over = 1;
    }
  }
  CPDIP_FW_CHECK(!over, "noise never decodes past the longest datagram");
  CPDIP_FW_CHECK(frames == d.frames && malformed == d.truncated + d.oversize,
                 "every frame and every malformed one counted");
  CPDIP_FW_CHECK(d.frames + d.truncated <= zeros, "no more frames than delimiters");
}

int cpdip_fw_framing_tests(void (*say)(const char* line)) {
  int failures;
  cpdip_fw_check_begin(say);
  examples();
  datagrams();
  refusals();
  damage();
  noise();
  failures = cpdip_fw_check_failures();
  say(failures == 0 ? "framing tests: all passed" : "framing tests: FAILED");
  return failures;
}
