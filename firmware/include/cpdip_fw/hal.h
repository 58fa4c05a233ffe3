/* cpdip firmware: the hardware layer a board provides (docs/firmware.md),
 * and the protocol's period over it. The plant side of the protocol
 * (plant.h) calls nothing else. */
#ifndef CPDIP_FW_HAL_H_
#define CPDIP_FW_HAL_H_

#include <stddef.h>
#include <stdint.h>

#include "cpdip_fw/error.h"
#include "cpdip_fw/plant.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Each function's results follow error.h: 0 or a negative code. A layer may
 * wrap another (the host's faults wrap its link: runtime/plant_faults.hpp). */
typedef struct {
  void* context; /* passed to every function */
  /* latch the three quadrature counters (cart, link 1, link 2; counts since
   * power-up, x4): CPDIP_FW_OK, or CPDIP_FW_E_ENCODER when an encoder
   * reports a fault */
  int (*read_encoders)(void* context, int32_t counts[3]);
  /* set the drive's command, V (already within its range): CPDIP_FW_OK, or
   * CPDIP_FW_E_DRIVE */
  int (*write_drive)(void* context, float volts);
  /* one queued datagram into buf: its whole length (more than cap: the rest
   * was cut off), CPDIP_FW_E_EMPTY when none is queued, or CPDIP_FW_E_LINK */
  long (*receive)(void* context, uint8_t* buf, size_t cap, cpdip_fw_peer* from);
  /* send one datagram: CPDIP_FW_OK, or CPDIP_FW_E_LINK when it did not go out */
  int (*send)(void* context, const cpdip_fw_peer* to, const uint8_t* buf, size_t n);
  /* a monotonic clock, ns */
  uint64_t (*now_ns)(void* context);
} cpdip_fw_hal;

/* A link: the receive and send of a hardware layer (a UDP socket, a serial
 * line, a board's UART), as in cpdip_fw_hal, apart from the board's
 * encoders, drive and clock. The ports make one of each of theirs
 * (cpdip_fw_udp_as_link, cpdip_fw_serial_as_link, cpdip_fw_cmsdk_uart_as_link). */
typedef struct {
  void* context; /* passed to both functions */
  long (*receive)(void* context, uint8_t* buf, size_t cap, cpdip_fw_peer* from);
  int (*send)(void* context, const cpdip_fw_peer* to, const uint8_t* buf, size_t n);
} cpdip_fw_link;

/* A hardware layer joined from a link and a board: receive and send those of
 * `link`, the encoders, the drive and the clock those of `board` (whose
 * receive and send are not used). cpdip_fw_hal_join fills *hal in, its
 * context `j`; j and board must outlive it. */
typedef struct {
  cpdip_fw_link link;
  const cpdip_fw_hal* board;
} cpdip_fw_joined;
void cpdip_fw_hal_join(cpdip_fw_joined* j, cpdip_fw_link link, const cpdip_fw_hal* board,
                       cpdip_fw_hal* hal);

/* the longest datagram a period reads whole (a longer one is truncated) */
#define CPDIP_FW_SERVE_BUFFER 64u

/* One period k of a network plant (docs/protocol.md, "Timing"): every
 * queued command (at most 256), the newest valid one applied; the watchdog;
 * the drive written; the encoders latched and sent to the peer. Called from
 * the board's 1 kHz timer. Each failure of the hardware layer is counted in
 * p->counts (truncated, receive_failed, send_failed, encoder_faults,
 * drive_failed) and the period goes on. Returns CPDIP_FW_OK, or the first
 * negative code a hardware call returned in it (CPDIP_FW_E_EMPTY, the end of
 * the queue, is none); *status (when not NULL): the status bits of the
 * measurement sent, 0 when none was (no peer yet). */
int cpdip_fw_serve_period(cpdip_fw_plant* p, const cpdip_fw_hal* hal, uint64_t k, uint32_t* status);

#ifdef __cplusplus
}
#endif

#endif /* CPDIP_FW_HAL_H_ */
