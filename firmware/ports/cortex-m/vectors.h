/* The generated controllers' test vectors on the target (made by
 * tests/codegen/vectors_main.cpp into vectors.c). */
#ifndef CPDIP_FW_VECTORS_H_
#define CPDIP_FW_VECTORS_H_

#include <stdint.h>

typedef struct {
  int32_t counts[3];
  uint8_t healthy, saturated, mode, trip; /* the input flag; the host's answers */
  uint32_t u_bits, u_controller_bits;     /* the host's float commands, their bits */
  double reference_v;                     /* the C++ double controller's command */
  float bound_v;                          /* the float bound around it */
} cpdip_vector;

typedef struct {
  long period;
  double got_v, want_v;
} cpdip_mismatch;

typedef struct {
  const char *controller, *run;
  const cpdip_vector* vectors;
  long count;
  long (*check)(const cpdip_vector* v, long n, cpdip_mismatch* first);
  void (*time)(const cpdip_vector* v, long n);
  unsigned long state_size; /* sizeof the controller's state struct: its RAM, bytes */
} cpdip_vector_set;

extern const cpdip_vector_set cpdip_vector_sets[];
extern const int cpdip_vector_set_count;
extern volatile float cpdip_vector_sink;

/* 1 when the target's answer differs from the host's bits or leaves the bound */
int cpdip_vector_check(const cpdip_vector* v, float u, float u_controller, int saturated, int mode,
                       int trip, long period, cpdip_mismatch* first);

#endif
