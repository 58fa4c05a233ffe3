/* The host port's serial line (serial.h): termios and COBS frames. */
#define _DEFAULT_SOURCE /* cfmakeraw, the speeds above B230400 */
#include "serial.h"

#include <errno.h>
#include <fcntl.h>
#include <string.h>
#include <termios.h>
#include <unistd.h>

unsigned long cpdip_fw_serial_speed(long baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
#ifdef B460800
    case 460800:
      return B460800;
#endif
#ifdef B500000
    case 500000:
      return B500000;
#endif
#ifdef B576000
    case 576000:
      return B576000;
#endif
#ifdef B921600
    case 921600:
      return B921600;
#endif
#ifdef B1000000
    case 1000000:
      return B1000000;
#endif
#ifdef B1152000
    case 1152000:
      return B1152000;
#endif
#ifdef B1500000
    case 1500000:
      return B1500000;
#endif
#ifdef B2000000
    case 2000000:
      return B2000000;
#endif
#ifdef B3000000
    case 3000000:
      return B3000000;
#endif
#ifdef B4000000
    case 4000000:
      return B4000000;
#endif
    default:
      return 0;
  }
}

int cpdip_fw_serial_open(cpdip_fw_serial* s, const char* path, long baud) {
  struct termios t;
  const speed_t speed = (speed_t)cpdip_fw_serial_speed(baud);
  static const uint8_t zero = 0u;
  memset(s, 0, sizeof *s);
  s->fd = -1;
  cpdip_fw_deframer_reset(&s->deframer);
  if (speed == 0) return CPDIP_FW_E_INVALID;
  s->fd = open(path, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (s->fd < 0) return -errno;
  if (!isatty(s->fd)) {
    close(s->fd);
    s->fd = -1;
    return -ENOTTY;
  }
  if (tcgetattr(s->fd, &t) != 0) {
    const int e = errno;
    close(s->fd);
    s->fd = -1;
    return -e;
  }
  /* raw: no echo, no line editing, no signals, no translation of bytes; 8
   * data bits, no parity, one stop bit, no flow control (hardware or
   * software), the modem's lines ignored. VMIN 1 with O_NONBLOCK: a read
   * with nothing there fails with EAGAIN (never blocks), and one that
   * returns 0 means the line hung up (with VMIN 0 it would return 0 for
   * both) */
  cfmakeraw(&t);
  t.c_cflag &= ~(tcflag_t)(PARENB | CSTOPB | CSIZE | CRTSCTS);
  t.c_cflag |= CS8 | CLOCAL | CREAD;
  t.c_iflag &= ~(tcflag_t)(IXON | IXOFF | IXANY);
  t.c_cc[VMIN] = 1;
  t.c_cc[VTIME] = 0;
  if (cfsetispeed(&t, speed) != 0 || cfsetospeed(&t, speed) != 0 ||
      tcsetattr(s->fd, TCSANOW, &t) != 0) {
    const int e = errno;
    close(s->fd);
    s->fd = -1;
    return -e;
  }
  tcflush(s->fd, TCIOFLUSH);
  /* (a lost zero is harmless: the first frame's own delimiter resyncs) */
  if (write(s->fd, &zero, 1) != 1) ++s->send_failed;
  return 0;
}

void cpdip_fw_serial_close(cpdip_fw_serial* s) {
  if (s->fd >= 0) close(s->fd);
  s->fd = -1;
}

long cpdip_fw_serial_receive(cpdip_fw_serial* s, uint8_t* buf, size_t cap) {
  for (;;) {
    while (s->in_at < s->in_n) {
      size_t n = 0;
      if (cpdip_fw_deframer_push(&s->deframer, s->in[s->in_at++], &n) == 1) {
        memcpy(buf, s->deframer.buf, n < cap ? n : cap);
        return (long)n;
      }
    }
    {
      const ssize_t got = read(s->fd, s->in, sizeof s->in);
      if (got > 0) {
        s->in_n = (size_t)got;
        s->in_at = 0;
        continue;
      }
      s->in_n = s->in_at = 0;
      if (got < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) {
        return CPDIP_FW_E_EMPTY;
      }
      /* 0: the line hung up; an error: the device failed or is gone */
      ++s->receive_failed;
      return CPDIP_FW_E_LINK;
    }
  }
}

int cpdip_fw_serial_send(cpdip_fw_serial* s, const uint8_t* buf, size_t n) {
  uint8_t frame[CPDIP_FW_FRAME_MAX];
  const long m = cpdip_fw_frame_encode(buf, n, frame, sizeof frame);
  if (m < 0) return CPDIP_FW_E_INVALID;
  if (write(s->fd, frame, (size_t)m) != (ssize_t)m) {
    ++s->send_failed;
    return CPDIP_FW_E_LINK;
  }
  return CPDIP_FW_OK;
}

static long link_receive(void* c, uint8_t* buf, size_t cap, cpdip_fw_peer* from) {
  const long n = cpdip_fw_serial_receive((cpdip_fw_serial*)c, buf, cap);
  if (n >= 0) from->size = 0u; /* the one peer: the line's other end */
  return n;
}
static int link_send(void* c, const cpdip_fw_peer* to, const uint8_t* buf, size_t n) {
  (void)to;
  return cpdip_fw_serial_send((cpdip_fw_serial*)c, buf, n);
}

cpdip_fw_link cpdip_fw_serial_as_link(cpdip_fw_serial* s) {
  cpdip_fw_link l;
  l.context = s;
  l.receive = link_receive;
  l.send = link_send;
  return l;
}
