/* The MPS2 boards' CMSDK APB UART as a hardware layer's link (uart.h). The
 * registers are those of Arm's Cortex-M System Design Kit Technical
 * Reference Manual (DDI 0479), "APB UART". */
#include "uart.h"

/* the registers, 32 bits each, at these offsets from the base */
#define UART_DATA 0x000u     /* read: the received byte (clears RXFULL); write: send one */
#define UART_STATE 0x004u    /* TXFULL, RXFULL; the overruns (write 1 to clear) */
#define UART_CTRL 0x008u     /* TX_EN, RX_EN, RX_INTEN */
#define UART_INTCLEAR 0x00Cu /* write 1 to clear an interrupt */
#define UART_BAUDDIV 0x010u  /* the APB clock over the baud rate, >= 16 */

#define STATE_TXFULL 0x1u
#define STATE_RXFULL 0x2u
#define STATE_TXOVERRUN 0x4u
#define STATE_RXOVERRUN 0x8u
#define CTRL_TX_EN 0x1u
#define CTRL_RX_EN 0x2u
#define CTRL_RX_INTEN 0x8u
#define INT_RX 0x2u

static volatile uint32_t* reg(const cpdip_fw_cmsdk_uart* u, uint32_t offset) {
  return (volatile uint32_t*)(u->base + offset);
}

int cpdip_fw_cmsdk_uart_init(cpdip_fw_cmsdk_uart* u, uintptr_t base, uint32_t pclk_hz,
                             uint32_t baud) {
  uint32_t div;
  if (baud == 0u || pclk_hz == 0u) return CPDIP_FW_E_INVALID;
  div = (uint32_t)(((uint64_t)pclk_hz + baud / 2u) / baud);
  if (div < 16u || div > 0xFFFFFu) return CPDIP_FW_E_INVALID;
  u->base = base;
  cpdip_fw_deframer_reset(&u->deframer);
  u->overruns = 0u;
  u->send_failed = 0u;
  u->head = u->tail = 0u;
  u->ring_overflows = 0u;
  u->interrupts = 0;
  /* a frame's 66 bytes at most, each waited for at most this many polls:
   * several byte times at any core clock the boards run */
  u->spin_limit = 100000u;
  *reg(u, UART_BAUDDIV) = div;
  *reg(u, UART_STATE) = STATE_TXOVERRUN | STATE_RXOVERRUN;
  *reg(u, UART_CTRL) = CTRL_TX_EN | CTRL_RX_EN;
  return CPDIP_FW_OK;
}

void cpdip_fw_cmsdk_uart_enable_interrupt(cpdip_fw_cmsdk_uart* u) {
  u->interrupts = 1;
  *reg(u, UART_CTRL) = CTRL_TX_EN | CTRL_RX_EN | CTRL_RX_INTEN;
}

/* the overrun bit: a byte lost in the UART itself, counted and cleared */
static void check_overrun(cpdip_fw_cmsdk_uart* u, uint32_t state) {
  if (state & STATE_RXOVERRUN) {
    ++u->overruns;
    *reg(u, UART_STATE) = STATE_RXOVERRUN;
  }
}

void cpdip_fw_cmsdk_uart_irq(cpdip_fw_cmsdk_uart* u) {
  uint32_t state;
  *reg(u, UART_INTCLEAR) = INT_RX;
  while ((state = *reg(u, UART_STATE)) & STATE_RXFULL) {
    const uint8_t byte = (uint8_t)(*reg(u, UART_DATA) & 0xFFu);
    const uint32_t head = u->head;
    check_overrun(u, state);
    if (head - u->tail >= CPDIP_FW_CMSDK_UART_RING) {
      ++u->ring_overflows;
    } else {
      u->ring[head % CPDIP_FW_CMSDK_UART_RING] = byte;
      u->head = head + 1u;
    }
  }
  check_overrun(u, state);
}

int cpdip_fw_cmsdk_uart_pending(const cpdip_fw_cmsdk_uart* u) {
  if (u->interrupts) return u->head != u->tail;
  return (*reg(u, UART_STATE) & STATE_RXFULL) != 0u;
}

/* the next byte off the line, or -1 when none has come */
static int next_byte(cpdip_fw_cmsdk_uart* u) {
  if (u->interrupts) {
    const uint32_t tail = u->tail;
    uint8_t byte;
    if (tail == u->head) return -1;
    byte = u->ring[tail % CPDIP_FW_CMSDK_UART_RING];
    u->tail = tail + 1u;
    return byte;
  }
  {
    const uint32_t state = *reg(u, UART_STATE);
    check_overrun(u, state);
    if (!(state & STATE_RXFULL)) return -1;
    return (int)(*reg(u, UART_DATA) & 0xFFu);
  }
}

long cpdip_fw_cmsdk_uart_receive(cpdip_fw_cmsdk_uart* u, uint8_t* buf, size_t cap) {
  for (;;) {
    size_t n = 0u, i;
    const int byte = next_byte(u);
    if (byte < 0) return CPDIP_FW_E_EMPTY;
    if (cpdip_fw_deframer_push(&u->deframer, (uint8_t)byte, &n) == 1) {
      for (i = 0u; i < n && i < cap; ++i) buf[i] = u->deframer.buf[i];
      return (long)n;
    }
  }
}

int cpdip_fw_cmsdk_uart_send(cpdip_fw_cmsdk_uart* u, const uint8_t* buf, size_t n) {
  uint8_t frame[CPDIP_FW_FRAME_MAX];
  const long m = cpdip_fw_frame_encode(buf, n, frame, sizeof frame);
  long i;
  if (m < 0) return CPDIP_FW_E_INVALID;
  for (i = 0; i < m; ++i) {
    uint32_t spins = 0u;
    while (*reg(u, UART_STATE) & STATE_TXFULL) {
      if (++spins > u->spin_limit) {
        ++u->send_failed;
        return CPDIP_FW_E_LINK;
      }
    }
    *reg(u, UART_DATA) = frame[i];
  }
  return CPDIP_FW_OK;
}

static long link_receive(void* c, uint8_t* buf, size_t cap, cpdip_fw_peer* from) {
  const long n = cpdip_fw_cmsdk_uart_receive((cpdip_fw_cmsdk_uart*)c, buf, cap);
  if (n >= 0) from->size = 0u; /* the one peer: the line's other end */
  return n;
}
static int link_send(void* c, const cpdip_fw_peer* to, const uint8_t* buf, size_t n) {
  (void)to;
  return cpdip_fw_cmsdk_uart_send((cpdip_fw_cmsdk_uart*)c, buf, n);
}

cpdip_fw_link cpdip_fw_cmsdk_uart_as_link(cpdip_fw_cmsdk_uart* u) {
  cpdip_fw_link l;
  l.context = u;
  l.receive = link_receive;
  l.send = link_send;
  return l;
}
