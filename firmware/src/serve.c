/* The protocol's period over a board's hardware layer (hal.h). */
#include "cpdip_fw/hal.h"

/* the first failure of the period is its result */
static void first(int* result, int code) {
  if (code < 0 && *result == CPDIP_FW_OK) *result = code;
}

int cpdip_fw_serve_period(cpdip_fw_plant* p, const cpdip_fw_hal* hal, uint64_t k,
                          uint32_t* status) {
  uint8_t buf[CPDIP_FW_SERVE_BUFFER], out[CPDIP_FW_MEASUREMENT_SIZE];
  cpdip_fw_peer from;
  int32_t counts[3];
  int reads, result = CPDIP_FW_OK, rc;
  uint32_t bits = 0u;
  long n;
  counts[0] = counts[1] = counts[2] = 0; /* (a faulty encoder's layer may leave them) */
  for (reads = 0; reads < 256; ++reads) {
    n = hal->receive(hal->context, buf, sizeof buf, &from);
    if (n == CPDIP_FW_E_EMPTY) break;
    if (n < 0) {
      ++p->counts.receive_failed;
      first(&result, (int)n);
      break;
    }
    if (n > (long)sizeof buf) {
      /* cut off: length 0 fails its size check (rejected, counted) */
      ++p->counts.truncated;
      n = 0;
    }
    (void)cpdip_fw_plant_receive(p, buf, (size_t)n, &from, k); /* its verdict is counted */
  }
  (void)cpdip_fw_plant_watchdog(p, k); /* counted in watchdog_trips */
  rc = hal->write_drive(hal->context, p->drive_v);
  if (rc < 0) {
    ++p->counts.drive_failed;
    first(&result, rc);
  }
  rc = hal->read_encoders(hal->context, counts);
  if (rc < 0) {
    ++p->counts.encoder_faults;
    first(&result, rc);
  }
  if (p->has_peer) {
    bits = cpdip_fw_plant_measure(p, counts, hal->now_ns(hal->context), rc == CPDIP_FW_OK, out);
    const int sent = hal->send(hal->context, &p->peer, out, sizeof out);
    if (sent < 0) {
      ++p->counts.send_failed;
      first(&result, sent);
    }
  }
  if (status != NULL) *status = bits;
  return result;
}
