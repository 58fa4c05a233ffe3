// Plain C style on purpose (see baseline_plain_c.h): this is the yardstick,
// written as a competent C programmer would write it, not as a strawman.
#include "baseline_plain_c.h"

#include <math.h>

namespace {

/* the constant coefficients of M(q), the bias and gravity terms */
typedef struct {
  double mt, a, b, c, j12, j2, ga, gb, d0, d1, d2;
} Coeffs;

inline Coeffs coeffs(const PlainCpdip* p) {
  Coeffs k;
  k.mt = p->m0 + p->m1 + p->m2;
  k.a = p->m1 * p->l1 + p->m2 * p->lp1;
  k.b = p->m2 * p->l2;
  k.c = p->m2 * p->lp1 * p->l2;
  k.j2 = p->m2 * p->l2 * p->l2 + p->i2;
  k.j12 = p->m1 * p->l1 * p->l1 + p->i1 + p->m2 * p->lp1 * p->lp1 + k.j2;
  k.ga = p->g * k.a;
  k.gb = p->g * k.b;
  k.d0 = p->c;
  k.d1 = p->b1;
  k.d2 = p->b2;
  return k;
}

inline void deriv(const Coeffs* k, const double* x, double f, double* xd) {
  double s1, c1, s2, c2;
  sincos(x[1], &s1, &c1);
  sincos(x[2], &s2, &c2);
  const double s12 = s1 * c2 + c1 * s2, c12 = c1 * c2 - s1 * s2;
  const double w1 = x[4], w2 = x[5], w12 = w1 + w2;
  /* M = [p q r; q s t; r t u] */
  const double p = k->mt, q = -(k->a * c1 + k->b * c12), r = -k->b * c12;
  const double s = k->j12 + 2.0 * k->c * c2, t = k->j2 + k->c * c2, u = k->j2;
  const double f0 = f - k->d0 * x[3] - k->a * s1 * w1 * w1 - k->b * s12 * w12 * w12;
  const double f1 = -k->d1 * w1 + k->c * s2 * (2.0 * w1 * w2 + w2 * w2) + k->ga * s1 + k->gb * s12;
  const double f2 = -k->d2 * w2 - k->c * s2 * w1 * w1 + k->gb * s12;
  /* Cramer's rule with the cofactors of the symmetric M */
  const double a00 = s * u - t * t, a01 = r * t - q * u, a02 = q * t - r * s;
  const double a11 = p * u - r * r, a12 = q * r - p * t, a22 = p * s - q * q;
  const double id = 1.0 / (p * a00 + q * a01 + r * a02);
  xd[0] = x[3];
  xd[1] = w1;
  xd[2] = w2;
  xd[3] = (a00 * f0 + a01 * f1 + a02 * f2) * id;
  xd[4] = (a01 * f0 + a11 * f1 + a12 * f2) * id;
  xd[5] = (a02 * f0 + a12 * f1 + a22 * f2) * id;
}

inline void rk4(const Coeffs* k, double* x, double f, double h) {
  double k1[6], k2[6], k3[6], k4[6], t[6];
  deriv(k, x, f, k1);
  for (int i = 0; i < 6; ++i) t[i] = x[i] + 0.5 * h * k1[i];
  deriv(k, t, f, k2);
  for (int i = 0; i < 6; ++i) t[i] = x[i] + 0.5 * h * k2[i];
  deriv(k, t, f, k3);
  for (int i = 0; i < 6; ++i) t[i] = x[i] + h * k3[i];
  deriv(k, t, f, k4);
  for (int i = 0; i < 6; ++i) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

}  // namespace

extern "C" {

void plain_cpdip_derivative(const PlainCpdip* p, const double* x, double force, double* xdot) {
  const Coeffs k = coeffs(p);
  deriv(&k, x, force, xdot);
}

void plain_cpdip_rk4(const PlainCpdip* p, double* x, double force, double h) {
  const Coeffs k = coeffs(p);
  rk4(&k, x, force, h);
}

double plain_cpdip_closed_loop(const PlainCpdip* p, const double* gain, const double* x0,
                               double period, int substeps, long periods, double* x_end) {
  const Coeffs k = coeffs(p);
  double x[6];
  for (int i = 0; i < 6; ++i) x[i] = x0[i];
  const double h = period / substeps;
  for (long n = 0; n < periods; ++n) {
    double u = 0;
    for (int i = 0; i < 6; ++i) u -= gain[i] * x[i];
    for (int s = 0; s < substeps; ++s) rk4(&k, x, u, h);
  }
  if (x_end)
    for (int i = 0; i < 6; ++i) x_end[i] = x[i];
  return x[1];
}
}
