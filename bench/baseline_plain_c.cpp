// Plain C style on purpose (see baseline_plain_c.h): this is the yardstick.
#include "baseline_plain_c.h"

#include <math.h>

extern "C" {

void plain_cpdip_derivative(const PlainCpdip* p, const double* x, double force, double* xdot) {
  const double th1 = x[1], th2 = x[2], w0 = x[3], w1 = x[4], w2 = x[5];
  const double a = p->m1 * p->l1 + p->m2 * p->lp1, b = p->m2 * p->l2, c = p->m2 * p->lp1 * p->l2;
  double m[3][4];
  m[0][0] = p->m0 + p->m1 + p->m2;
  m[0][1] = m[1][0] = -(a * cos(th1) + b * cos(th1 + th2));
  m[0][2] = m[2][0] = -b * cos(th1 + th2);
  m[1][1] = p->m1 * p->l1 * p->l1 + p->i1 + p->m2 * (p->lp1 * p->lp1 + p->l2 * p->l2) + p->i2 +
            2 * c * cos(th2);
  m[1][2] = m[2][1] = p->m2 * p->l2 * p->l2 + p->i2 + c * cos(th2);
  m[2][2] = p->m2 * p->l2 * p->l2 + p->i2;
  m[0][3] = force - p->c * w0 - a * sin(th1) * w1 * w1 - b * sin(th1 + th2) * (w1 + w2) * (w1 + w2);
  m[1][3] = -p->b1 * w1 + c * sin(th2) * (2 * w1 * w2 + w2 * w2) + p->g * a * sin(th1) +
            p->g * b * sin(th1 + th2);
  m[2][3] = -p->b2 * w2 - c * sin(th2) * w1 * w1 + p->g * b * sin(th1 + th2);
  for (int k = 0; k < 3; ++k) {
    int piv = k;
    for (int i = k + 1; i < 3; ++i)
      if (fabs(m[i][k]) > fabs(m[piv][k])) piv = i;
    for (int j = 0; j < 4; ++j) {
      const double t = m[k][j];
      m[k][j] = m[piv][j];
      m[piv][j] = t;
    }
    for (int i = k + 1; i < 3; ++i) {
      const double f = m[i][k] / m[k][k];
      for (int j = k; j < 4; ++j) m[i][j] -= f * m[k][j];
    }
  }
  double qdd[3];
  for (int i = 2; i >= 0; --i) {
    double s = m[i][3];
    for (int j = i + 1; j < 3; ++j) s -= m[i][j] * qdd[j];
    qdd[i] = s / m[i][i];
  }
  xdot[0] = w0;
  xdot[1] = w1;
  xdot[2] = w2;
  xdot[3] = qdd[0];
  xdot[4] = qdd[1];
  xdot[5] = qdd[2];
}

void plain_cpdip_rk4(const PlainCpdip* p, double* x, double force, double h) {
  double k1[6], k2[6], k3[6], k4[6], t[6];
  plain_cpdip_derivative(p, x, force, k1);
  for (int i = 0; i < 6; ++i) t[i] = x[i] + 0.5 * h * k1[i];
  plain_cpdip_derivative(p, t, force, k2);
  for (int i = 0; i < 6; ++i) t[i] = x[i] + 0.5 * h * k2[i];
  plain_cpdip_derivative(p, t, force, k3);
  for (int i = 0; i < 6; ++i) t[i] = x[i] + h * k3[i];
  plain_cpdip_derivative(p, t, force, k4);
  for (int i = 0; i < 6; ++i) x[i] += h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
}
}

extern "C" double plain_cpdip_closed_loop(const PlainCpdip* p, const double* k, const double* x0,
                                          double period, int substeps, long periods) {
  double x[6];
  for (int i = 0; i < 6; ++i) x[i] = x0[i];
  const double h = period / substeps;
  for (long n = 0; n < periods; ++n) {
    double u = 0;
    for (int i = 0; i < 6; ++i) u -= k[i] * x[i];
    for (int s = 0; s < substeps; ++s) plain_cpdip_rk4(p, x, u, h);
  }
  return x[1];
}
