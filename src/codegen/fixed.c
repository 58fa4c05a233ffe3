/* clang-format off */
/* The generated controller's fixed C: the functions every generated source
 * holds whatever the scenario, kept here as C that compiles on its own (the
 * build compiles this file as C99 with every warning an error:
 * tests/codegen/CMakeLists.txt) and copied in part by part, as CasADi copies
 * its auxiliaries. The generator (src/codegen/fixed.hpp, FixedC) copies the
 * text between a line "@part NAME" and the next "@end" comment; there
 * CPDIP_GEN_ZERO becomes 0 as a literal of the arithmetic's type, then
 * cpdip_gen the prefix and CPDIP_GEN the prefix in upper case. What lies
 * outside the parts (this comment, the stand-ins below) is never copied.
 * Edit a part and the generated C changes: the tests compare it with the
 * C++ controller bit for bit. */

#include <stdint.h>

/* stand-ins for what the generated header and the constants declare */
typedef double cpdip_gen_real;
#define CPDIP_GEN_ZERO 0.0
typedef struct {
  cpdip_gen_real s1[3], s2[3];
  int mode, trip, trip_coordinate;
  cpdip_gen_real trip_value, trip_limit;
  uint64_t steps, trip_period;
} cpdip_gen_state;
enum { CPDIP_GEN_DISARMED, CPDIP_GEN_ARMED, CPDIP_GEN_RUNNING, CPDIP_GEN_TRIPPED };
enum { CPDIP_GEN_TRIP_NONE, CPDIP_GEN_TRIP_OPERATOR };
static const int64_t cpdip_gen_zero_counts[3] = {0, 0, 0};
static const cpdip_gen_real cpdip_gen_resolution[3] = {1.0, 1.0, 1.0};
static const cpdip_gen_real cpdip_gen_b0[3] = {1.0, 1.0, 1.0}, cpdip_gen_b2[3] = {-1.0, -1.0, -1.0};
static const cpdip_gen_real cpdip_gen_a1[3] = {0.0, 0.0, 0.0}, cpdip_gen_a2[3] = {0.0, 0.0, 0.0};
void cpdip_gen_arm(cpdip_gen_state *s);
void cpdip_gen_stop(cpdip_gen_state *s);
cpdip_gen_real cpdip_gen_uses(cpdip_gen_state *s, const int32_t counts[3]);

/* @part abs_finite */
static cpdip_gen_real cpdip_gen_abs(cpdip_gen_real v) { return v < CPDIP_GEN_ZERO ? -v : v; }
/* false for an infinity and for NaN (no isfinite: no libm) */
static int cpdip_gen_finite(cpdip_gen_real v) { return v - v == CPDIP_GEN_ZERO; }

/* @end */
/* @part position */
/* counts to m or rad: (counts + zero) * resolution, the sum exact in integers */
static cpdip_gen_real cpdip_gen_position(const int32_t counts[3], int i) {
  return (cpdip_gen_real)((int64_t)counts[i] + cpdip_gen_zero_counts[i]) * cpdip_gen_resolution[i];
}

/* @end */
/* @part filter */
/* eq 32's filter i, direct form II transposed (DerivativeFilter::Step) */
static cpdip_gen_real cpdip_gen_filter(cpdip_gen_state *s, int i, cpdip_gen_real u) {
  const cpdip_gen_real y = cpdip_gen_b0[i] * u + s->s1[i];
  s->s1[i] = -cpdip_gen_a1[i] * y + s->s2[i];
  s->s2[i] = cpdip_gen_b2[i] * u - cpdip_gen_a2[i] * y;
  return y;
}

/* @end */
/* @part arm */
void cpdip_gen_arm(cpdip_gen_state *s) {
  if (s->mode == CPDIP_GEN_DISARMED) s->mode = CPDIP_GEN_ARMED;
}

/* @end */
/* @part trip_stop */
static void cpdip_gen_trip(cpdip_gen_state *s, int reason, cpdip_gen_real value, cpdip_gen_real limit, int coordinate) {
  s->mode = CPDIP_GEN_TRIPPED;
  s->trip = reason;
  s->trip_value = value;
  s->trip_limit = limit;
  s->trip_coordinate = coordinate;
  s->trip_period = s->steps == 0u ? 0u : s->steps - 1u;
}

void cpdip_gen_stop(cpdip_gen_state *s) {
  if (s->mode != CPDIP_GEN_TRIPPED) cpdip_gen_trip(s, CPDIP_GEN_TRIP_OPERATOR, CPDIP_GEN_ZERO, CPDIP_GEN_ZERO, -1);
}

/* @end */

/* every static function used, so that the file compiles with -Werror */
cpdip_gen_real cpdip_gen_uses(cpdip_gen_state *s, const int32_t counts[3]) {
  cpdip_gen_real y = cpdip_gen_filter(s, 0, cpdip_gen_position(counts, 0));
  if (!cpdip_gen_finite(y)) cpdip_gen_trip(s, CPDIP_GEN_TRIP_NONE, y, y, -1);
  return cpdip_gen_abs(y);
}
