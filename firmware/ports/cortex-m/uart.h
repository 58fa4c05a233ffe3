/* cpdip firmware, the Cortex-M port: the hardware layer's link over the
 * MPS2 boards' UART (Arm's CMSDK APB UART, which qemu models on mps2-an386
 * and mps2-an500), the datagrams framed by COBS (cpdip_fw/framing.h,
 * docs/protocol.md "Over a serial line"). The receive polls the UART, or,
 * once its interrupt is enabled, reads the ring the interrupt fills; the send
 * writes a byte at a time. A board with a FIFO or DMA (an STM32's USART)
 * keeps the same receive and send and fills them differently
 * (docs/firmware.md).
 *
 * The CMSDK UART is always 8N1, has no flow control and holds one byte each
 * way: a byte that arrives before the last one was read is lost (the
 * receiver's overrun, counted here). The interrupt keeps every byte; polled,
 * the line must be read at least once a byte time (11 us at 921600 baud).
 * Results follow error.h: 0 or a negative code. */
#ifndef CPDIP_FW_CORTEX_M_UART_H_
#define CPDIP_FW_CORTEX_M_UART_H_

#include <stddef.h>
#include <stdint.h>

#include "cpdip_fw/framing.h"
#include "cpdip_fw/hal.h"

/* UART0 of the MPS2 FPGA images AN386 and AN500 (their APB peripheral
 * map), and the APB clock the baud divider counts */
#define CPDIP_FW_MPS2_UART0 0x40004000u
#define CPDIP_FW_MPS2_APB_HZ 25000000u

/* the bytes received and not yet deframed: a ring the receive interrupt
 * fills (a power of two) */
#define CPDIP_FW_CMSDK_UART_RING 256u

typedef struct {
  uintptr_t base; /* the UART's registers */
  cpdip_fw_deframer deframer;
  /* the receive interrupt's ring: written by cpdip_fw_cmsdk_uart_irq alone
   * (head), read by the receive alone (tail) */
  uint8_t ring[CPDIP_FW_CMSDK_UART_RING];
  volatile uint32_t head, tail;
  volatile uint32_t ring_overflows; /* bytes the ring had no room for */
  int interrupts;                   /* the receive interrupt fills the ring */
  uint32_t overruns;    /* bytes the receiver lost (a byte came before the last was read) */
  uint32_t send_failed; /* frames not sent whole: the transmitter stayed full */
  uint32_t spin_limit;  /* polls of a full transmitter before a send gives up */
} cpdip_fw_cmsdk_uart;

/* Sets the UART at `base` to `baud` (the divider pclk_hz / baud, rounded,
 * which the UART requires to be at least 16) and enables its receiver and
 * transmitter. 0, or CPDIP_FW_E_INVALID for a rate the divider cannot make
 * (the UART then untouched). */
int cpdip_fw_cmsdk_uart_init(cpdip_fw_cmsdk_uart* u, uintptr_t base, uint32_t pclk_hz,
                             uint32_t baud);
/* Enables the UART's receive interrupt: from then on the interrupt's handler
 * (the board's vector for the UART's receive line calls
 * cpdip_fw_cmsdk_uart_irq) moves each byte into the ring as it comes, and the
 * receive reads the ring. The board enables the line in its NVIC. */
void cpdip_fw_cmsdk_uart_enable_interrupt(cpdip_fw_cmsdk_uart* u);
/* The receive interrupt's handler: every byte the UART holds into the ring
 * (those it has no room for counted in ring_overflows), the interrupt
 * cleared. */
void cpdip_fw_cmsdk_uart_irq(cpdip_fw_cmsdk_uart* u);
/* Whether a byte is waiting (in the ring, or in the UART when polled). */
int cpdip_fw_cmsdk_uart_pending(const cpdip_fw_cmsdk_uart* u);
/* Reads every byte the UART holds into the deframer until a frame
 * completes: the frame's datagram into buf, its length (more than cap: the
 * rest was cut off); CPDIP_FW_E_EMPTY when no whole frame has come yet.
 * Malformed frames are counted in u->deframer and skipped. Never blocks. */
long cpdip_fw_cmsdk_uart_receive(cpdip_fw_cmsdk_uart* u, uint8_t* buf, size_t cap);
/* Frames the datagram and writes the frame a byte at a time, each after the
 * transmitter has emptied (at most u->spin_limit polls each): CPDIP_FW_OK;
 * CPDIP_FW_E_INVALID for a datagram no frame carries; CPDIP_FW_E_LINK when
 * the transmitter stayed full (counted; the part of the frame that went out
 * is dropped as malformed by the other end). */
int cpdip_fw_cmsdk_uart_send(cpdip_fw_cmsdk_uart* u, const uint8_t* buf, size_t n);

/* The UART as a hardware layer's link (hal.h): its receive and send, one
 * peer (the line's other end: an empty address). Join it to the board's
 * encoders, drive and clock with cpdip_fw_hal_join. `u` must outlive the
 * link. */
cpdip_fw_link cpdip_fw_cmsdk_uart_as_link(cpdip_fw_cmsdk_uart* u);

#endif /* CPDIP_FW_CORTEX_M_UART_H_ */
