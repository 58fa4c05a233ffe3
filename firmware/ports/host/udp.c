/* The host port (udp.h): POSIX sockets and clock. */
#define _POSIX_C_SOURCE 200809L
#include "udp.h"

#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

int cpdip_fw_udp_open(cpdip_fw_udp* u, const void* addr, unsigned addr_len) {
  const struct sockaddr* a = (const struct sockaddr*)addr;
  int flags;
  u->fd = socket(a->sa_family, SOCK_DGRAM, 0);
  if (u->fd < 0) return -errno;
  flags = fcntl(u->fd, F_GETFL, 0);
  if (flags < 0 || fcntl(u->fd, F_SETFL, flags | O_NONBLOCK) != 0 ||
      fcntl(u->fd, F_SETFD, FD_CLOEXEC) != 0 || bind(u->fd, a, (socklen_t)addr_len) != 0) {
    const int e = errno;
    close(u->fd);
    u->fd = -1;
    return -e;
  }
  return 0;
}

void cpdip_fw_udp_close(cpdip_fw_udp* u) {
  if (u->fd >= 0) close(u->fd);
  u->fd = -1;
}

uint16_t cpdip_fw_udp_port(const cpdip_fw_udp* u) {
  struct sockaddr_storage a;
  socklen_t len = sizeof(a);
  if (getsockname(u->fd, (struct sockaddr*)&a, &len) != 0) return 0;
  if (a.ss_family == AF_INET6) return ntohs(((const struct sockaddr_in6*)&a)->sin6_port);
  return ntohs(((const struct sockaddr_in*)&a)->sin_port);
}

long cpdip_fw_udp_receive(cpdip_fw_udp* u, uint8_t* buf, size_t cap, cpdip_fw_peer* from) {
  struct sockaddr_storage a;
  socklen_t len = sizeof(a);
  const ssize_t n = recvfrom(u->fd, buf, cap, MSG_DONTWAIT | MSG_TRUNC, (struct sockaddr*)&a, &len);
  if (n < 0) return errno == EAGAIN || errno == EWOULDBLOCK ? CPDIP_FW_E_EMPTY : CPDIP_FW_E_LINK;
  if (len > sizeof(from->bytes)) len = sizeof(from->bytes);
  memcpy(from->bytes, &a, len);
  from->size = (uint8_t)len;
  return (long)n;
}

int cpdip_fw_udp_send(cpdip_fw_udp* u, const cpdip_fw_peer* to, const uint8_t* buf, size_t n) {
  struct sockaddr_storage a;
  memset(&a, 0, sizeof(a));
  memcpy(&a, to->bytes, to->size);
  return sendto(u->fd, buf, n, MSG_DONTWAIT, (const struct sockaddr*)&a, to->size) == (ssize_t)n
             ? CPDIP_FW_OK
             : CPDIP_FW_E_LINK;
}

uint64_t cpdip_fw_host_now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (uint64_t)t.tv_sec * 1000000000u + (uint64_t)t.tv_nsec;
}

static long link_receive(void* c, uint8_t* buf, size_t cap, cpdip_fw_peer* from) {
  return cpdip_fw_udp_receive((cpdip_fw_udp*)c, buf, cap, from);
}
static int link_send(void* c, const cpdip_fw_peer* to, const uint8_t* buf, size_t n) {
  return cpdip_fw_udp_send((cpdip_fw_udp*)c, to, buf, n);
}

cpdip_fw_link cpdip_fw_udp_as_link(cpdip_fw_udp* u) {
  cpdip_fw_link l;
  l.context = u;
  l.receive = link_receive;
  l.send = link_send;
  return l;
}
