/* cpdip firmware, the host port: the hardware layer's link and clock on a
 * POSIX machine (UDP sockets, CLOCK_MONOTONIC). `cpdip plant serve` runs the
 * firmware's period (hal.h) over it, with the simulated rig as the encoders
 * and the drive; a Linux board (a Raspberry Pi beside the rig) can too, with
 * its own. Results follow error.h: 0 or a negative code. */
#ifndef CPDIP_FW_HOST_UDP_H_
#define CPDIP_FW_HOST_UDP_H_

#include <stddef.h>
#include <stdint.h>

#include "cpdip_fw/hal.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  int fd;
} cpdip_fw_udp;

/* A non-blocking UDP socket bound to the sockaddr `addr` (IPv4 or IPv6; port
 * 0: any free port). 0, or minus the errno of the failed socket() or bind(). */
int cpdip_fw_udp_open(cpdip_fw_udp* u, const void* addr, unsigned addr_len);
void cpdip_fw_udp_close(cpdip_fw_udp* u);
/* the bound port, 0 when unknown */
uint16_t cpdip_fw_udp_port(const cpdip_fw_udp* u);
/* One queued datagram into buf: its whole length (more than cap: it was
 * truncated), CPDIP_FW_E_EMPTY when none is queued, CPDIP_FW_E_LINK on
 * another error of the socket. */
long cpdip_fw_udp_receive(cpdip_fw_udp* u, uint8_t* buf, size_t cap, cpdip_fw_peer* from);
/* CPDIP_FW_OK when the whole datagram went out, CPDIP_FW_E_LINK otherwise */
int cpdip_fw_udp_send(cpdip_fw_udp* u, const cpdip_fw_peer* to, const uint8_t* buf, size_t n);
/* CLOCK_MONOTONIC in ns */
uint64_t cpdip_fw_host_now_ns(void);

/* The socket as a hardware layer's link (hal.h): its receive and send, with
 * the sender's address as the peer. Join it to a board's encoders, drive and
 * clock with cpdip_fw_hal_join. `u` must outlive the link. */
cpdip_fw_link cpdip_fw_udp_as_link(cpdip_fw_udp* u);

#ifdef __cplusplus
}
#endif

#endif /* CPDIP_FW_HOST_UDP_H_ */
