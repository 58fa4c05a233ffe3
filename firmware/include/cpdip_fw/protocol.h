/* cpdip firmware: the network plant protocol, version 1 (docs/protocol.md), in C99.
 *
 * The datagrams' encoder and decoder, the CRC-32 and the sequence window,
 * for the rig's side (a microcontroller) and for cpdip's own C++
 * (runtime/protocol.hpp calls these: one codec). Little-endian on the wire,
 * byte by byte (no dependence on the host's byte order or alignment).
 * Nothing here allocates, and nothing needs libc beyond <stdint.h> and
 * <stddef.h>.
 *
 *   measurement (plant -> runner, 48 bytes)      command (runner -> plant, 32 bytes)
 *    0 u32 magic "CPDP"                            0 u32 magic "CPDP"
 *    4 u8  version = 1                             4 u8  version = 1
 *    5 u8  type = 1                                5 u8  type = 2
 *    6 u16 size = 48                               6 u16 size = 32
 *    8 u32 sequence                                8 u32 sequence
 *   12 u32 status bits                            12 u32 flags (bit 0: arm)
 *   16 u64 plant time, ns                         16 u64 runner time, ns
 *   24 i32 counts[3]: cart, link 1, link 2        24 f32 command, V
 *   36 u32 sequence of the command applied        28 u32 CRC-32 of bytes 0..27
 *   40 f32 the drive's command now, V
 *   44 u32 CRC-32 of bytes 0..43
 */
#ifndef CPDIP_FW_PROTOCOL_H_
#define CPDIP_FW_PROTOCOL_H_

#include <stddef.h>
#include <stdint.h>

#include "cpdip_fw/error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CPDIP_FW_MAGIC 0x50445043u /* "CPDP" as bytes on the wire */
#define CPDIP_FW_VERSION 1u
#define CPDIP_FW_TYPE_MEASUREMENT 1u
#define CPDIP_FW_TYPE_COMMAND 2u
#define CPDIP_FW_MEASUREMENT_SIZE 48u
#define CPDIP_FW_COMMAND_SIZE 32u

/* the fields' byte offsets, the table above's (protocol.c's encoder and
 * decoder use these and no bare number) */
#define CPDIP_FW_AT_MAGIC 0u
#define CPDIP_FW_AT_VERSION 4u
#define CPDIP_FW_AT_TYPE 5u
#define CPDIP_FW_AT_SIZE 6u
#define CPDIP_FW_AT_SEQUENCE 8u
#define CPDIP_FW_MEASUREMENT_AT_STATUS 12u
#define CPDIP_FW_MEASUREMENT_AT_TIME 16u
#define CPDIP_FW_MEASUREMENT_AT_COUNTS 24u /* three, 4 bytes apart */
#define CPDIP_FW_MEASUREMENT_AT_COMMAND_SEQUENCE 36u
#define CPDIP_FW_MEASUREMENT_AT_APPLIED 40u
#define CPDIP_FW_MEASUREMENT_AT_CRC 44u /* of the bytes before it */
#define CPDIP_FW_COMMAND_AT_FLAGS 12u
#define CPDIP_FW_COMMAND_AT_TIME 16u
#define CPDIP_FW_COMMAND_AT_VOLTS 24u
#define CPDIP_FW_COMMAND_AT_CRC 28u /* of the bytes before it */

/* a measurement's status bits */
#define CPDIP_FW_STATUS_HEALTHY 0x1u  /* the encoders read without fault */
#define CPDIP_FW_STATUS_ARMED 0x2u    /* the drive follows the commands */
#define CPDIP_FW_STATUS_WATCHDOG 0x4u /* the watchdog zeroed the drive (no valid command) */
#define CPDIP_FW_STATUS_HELD 0x8u     /* the links are held until the first armed command */
/* a command's flags */
#define CPDIP_FW_FLAG_ARM 0x1u /* drive this command; clear: 0 V and disarmed */

typedef struct {
  uint32_t sequence;
  uint32_t status;
  uint64_t plant_time_ns;
  int32_t counts[3];         /* cart, link 1, link 2 encoder counts since power-up */
  uint32_t command_sequence; /* the last command the drive applied */
  float applied_v;           /* what the drive applies now, V */
} cpdip_fw_measurement;

typedef struct {
  uint32_t sequence;
  uint32_t flags;
  uint64_t runner_time_ns;
  float command_v; /* V */
} cpdip_fw_command;

/* CRC-32 (IEEE 802.3, reflected, init and final xor 0xFFFFFFFF: zlib's crc32);
 * "123456789" gives 0xCBF43926. A byte at a time by a 256-entry table. */
uint32_t cpdip_fw_crc32(const uint8_t* bytes, size_t n);

void cpdip_fw_encode_measurement(const cpdip_fw_measurement* m,
                                 uint8_t out[CPDIP_FW_MEASUREMENT_SIZE]);
void cpdip_fw_encode_command(const cpdip_fw_command* c, uint8_t out[CPDIP_FW_COMMAND_SIZE]);
/* Decodes n bytes as one whole datagram: CPDIP_FW_OK and *out set, or the
 * first check that failed (CPDIP_FW_E_SIZE, _MAGIC, _VERSION, _TYPE, _CRC:
 * error.h) and *out untouched. */
int cpdip_fw_decode_measurement(const uint8_t* bytes, size_t n, cpdip_fw_measurement* out);
int cpdip_fw_decode_command(const uint8_t* bytes, size_t n, cpdip_fw_command* out);

/* Which sequence numbers were seen, over a sliding window of 64 (IPsec's
 * anti-replay window), in serial-number arithmetic (RFC 1982: a wrap of the
 * 32 bits is fine). Zero-initialise, or cpdip_fw_window_reset. */
typedef struct {
  int any;
  uint32_t first, newest;
  uint64_t seen; /* bit i: newest - i seen */
} cpdip_fw_window;

enum {
  CPDIP_FW_SEQ_NEWEST = 0,    /* newer than every one seen: use it */
  CPDIP_FW_SEQ_LATE = 1,      /* older than the newest, not seen before: count, do not use */
  CPDIP_FW_SEQ_DUPLICATE = 2, /* seen before (a duplicate or a replay): reject */
  CPDIP_FW_SEQ_TOO_OLD = 3    /* older than the window: reject */
};

void cpdip_fw_window_reset(cpdip_fw_window* w);
/* classifies seq (CPDIP_FW_SEQ_*, never negative) and records it as seen */
int cpdip_fw_window_accept(cpdip_fw_window* w, uint32_t seq);

#ifdef __cplusplus
}
#endif

#endif /* CPDIP_FW_PROTOCOL_H_ */
