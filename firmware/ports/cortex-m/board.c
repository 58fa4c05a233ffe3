/* The stub hardware layer (board.h). On a board (docs/firmware.md, an
 * STM32F4 as the example): read_encoders latches three timers in encoder
 * mode (TIM2, TIM3, TIM4: x4 quadrature, 32 or 16 bits extended in
 * software), write_drive sets a DAC or a PWM duty cycle through the drive's
 * +-10 V input stage, receive and send go through the Ethernet MAC's UDP
 * stack (lwIP's udp_recv callback into a queue, udp_sendto), now_ns reads a
 * free-running 64-bit timer. Here the link is a script and the encoders a
 * ramp, so that the period's logic runs on the target as it would there. */
#include "board.h"

#include "check.h"
#include "cpdip_fw/protocol.h"

typedef struct {
  uint64_t k;        /* the period the script is at */
  int32_t counts[3]; /* the encoders: a ramp */
  float drive_v;     /* what was written last */
  int writes, sends;
  uint8_t sent[CPDIP_FW_MEASUREMENT_SIZE];
  int queued; /* datagrams left to hand out this period */
  uint8_t queue[3][100];
  long lengths[3];
  /* faults to script: the next receive fails, sends fail, an encoder faults */
  int receive_fails, send_fails, encoder_fault;
} stub;

static int read_encoders(void* c, int32_t counts[3]) {
  stub* s = (stub*)c;
  int i;
  for (i = 0; i < 3; ++i) counts[i] = s->counts[i] = (int32_t)(s->k * (uint64_t)(i + 1));
  return s->encoder_fault ? CPDIP_FW_E_ENCODER : CPDIP_FW_OK;
}
static int write_drive(void* c, float volts) {
  stub* s = (stub*)c;
  s->drive_v = volts;
  ++s->writes;
  return CPDIP_FW_OK;
}
static long receive(void* c, uint8_t* buf, size_t cap, cpdip_fw_peer* from) {
  stub* s = (stub*)c;
  long n, i;
  const uint8_t* d;
  if (s->receive_fails) {
    s->receive_fails = 0;
    return CPDIP_FW_E_LINK;
  }
  if (s->queued == 0) return CPDIP_FW_E_EMPTY;
  --s->queued;
  d = s->queue[s->queued];
  n = s->lengths[s->queued];
  for (i = 0; i < n && i < (long)cap; ++i) buf[i] = d[i];
  from->size = 6;
  for (i = 0; i < 6; ++i) from->bytes[i] = (uint8_t)(10 + i); /* the runner's address */
  return n;
}
static int send(void* c, const cpdip_fw_peer* to, const uint8_t* buf, size_t n) {
  stub* s = (stub*)c;
  size_t i;
  (void)to;
  if (s->send_fails) return CPDIP_FW_E_LINK;
  for (i = 0; i < n && i < sizeof s->sent; ++i) s->sent[i] = buf[i];
  ++s->sends;
  return CPDIP_FW_OK;
}
static uint64_t now_ns(void* c) { return ((stub*)c)->k * 1000000u; }

static void queue_command(stub* s, uint32_t seq, int arm, float v) {
  cpdip_fw_command c;
  c.sequence = seq;
  c.flags = arm ? CPDIP_FW_FLAG_ARM : 0u;
  c.runner_time_ns = s->k * 1000000u;
  c.command_v = v;
  cpdip_fw_encode_command(&c, s->queue[s->queued]);
  s->lengths[s->queued] = CPDIP_FW_COMMAND_SIZE;
  ++s->queued;
}

int cpdip_board_tests(void (*say)(const char* line)) {
  stub s;
  cpdip_fw_hal hal;
  cpdip_fw_plant p;
  cpdip_fw_plant_config cfg;
  cpdip_fw_measurement m;
  uint32_t status = 0xFFFFFFFFu;
  int i, failures;
  cpdip_fw_check_begin(say);
  s.k = 0;
  s.writes = s.sends = s.queued = 0;
  s.receive_fails = s.send_fails = s.encoder_fault = 0;
  s.drive_v = -1.0f;
  hal.context = &s;
  hal.read_encoders = read_encoders;
  hal.write_drive = write_drive;
  hal.receive = receive;
  hal.send = send;
  hal.now_ns = now_ns;
  cfg.watchdog_periods = 20u;
  cfg.max_voltage_v = 10.0f;
  CPDIP_FW_CHECK(cpdip_fw_plant_init(&p, &cfg) == CPDIP_FW_OK, "init");
  /* period 0: no runner yet: 0 V, nothing sent */
  CPDIP_FW_CHECK(cpdip_fw_serve_period(&p, &hal, 0u, &status) == CPDIP_FW_OK && status == 0u &&
                     s.sends == 0 && s.drive_v == 0.0f,
                 "before a runner: 0 V and silence");
  /* period 1: a datagram too long for the buffer, a corrupt one, then an armed 2 V */
  s.k = 1;
  for (i = 0; i < 100; ++i) s.queue[0][i] = 0x43u;
  s.lengths[0] = 100;
  s.queued = 1;
  queue_command(&s, 1u, 1, 9.0f);
  s.queue[1][20] ^= 0x10u; /* a flipped bit */
  queue_command(&s, 2u, 1, 2.0f);
  CPDIP_FW_CHECK(cpdip_fw_serve_period(&p, &hal, 1u, &status) == CPDIP_FW_OK, "a period's result");
  CPDIP_FW_CHECK(status == (CPDIP_FW_STATUS_HEALTHY | CPDIP_FW_STATUS_ARMED), "armed status");
  CPDIP_FW_CHECK(s.drive_v == 2.0f && p.counts.rejected == 2u && p.counts.applied == 1u,
                 "the valid command drives, the two others are rejected and counted");
  CPDIP_FW_CHECK(p.counts.truncated == 1u, "the datagram over the buffer is counted truncated");
  CPDIP_FW_CHECK(cpdip_fw_decode_measurement(s.sent, sizeof s.sent, &m) == CPDIP_FW_OK &&
                     m.counts[0] == 1 && m.counts[2] == 3 && m.command_sequence == 2u &&
                     m.applied_v == 2.0f && m.plant_time_ns == 1000000u && m.status == status,
                 "the measurement sent, its status the one returned");
  /* periods 2..20 without a command: still 2 V; the 20th (21): 0 V */
  for (s.k = 2; s.k < 21; ++s.k) {
    CPDIP_FW_CHECK(cpdip_fw_serve_period(&p, &hal, s.k, NULL) == CPDIP_FW_OK, "a quiet period");
  }
  CPDIP_FW_CHECK(s.drive_v == 2.0f && p.armed, "driving through the 19th period without a command");
  CPDIP_FW_CHECK(cpdip_fw_serve_period(&p, &hal, 21u, &status) == CPDIP_FW_OK, "period 21");
  CPDIP_FW_CHECK(
      s.drive_v == 0.0f && status == (CPDIP_FW_STATUS_HEALTHY | CPDIP_FW_STATUS_WATCHDOG),
      "the watchdog zeroes the drive in the 20th period without a valid command");
  CPDIP_FW_CHECK(s.sends == 21 && s.writes == 22, "one measurement and one drive write a period");
  /* the hardware layer's failures: returned (the first of the period) and
   * counted, the period carried on */
  s.k = 22;
  s.receive_fails = 1;
  s.send_fails = 1;
  queue_command(&s, 3u, 1, 1.0f);
  CPDIP_FW_CHECK(cpdip_fw_serve_period(&p, &hal, 22u, &status) == CPDIP_FW_E_LINK,
                 "a failed receive is the period's result");
  CPDIP_FW_CHECK(p.counts.receive_failed == 1u && p.counts.send_failed == 1u && s.sends == 21 &&
                     s.writes == 23,
                 "a failed receive and send counted, the drive still written");
  s.k = 23;
  s.send_fails = 0;
  s.encoder_fault = 1;
  CPDIP_FW_CHECK(cpdip_fw_serve_period(&p, &hal, 23u, &status) == CPDIP_FW_E_ENCODER,
                 "an encoder's fault is the period's result");
  CPDIP_FW_CHECK(p.counts.encoder_faults == 1u && (status & CPDIP_FW_STATUS_HEALTHY) == 0u &&
                     p.counts.applied == 2u && s.drive_v == 1.0f && s.sends == 22,
                 "the command left queued is applied, the measurement sent not healthy");
  failures = cpdip_fw_check_failures();
  say(failures == 0 ? "board tests: all passed" : "board tests: FAILED");
  return failures;
}
