/* cpdip firmware: the rig's side of the protocol (docs/protocol.md,
 * docs/firmware.md), in C99, over any hardware (hal.h): the peer rule, the
 * sequence window, the plant-side watchdog and the status bits. One
 * implementation: `cpdip plant serve` runs it over the host port, a board
 * over its own.
 *
 * Each period k (the caller's period index, which may jump after a stall):
 *   cpdip_fw_plant_receive   every queued command; the newest valid one counts
 *   cpdip_fw_plant_watchdog  no valid command for `watchdog_periods`: 0 V, disarmed
 *   (the drive holds cpdip_fw_plant_drive_v for the period)
 *   cpdip_fw_plant_measure   the encoders' counts as the measurement to send
 */
#ifndef CPDIP_FW_PLANT_H_
#define CPDIP_FW_PLANT_H_

#include <stddef.h>
#include <stdint.h>

#include "cpdip_fw/protocol.h"

#ifdef __cplusplus
extern "C" {
#endif

/* a sender's address as the port gives it (the host port: a sockaddr's bytes);
 * two are the same peer when their bytes are */
typedef struct {
  uint8_t bytes[28];
  uint8_t size;
} cpdip_fw_peer;

typedef struct {
  uint32_t watchdog_periods; /* >= 1; the protocol's 20 */
  float max_voltage_v;       /* the drive's range: commands are clamped to +-this */
} cpdip_fw_plant_config;

typedef struct {
  uint64_t received; /* valid commands from the peer, used or late */
  uint64_t applied;  /* used */
  uint64_t late;     /* valid, from the peer, older than the newest: counted, not used */
  uint64_t rejected; /* failed a check: size, magic, version, type, CRC, peer, replay, NaN */
  uint64_t watchdog_trips;
  /* the hardware layer's failures in the period (hal.h's cpdip_fw_serve_period) */
  uint64_t truncated;      /* datagrams longer than the period's buffer (also rejected) */
  uint64_t receive_failed; /* receives in error (CPDIP_FW_E_LINK): the period's reading ended */
  uint64_t send_failed;    /* measurements the link did not send */
  uint64_t encoder_faults; /* periods whose encoders reported a fault (sent not healthy) */
  uint64_t drive_failed;   /* periods whose drive did not take the command */
} cpdip_fw_plant_counts;

typedef struct {
  cpdip_fw_plant_config config;
  int has_peer;
  cpdip_fw_peer peer;
  cpdip_fw_window window;
  int armed;     /* the drive follows the commands */
  int watchdog;  /* the watchdog zeroed the drive; cleared by the next armed command */
  int released;  /* an armed command has come (the links are no longer held) */
  float drive_v; /* what the drive applies now, V */
  uint32_t applied_sequence, measurement_sequence;
  int has_last_command;
  uint64_t last_command_period; /* the period of the last valid command */
  cpdip_fw_plant_counts counts;
} cpdip_fw_plant;

/* what one datagram did (cpdip_fw_plant_receive's verdict, never negative) */
enum {
  CPDIP_FW_PLANT_APPLIED = 0,  /* the newest valid command: the drive follows it */
  CPDIP_FW_PLANT_LATE = 1,     /* valid but older than one applied */
  CPDIP_FW_PLANT_REJECTED = 2, /* malformed, corrupt, replayed or not finite */
  CPDIP_FW_PLANT_FOREIGN = 3   /* from another sender while the peer is live (rejected) */
};

/* CPDIP_FW_OK, or CPDIP_FW_E_INVALID when the configuration is (watchdog 0,
 * a range not > 0); every count zeroed */
int cpdip_fw_plant_init(cpdip_fw_plant* p, const cpdip_fw_plant_config* config);
/* One received datagram of n bytes from `from`, in period k: its verdict
 * (CPDIP_FW_PLANT_APPLIED, _LATE, _REJECTED or _FOREIGN), counted. */
int cpdip_fw_plant_receive(cpdip_fw_plant* p, const uint8_t* bytes, size_t n,
                           const cpdip_fw_peer* from, uint64_t k);
/* The watchdog at period k: armed with no valid command since k - watchdog_periods
 * or before: 0 V, disarmed, the watchdog bit set; returns 1 when it fired now. */
int cpdip_fw_plant_watchdog(cpdip_fw_plant* p, uint64_t k);
/* The measurement of this period into out: the counts, the plant's time, the
 * status bits, the command applied; its sequence number is the next. Returns
 * its status bits (CPDIP_FW_STATUS_*). */
uint32_t cpdip_fw_plant_measure(cpdip_fw_plant* p, const int32_t counts[3], uint64_t time_ns,
                                int healthy, uint8_t out[CPDIP_FW_MEASUREMENT_SIZE]);

#ifdef __cplusplus
}
#endif

#endif /* CPDIP_FW_PLANT_H_ */
