#pragma once
// The baseline the loop benchmarks answer to: the same CPDIP model written
// the plain C way, but competently (as a careful C programmer would write it):
// the rig's constant coefficients computed once, one sincos per angle with
// the angle-sum identity for th1 + th2, a closed-form solve of the symmetric
// 3x3 mass matrix, the derivative inlined into RK4. Only for comparison in
// cpdip_bench.

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  double m0, m1, m2, l1, l2, lp1, i1, i2, c, b1, b2, g;
} PlainCpdip;

/* xdot[6] = f(x[6], force) with the physical friction model */
void plain_cpdip_derivative(const PlainCpdip* p, const double* x, double force, double* xdot);
/* one classical RK4 step of length h, in place */
void plain_cpdip_rk4(const PlainCpdip* p, double* x, double force, double h);
/* the ideal sampled loop, plain C: u = -K x every period (held), `substeps`
   RK4 steps per period; the final state in x_end[6] (may be NULL); returns the
   final th1 so nothing is optimised away */
double plain_cpdip_closed_loop(const PlainCpdip* p, const double* k, const double* x0,
                               double period, int substeps, long periods, double* x_end);

#ifdef __cplusplus
}
#endif
