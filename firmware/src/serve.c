/* The protocol's period over a board's hardware layer (hal.h). */
#include "cpdip_fw/hal.h"

uint32_t cpdip_fw_serve_period(cpdip_fw_plant* p, const cpdip_fw_hal* hal, uint64_t k) {
  uint8_t buf[64], out[CPDIP_FW_MEASUREMENT_SIZE];
  cpdip_fw_peer from;
  int32_t counts[3];
  int reads, healthy;
  long n;
  for (reads = 0; reads < 256 && (n = hal->receive(hal->context, buf, sizeof buf, &from)) >= 0;
       ++reads) {
    /* a datagram longer than the buffer was truncated: length 0 fails its size check */
    cpdip_fw_plant_receive(p, buf, n <= (long)sizeof buf ? (size_t)n : 0u, &from, k);
  }
  cpdip_fw_plant_watchdog(p, k);
  hal->write_drive(hal->context, p->drive_v);
  healthy = hal->read_encoders(hal->context, counts);
  if (!p->has_peer) return 0u;
  cpdip_fw_plant_measure(p, counts, hal->now_ns(hal->context), healthy, out);
  hal->send(hal->context, &p->peer, out, sizeof out);
  return (uint32_t)out[12] | ((uint32_t)out[13] << 8);
}
