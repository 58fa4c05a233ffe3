/* cpdip firmware: the one error convention (docs/firmware.md). A function
 * that can fail returns 0 on success (or a result that is never negative: a
 * length) and one of these negative codes on failure; each function's header
 * says which. No caller drops a result: a failure is returned or counted. */
#ifndef CPDIP_FW_ERROR_H_
#define CPDIP_FW_ERROR_H_

#define CPDIP_FW_OK 0
#define CPDIP_FW_E_INVALID (-1) /* an argument or a configuration out of its range */
#define CPDIP_FW_E_EMPTY (-2)   /* receive: no datagram queued (not a failure of the link) */
#define CPDIP_FW_E_LINK (-3)    /* the link failed: a datagram not sent, a receive in error */
#define CPDIP_FW_E_ENCODER (-4) /* an encoder reports a fault (its counts are then stale) */
#define CPDIP_FW_E_DRIVE (-5)   /* the drive did not take the command */
/* a datagram's decode: the first check it failed, in docs/protocol.md's order */
#define CPDIP_FW_E_SIZE                                                                           \
  (-6)                        /* its length not its type's size, or the size field not its length \
                               */
#define CPDIP_FW_E_MAGIC (-7) /* not "CPDP" */
#define CPDIP_FW_E_VERSION (-8) /* not this protocol's version */
#define CPDIP_FW_E_TYPE \
  (-9) /* not the type expected (a command at the rig, a measurement at the runner) */
#define CPDIP_FW_E_CRC (-10) /* the CRC-32 does not match */
/* a serial frame malformed (framing.h): cut short by a delimiter, no
 * datagram in it, or longer than the longest datagram */
#define CPDIP_FW_E_FRAME (-11)

#endif /* CPDIP_FW_ERROR_H_ */
