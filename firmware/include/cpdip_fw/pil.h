/* cpdip firmware: processor in the loop (docs/codegen.md, "Processor in the
 * loop"), in C99. The host simulates the rig; the target (a board, or the
 * emulated one) runs the generated controller. Each period
 * the host sends the encoders' counts and the target answers with what the
 * controller computed from them, so the target's commands move the
 * simulated rig: the controller is in the loop.
 *
 * The messages are datagrams of their own (magic "CPIL"), framed on the
 * serial line as the protocol's are (framing.h), little-endian byte by
 * byte, each ending with the CRC-32 (protocol.h) of the bytes before it:
 *
 *   hello (target -> host, once, 32 bytes)   step (host -> target, 28 bytes)
 *    0 u32 magic "CPIL"                        0 u32 magic "CPIL"
 *    4 u8  version = 1                         4 u8  version = 1
 *    5 u8  type = 1                            5 u8  type = 2
 *    6 u8  the controller's real: 4 or 8       6 u8  flags: 1 healthy, 2 reset, 4 arm
 *    7 u8  0                                   7 u8  0
 *    8 u32 the controller's state, bytes       8 u32 period
 *   12 u32 calibration: instructions          12 i32 counts[3]: cart, link 1, link 2
 *   16 u32 calibration: SysTick ticks         24 u32 CRC-32 of bytes 0..23
 *   20 u32 the stack's size, bytes
 *   24 u32 the core's CPUID register
 *   28 u32 CRC-32 of bytes 0..27
 *
 *   result (target -> host, 40 bytes)        finish (host -> target, 12 bytes)
 *    0 u32 magic, 4 version, 5 type = 3        0 u32 magic, 4 version, 5 type = 4
 *    6 u8  mode, 7 u8 trip (the generated      6 u16 0
 *          code's enums after the step)        8 u32 CRC-32 of bytes 0..7
 *    8 u32 period
 *   12 f64 u_v, to the drive, V               report (target -> host, 16 bytes)
 *   20 f64 u_controller_v, after its limits    0 u32 magic, 4 version, 5 type = 5
 *   28 u8  saturated, 29..31 0                 6 u16 0
 *   32 u32 SysTick ticks the step took         8 u32 the stack used, bytes (its high-water mark)
 *   36 u32 CRC-32 of bytes 0..35              12 u32 CRC-32 of bytes 0..11
 *
 * A float controller's commands travel widened to double (exactly), so a
 * double controller's arrive bit for bit. A step's flags: reset (the
 * controller reset on these counts before the step), arm (armed before the
 * step), healthy (the encoders read without fault). The target answers each
 * step with one result, and a finish with its report, then stops. */
#ifndef CPDIP_FW_PIL_H_
#define CPDIP_FW_PIL_H_

#include <stddef.h>
#include <stdint.h>

#include "cpdip_fw/error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CPDIP_FW_PIL_MAGIC 0x4C495043u /* "CPIL" as bytes on the wire */
#define CPDIP_FW_PIL_VERSION 1u

#define CPDIP_FW_PIL_HELLO 1u
#define CPDIP_FW_PIL_STEP 2u
#define CPDIP_FW_PIL_RESULT 3u
#define CPDIP_FW_PIL_FINISH 4u
#define CPDIP_FW_PIL_REPORT 5u

#define CPDIP_FW_PIL_HELLO_SIZE 32u
#define CPDIP_FW_PIL_STEP_SIZE 28u
#define CPDIP_FW_PIL_RESULT_SIZE 40u
#define CPDIP_FW_PIL_FINISH_SIZE 12u
#define CPDIP_FW_PIL_REPORT_SIZE 16u
#define CPDIP_FW_PIL_MAX_SIZE 40u

/* the fields' byte offsets, the table above's */
#define CPDIP_FW_PIL_AT_MAGIC 0u
#define CPDIP_FW_PIL_AT_VERSION 4u
#define CPDIP_FW_PIL_AT_TYPE 5u
#define CPDIP_FW_PIL_HELLO_AT_REAL 6u
#define CPDIP_FW_PIL_HELLO_AT_STATE 8u
#define CPDIP_FW_PIL_HELLO_AT_CAL_INSTRUCTIONS 12u
#define CPDIP_FW_PIL_HELLO_AT_CAL_TICKS 16u
#define CPDIP_FW_PIL_HELLO_AT_STACK 20u
#define CPDIP_FW_PIL_HELLO_AT_CPUID 24u
#define CPDIP_FW_PIL_STEP_AT_FLAGS 6u
#define CPDIP_FW_PIL_STEP_AT_PERIOD 8u
#define CPDIP_FW_PIL_STEP_AT_COUNTS 12u /* three, 4 bytes apart */
#define CPDIP_FW_PIL_RESULT_AT_MODE 6u
#define CPDIP_FW_PIL_RESULT_AT_TRIP 7u
#define CPDIP_FW_PIL_RESULT_AT_PERIOD 8u
#define CPDIP_FW_PIL_RESULT_AT_U 12u
#define CPDIP_FW_PIL_RESULT_AT_U_CONTROLLER 20u
#define CPDIP_FW_PIL_RESULT_AT_SATURATED 28u
#define CPDIP_FW_PIL_RESULT_AT_TICKS 32u
#define CPDIP_FW_PIL_REPORT_AT_STACK_USED 8u

/* a step's flags */
#define CPDIP_FW_PIL_FLAG_HEALTHY 0x1u
#define CPDIP_FW_PIL_FLAG_RESET 0x2u
#define CPDIP_FW_PIL_FLAG_ARM 0x4u

/* Any of the five messages; type says which, and which fields it carries. */
typedef struct {
  uint8_t type;
  /* hello */
  uint8_t real_bytes;
  uint32_t state_bytes, calibration_instructions, calibration_ticks, stack_bytes, cpuid;
  /* step */
  uint8_t flags;
  int32_t counts[3];
  /* step, result */
  uint32_t period;
  /* result */
  uint8_t mode, trip, saturated;
  double u_v, u_controller_v;
  uint32_t ticks;
  /* report */
  uint32_t stack_used;
} cpdip_fw_pil_message;

/* Encodes m as its type's datagram into out (cap bytes): its length, or
 * CPDIP_FW_E_INVALID for an unknown type or a cap below its size. */
long cpdip_fw_pil_encode(const cpdip_fw_pil_message* m, uint8_t* out, size_t cap);
/* Decodes n bytes as one whole message: CPDIP_FW_OK and *m set (the fields
 * of its type; the others 0), or the first check that failed, in this order:
 * CPDIP_FW_E_MAGIC, _VERSION, _TYPE (not one of the five), _SIZE (n not its
 * type's size), _CRC, _INVALID (a byte the table leaves 0 is not); *m then
 * untouched. A message decoded encodes to the same bytes. */
int cpdip_fw_pil_decode(const uint8_t* bytes, size_t n, cpdip_fw_pil_message* m);

#ifdef __cplusplus
}
#endif

#endif /* CPDIP_FW_PIL_H_ */
