/* The stub hardware layer (board.h). On a board (docs/firmware.md, an
 * STM32F4 as the example): read_encoders latches three timers in encoder
 * mode (TIM2, TIM3, TIM4: x4 quadrature, 32 or 16 bits extended in
 * software), write_drive sets a DAC or a PWM duty cycle through the drive's
 * +-10 V input stage, receive and send go through the Ethernet MAC's UDP
 * stack (lwIP's udp_recv callback into a queue, udp_sendto), now_ns reads a
 * free-running 64-bit timer. Here the link is a script and the encoders a
 * ramp, so that the period's logic runs on the target as it would there. */
#include "board.h"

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
} stub;

static int read_encoders(void* c, int32_t counts[3]) {
  stub* s = (stub*)c;
  int i;
  for (i = 0; i < 3; ++i) counts[i] = s->counts[i] = (int32_t)(s->k * (uint64_t)(i + 1));
  return 1;
}
static void write_drive(void* c, float volts) {
  stub* s = (stub*)c;
  s->drive_v = volts;
  ++s->writes;
}
static long receive(void* c, uint8_t* buf, size_t cap, cpdip_fw_peer* from) {
  stub* s = (stub*)c;
  long n, i;
  const uint8_t* d;
  if (s->queued == 0) return -1;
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
  for (i = 0; i < n && i < sizeof s->sent; ++i) s->sent[i] = buf[i];
  ++s->sends;
  return 1;
}
static uint64_t now_ns(void* c) { return ((stub*)c)->k * 1000000u; }

static int failures;
static void (*out)(const char*);
static void check(int ok, const char* what) {
  if (!ok) {
    ++failures;
    out(what);
  }
}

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
  uint32_t status;
  int i;
  failures = 0;
  out = say;
  s.k = 0;
  s.writes = s.sends = s.queued = 0;
  s.drive_v = -1.0f;
  hal.context = &s;
  hal.read_encoders = read_encoders;
  hal.write_drive = write_drive;
  hal.receive = receive;
  hal.send = send;
  hal.now_ns = now_ns;
  cfg.watchdog_periods = 20u;
  cfg.max_voltage_v = 10.0f;
  cpdip_fw_plant_init(&p, &cfg);
  /* period 0: no runner yet: 0 V, nothing sent */
  check(cpdip_fw_serve_period(&p, &hal, 0u) == 0u && s.sends == 0 && s.drive_v == 0.0f,
        "before a runner: 0 V and silence");
  /* period 1: a datagram too long for the buffer, a corrupt one, then an armed 2 V */
  s.k = 1;
  for (i = 0; i < 100; ++i) s.queue[0][i] = 0x43u;
  s.lengths[0] = 100;
  s.queued = 1;
  queue_command(&s, 1u, 1, 9.0f);
  s.queue[1][20] ^= 0x10u; /* a flipped bit */
  queue_command(&s, 2u, 1, 2.0f);
  status = cpdip_fw_serve_period(&p, &hal, 1u);
  check(status == (CPDIP_FW_STATUS_HEALTHY | CPDIP_FW_STATUS_ARMED), "armed status");
  check(s.drive_v == 2.0f && p.counts.rejected == 2u && p.counts.applied == 1u,
        "the valid command drives, the two others are rejected and counted");
  check(cpdip_fw_decode_measurement(s.sent, sizeof s.sent, &m) == CPDIP_FW_DECODE_OK &&
            m.counts[0] == 1 && m.counts[2] == 3 && m.command_sequence == 2u &&
            m.applied_v == 2.0f && m.plant_time_ns == 1000000u,
        "the measurement sent");
  /* periods 2..20 without a command: still 2 V; the 20th (21): 0 V */
  for (s.k = 2; s.k < 21; ++s.k) cpdip_fw_serve_period(&p, &hal, s.k);
  check(s.drive_v == 2.0f && p.armed, "driving through the 19th period without a command");
  status = cpdip_fw_serve_period(&p, &hal, 21u);
  check(s.drive_v == 0.0f && status == (CPDIP_FW_STATUS_HEALTHY | CPDIP_FW_STATUS_WATCHDOG),
        "the watchdog zeroes the drive in the 20th period without a valid command");
  check(s.sends == 21 && s.writes == 22, "one measurement and one drive write a period");
  say(failures == 0 ? "board tests: all passed" : "board tests: FAILED");
  return failures;
}
