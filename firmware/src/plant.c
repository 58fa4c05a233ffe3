/* The rig's side of the protocol (plant.h). */
#include "cpdip_fw/plant.h"

static int same_peer(const cpdip_fw_peer* a, const cpdip_fw_peer* b) {
  uint8_t i;
  if (a->size != b->size) return 0;
  for (i = 0; i < a->size; ++i)
    if (a->bytes[i] != b->bytes[i]) return 0;
  return 1;
}

int cpdip_fw_plant_init(cpdip_fw_plant* p, const cpdip_fw_plant_config* config) {
  if (config->watchdog_periods < 1u || !(config->max_voltage_v > 0.0f)) return CPDIP_FW_E_INVALID;
  p->config = *config;
  p->has_peer = 0;
  p->peer.size = 0;
  cpdip_fw_window_reset(&p->window);
  p->armed = p->watchdog = p->released = 0;
  p->drive_v = 0.0f;
  p->applied_sequence = p->measurement_sequence = 0u;
  p->has_last_command = 0;
  p->last_command_period = 0u;
  p->counts.received = p->counts.applied = p->counts.late = p->counts.rejected = 0u;
  p->counts.watchdog_trips = 0u;
  p->counts.truncated = p->counts.receive_failed = p->counts.send_failed = 0u;
  p->counts.encoder_faults = p->counts.drive_failed = 0u;
  return CPDIP_FW_OK;
}

int cpdip_fw_plant_receive(cpdip_fw_plant* p, const uint8_t* bytes, size_t n,
                           const cpdip_fw_peer* from, uint64_t k) {
  cpdip_fw_command c;
  int from_peer, verdict;
  const float vmax = p->config.max_voltage_v;
  if (cpdip_fw_decode_command(bytes, n, &c) != CPDIP_FW_OK) {
    ++p->counts.rejected;
    return CPDIP_FW_PLANT_REJECTED;
  }
  /* another sender takes over only from a peer gone quiet for the watchdog's time */
  from_peer = p->has_peer && same_peer(from, &p->peer);
  if (!from_peer && p->has_peer && p->has_last_command &&
      k - p->last_command_period < p->config.watchdog_periods) {
    ++p->counts.rejected;
    return CPDIP_FW_PLANT_FOREIGN;
  }
  if (!from_peer) {
    p->has_peer = 1;
    p->peer = *from;
    cpdip_fw_window_reset(&p->window);
  }
  verdict = cpdip_fw_window_accept(&p->window, c.sequence);
  if (verdict == CPDIP_FW_SEQ_LATE) {
    ++p->counts.received;
    ++p->counts.late;
    return CPDIP_FW_PLANT_LATE;
  }
  /* a replay, or a command that is not a finite number (x - x is 0 only then) */
  if (verdict != CPDIP_FW_SEQ_NEWEST || !(c.command_v - c.command_v == 0.0f)) {
    ++p->counts.rejected;
    return CPDIP_FW_PLANT_REJECTED;
  }
  ++p->counts.received;
  ++p->counts.applied;
  p->has_last_command = 1;
  p->last_command_period = k;
  p->applied_sequence = c.sequence;
  p->armed = (c.flags & CPDIP_FW_FLAG_ARM) != 0u;
  if (p->armed) {
    p->watchdog = 0;
    p->released = 1;
    p->drive_v = c.command_v < -vmax ? -vmax : (vmax < c.command_v ? vmax : c.command_v);
  } else {
    p->drive_v = 0.0f;
  }
  return CPDIP_FW_PLANT_APPLIED;
}

int cpdip_fw_plant_watchdog(cpdip_fw_plant* p, uint64_t k) {
  if (p->armed && p->has_last_command && k - p->last_command_period >= p->config.watchdog_periods) {
    p->armed = 0;
    p->watchdog = 1;
    p->drive_v = 0.0f;
    ++p->counts.watchdog_trips;
    return 1;
  }
  return 0;
}

uint32_t cpdip_fw_plant_measure(cpdip_fw_plant* p, const int32_t counts[3], uint64_t time_ns,
                                int healthy, uint8_t out[CPDIP_FW_MEASUREMENT_SIZE]) {
  cpdip_fw_measurement m;
  m.sequence = ++p->measurement_sequence;
  m.status = (healthy ? CPDIP_FW_STATUS_HEALTHY : 0u) | (p->armed ? CPDIP_FW_STATUS_ARMED : 0u) |
             (p->watchdog ? CPDIP_FW_STATUS_WATCHDOG : 0u) |
             (p->released ? 0u : CPDIP_FW_STATUS_HELD);
  m.plant_time_ns = time_ns;
  m.counts[0] = counts[0];
  m.counts[1] = counts[1];
  m.counts[2] = counts[2];
  m.command_sequence = p->applied_sequence;
  m.applied_v = p->drive_v;
  cpdip_fw_encode_measurement(&m, out);
  return m.status;
}
