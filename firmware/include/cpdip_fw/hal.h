/* cpdip firmware: the hardware layer a board provides (docs/firmware.md),
 * and the protocol's period over it. The plant side of the protocol
 * (plant.h) calls nothing else. */
#ifndef CPDIP_FW_HAL_H_
#define CPDIP_FW_HAL_H_

#include <stddef.h>
#include <stdint.h>

#include "cpdip_fw/plant.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  void* context; /* passed to every function */
  /* latch the three quadrature counters (cart, link 1, link 2; counts since
   * power-up, x4): 1, or 0 when an encoder reports a fault */
  int (*read_encoders)(void* context, int32_t counts[3]);
  /* set the drive's command, V (already within its range) */
  void (*write_drive)(void* context, float volts);
  /* one queued datagram into buf (its length; more than cap: truncated), or -1 */
  long (*receive)(void* context, uint8_t* buf, size_t cap, cpdip_fw_peer* from);
  /* send one datagram: 1 sent, 0 not */
  int (*send)(void* context, const cpdip_fw_peer* to, const uint8_t* buf, size_t n);
  /* a monotonic clock, ns */
  uint64_t (*now_ns)(void* context);
} cpdip_fw_hal;

/* One period k of a network plant (docs/protocol.md, "Timing"): every
 * queued command (at most 256), the newest valid one applied; the watchdog;
 * the drive written; the encoders latched and sent to the peer. Called from
 * the board's 1 kHz timer. Returns the measurement's status bits. */
uint32_t cpdip_fw_serve_period(cpdip_fw_plant* p, const cpdip_fw_hal* hal, uint64_t k);

#ifdef __cplusplus
}
#endif

#endif /* CPDIP_FW_HAL_H_ */
