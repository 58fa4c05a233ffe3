/* A hardware layer joined from a link and a board (hal.h). */
#include "cpdip_fw/hal.h"

static int joined_read_encoders(void* c, int32_t counts[3]) {
  const cpdip_fw_hal* b = ((const cpdip_fw_joined*)c)->board;
  return b->read_encoders(b->context, counts);
}
static int joined_write_drive(void* c, float volts) {
  const cpdip_fw_hal* b = ((const cpdip_fw_joined*)c)->board;
  return b->write_drive(b->context, volts);
}
static long joined_receive(void* c, uint8_t* buf, size_t cap, cpdip_fw_peer* from) {
  const cpdip_fw_link* l = &((const cpdip_fw_joined*)c)->link;
  return l->receive(l->context, buf, cap, from);
}
static int joined_send(void* c, const cpdip_fw_peer* to, const uint8_t* buf, size_t n) {
  const cpdip_fw_link* l = &((const cpdip_fw_joined*)c)->link;
  return l->send(l->context, to, buf, n);
}
static uint64_t joined_now_ns(void* c) {
  const cpdip_fw_hal* b = ((const cpdip_fw_joined*)c)->board;
  return b->now_ns(b->context);
}

void cpdip_fw_hal_join(cpdip_fw_joined* j, cpdip_fw_link link, const cpdip_fw_hal* board,
                       cpdip_fw_hal* hal) {
  j->link = link;
  j->board = board;
  hal->context = j;
  hal->read_encoders = joined_read_encoders;
  hal->write_drive = joined_write_drive;
  hal->receive = joined_receive;
  hal->send = joined_send;
  hal->now_ns = joined_now_ns;
}
