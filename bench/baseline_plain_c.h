#pragma once
// The baseline the issues quote: the same CPDIP model written the plain C way
// (a sin and a cos per angle plus sin/cos of th1 + th2, Gaussian elimination
// with partial pivoting). Only for comparison in cpdip_bench.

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

#ifdef __cplusplus
}
#endif

#ifdef __cplusplus
extern "C" {
#endif
/* the ideal sampled loop, plain C: u = -K x every period (held), `substeps`
   RK4 steps per period; returns the final th1 so nothing is optimised away */
double plain_cpdip_closed_loop(const PlainCpdip* p, const double* k, const double* x0,
                               double period, int substeps, long periods);
#ifdef __cplusplus
}
#endif
