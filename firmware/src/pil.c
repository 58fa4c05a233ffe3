/* Processor in the loop's messages (pil.h). */
#include "cpdip_fw/pil.h"

#include "bytes.h"
#include "cpdip_fw/protocol.h"

static size_t size_of(uint32_t type) {
  switch (type) {
    case CPDIP_FW_PIL_HELLO:
      return CPDIP_FW_PIL_HELLO_SIZE;
    case CPDIP_FW_PIL_STEP:
      return CPDIP_FW_PIL_STEP_SIZE;
    case CPDIP_FW_PIL_RESULT:
      return CPDIP_FW_PIL_RESULT_SIZE;
    case CPDIP_FW_PIL_FINISH:
      return CPDIP_FW_PIL_FINISH_SIZE;
    case CPDIP_FW_PIL_REPORT:
      return CPDIP_FW_PIL_REPORT_SIZE;
    default:
      return 0u;
  }
}

/* the bytes each type leaves 0 (pil.h's table), which a message must keep 0:
 * so that a decoded message encodes to the same bytes */
static int reserved_zero(const uint8_t* p) {
  switch (p[CPDIP_FW_PIL_AT_TYPE]) {
    case CPDIP_FW_PIL_HELLO:
    case CPDIP_FW_PIL_STEP:
      return p[7] == 0u;
    case CPDIP_FW_PIL_RESULT:
      return p[29] == 0u && p[30] == 0u && p[31] == 0u;
    default: /* finish, report */
      return p[6] == 0u && p[7] == 0u;
  }
}

long cpdip_fw_pil_encode(const cpdip_fw_pil_message* m, uint8_t* out, size_t cap) {
  const size_t n = size_of(m->type);
  size_t i;
  if (n == 0u || cap < n) return CPDIP_FW_E_INVALID;
  for (i = 0; i < n; ++i) out[i] = 0u;
  put32(out + CPDIP_FW_PIL_AT_MAGIC, CPDIP_FW_PIL_MAGIC);
  out[CPDIP_FW_PIL_AT_VERSION] = (uint8_t)CPDIP_FW_PIL_VERSION;
  out[CPDIP_FW_PIL_AT_TYPE] = m->type;
  switch (m->type) {
    case CPDIP_FW_PIL_HELLO:
      out[CPDIP_FW_PIL_HELLO_AT_REAL] = m->real_bytes;
      put32(out + CPDIP_FW_PIL_HELLO_AT_STATE, m->state_bytes);
      put32(out + CPDIP_FW_PIL_HELLO_AT_CAL_INSTRUCTIONS, m->calibration_instructions);
      put32(out + CPDIP_FW_PIL_HELLO_AT_CAL_TICKS, m->calibration_ticks);
      put32(out + CPDIP_FW_PIL_HELLO_AT_STACK, m->stack_bytes);
      put32(out + CPDIP_FW_PIL_HELLO_AT_CPUID, m->cpuid);
      break;
    case CPDIP_FW_PIL_STEP:
      out[CPDIP_FW_PIL_STEP_AT_FLAGS] = m->flags;
      put32(out + CPDIP_FW_PIL_STEP_AT_PERIOD, m->period);
      for (i = 0; i < 3; ++i)
        put32(out + CPDIP_FW_PIL_STEP_AT_COUNTS + 4 * i, (uint32_t)m->counts[i]);
      break;
    case CPDIP_FW_PIL_RESULT:
      out[CPDIP_FW_PIL_RESULT_AT_MODE] = m->mode;
      out[CPDIP_FW_PIL_RESULT_AT_TRIP] = m->trip;
      put32(out + CPDIP_FW_PIL_RESULT_AT_PERIOD, m->period);
      put64(out + CPDIP_FW_PIL_RESULT_AT_U, double_bits(m->u_v));
      put64(out + CPDIP_FW_PIL_RESULT_AT_U_CONTROLLER, double_bits(m->u_controller_v));
      out[CPDIP_FW_PIL_RESULT_AT_SATURATED] = m->saturated;
      put32(out + CPDIP_FW_PIL_RESULT_AT_TICKS, m->ticks);
      break;
    case CPDIP_FW_PIL_REPORT:
      put32(out + CPDIP_FW_PIL_REPORT_AT_STACK_USED, m->stack_used);
      break;
    default: /* finish: the header alone */
      break;
  }
  put32(out + n - 4u, cpdip_fw_crc32(out, n - 4u));
  return (long)n;
}

int cpdip_fw_pil_decode(const uint8_t* p, size_t n, cpdip_fw_pil_message* m) {
  cpdip_fw_pil_message d;
  size_t want, i;
  if (n < 8u || get32(p + CPDIP_FW_PIL_AT_MAGIC) != CPDIP_FW_PIL_MAGIC) return CPDIP_FW_E_MAGIC;
  if (p[CPDIP_FW_PIL_AT_VERSION] != CPDIP_FW_PIL_VERSION) return CPDIP_FW_E_VERSION;
  want = size_of(p[CPDIP_FW_PIL_AT_TYPE]);
  if (want == 0u) return CPDIP_FW_E_TYPE;
  if (n != want) return CPDIP_FW_E_SIZE;
  if (get32(p + n - 4u) != cpdip_fw_crc32(p, n - 4u)) return CPDIP_FW_E_CRC;
  if (!reserved_zero(p)) return CPDIP_FW_E_INVALID;
  {
    /* every field 0, then its type's */
    const cpdip_fw_pil_message zero = {0};
    d = zero;
  }
  d.type = p[CPDIP_FW_PIL_AT_TYPE];
  switch (d.type) {
    case CPDIP_FW_PIL_HELLO:
      d.real_bytes = p[CPDIP_FW_PIL_HELLO_AT_REAL];
      d.state_bytes = get32(p + CPDIP_FW_PIL_HELLO_AT_STATE);
      d.calibration_instructions = get32(p + CPDIP_FW_PIL_HELLO_AT_CAL_INSTRUCTIONS);
      d.calibration_ticks = get32(p + CPDIP_FW_PIL_HELLO_AT_CAL_TICKS);
      d.stack_bytes = get32(p + CPDIP_FW_PIL_HELLO_AT_STACK);
      d.cpuid = get32(p + CPDIP_FW_PIL_HELLO_AT_CPUID);
      break;
    case CPDIP_FW_PIL_STEP:
      d.flags = p[CPDIP_FW_PIL_STEP_AT_FLAGS];
      d.period = get32(p + CPDIP_FW_PIL_STEP_AT_PERIOD);
      for (i = 0; i < 3; ++i) d.counts[i] = (int32_t)get32(p + CPDIP_FW_PIL_STEP_AT_COUNTS + 4 * i);
      break;
    case CPDIP_FW_PIL_RESULT:
      d.mode = p[CPDIP_FW_PIL_RESULT_AT_MODE];
      d.trip = p[CPDIP_FW_PIL_RESULT_AT_TRIP];
      d.period = get32(p + CPDIP_FW_PIL_RESULT_AT_PERIOD);
      d.u_v = bits_double(get64(p + CPDIP_FW_PIL_RESULT_AT_U));
      d.u_controller_v = bits_double(get64(p + CPDIP_FW_PIL_RESULT_AT_U_CONTROLLER));
      d.saturated = p[CPDIP_FW_PIL_RESULT_AT_SATURATED];
      d.ticks = get32(p + CPDIP_FW_PIL_RESULT_AT_TICKS);
      break;
    case CPDIP_FW_PIL_REPORT:
      d.stack_used = get32(p + CPDIP_FW_PIL_REPORT_AT_STACK_USED);
      break;
    default:
      break;
  }
  *m = d;
  return CPDIP_FW_OK;
}
