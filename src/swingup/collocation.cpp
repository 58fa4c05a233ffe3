#include "cpdip/swingup/collocation.hpp"

#include <algorithm>

#include <unsupported/Eigen/AutoDiff>

namespace cpdip::swingup {
namespace {

using Jet = Eigen::AutoDiffScalar<Eigen::Matrix<double, kPointVars, 1>>;
using PointJacobian = Eigen::Matrix<double, kStates, kPointVars>;

State Eval(const DriveModel& drive, const double* z) {
  return drive.Derivative<double>(Eigen::Map<const State>(z), z[kControl]);
}

// f(x, u) and d f / d[x, u]
void EvalWithJacobian(const DriveModel& drive, const double* z, State& f, PointJacobian& J) {
  Eigen::Matrix<Jet, kStates, 1> x;
  for (int i = 0; i < kStates; ++i) x[i] = Jet(z[i], kPointVars, i);
  const Jet u(z[kControl], kPointVars, kControl);
  const Eigen::Matrix<Jet, kStates, 1> d = drive.Derivative(x, u);
  for (int i = 0; i < kStates; ++i) {
    f[i] = d[i].value();
    J.row(i) = d[i].derivatives().transpose();
  }
}

}  // namespace

void HermiteSimpson::Defects(const double* z, double* g) const {
  const double h = Duration(z) / n_;
  State fk = Eval(drive_, z + Knot(0));
  for (int k = 0; k < n_; ++k) {
    const State fc = Eval(drive_, z + Mid(k));
    const State fk1 = Eval(drive_, z + Knot(k + 1));
    const Eigen::Map<const State> xk(z + Knot(k)), xc(z + Mid(k)), xk1(z + Knot(k + 1));
    Eigen::Map<State> hermite(g + kIntervalDefects * k),
        simpson(g + kIntervalDefects * k + kStates);
    hermite = xc - 0.5 * (xk + xk1) - (h / 8.0) * (fk - fk1);
    simpson = xk1 - xk - (h / 6.0) * (fk + 4.0 * fc + fk1);
    fk = fk1;
  }
}

void HermiteSimpson::JacobianPattern(int* rows, int* cols) const {
  int e = 0;
  for (int k = 0; k < n_; ++k) {
    for (int r = 0; r < kIntervalDefects; ++r) {
      const int row = kIntervalDefects * k + r;
      for (const int base : {Knot(k), Mid(k), Knot(k + 1)})
        for (int j = 0; j < kPointVars; ++j) rows[e] = row, cols[e] = base + j, ++e;
      rows[e] = row, cols[e] = TimeIndex(), ++e;
    }
  }
}

void HermiteSimpson::JacobianValues(const double* z, double* values) const {
  const double h = Duration(z) / n_;
  State fk, fc, fk1;
  PointJacobian Jk, Jc, Jk1;
  EvalWithJacobian(drive_, z + Knot(0), fk, Jk);
  int e = 0;
  for (int k = 0; k < n_; ++k) {
    EvalWithJacobian(drive_, z + Mid(k), fc, Jc);
    EvalWithJacobian(drive_, z + Knot(k + 1), fk1, Jk1);
    for (int i = 0; i < kStates; ++i) {  // Hermite rows
      for (int j = 0; j < kPointVars; ++j) values[e++] = (j == i ? -0.5 : 0.0) - h / 8.0 * Jk(i, j);
      for (int j = 0; j < kPointVars; ++j) values[e++] = j == i ? 1.0 : 0.0;
      for (int j = 0; j < kPointVars; ++j)
        values[e++] = (j == i ? -0.5 : 0.0) + h / 8.0 * Jk1(i, j);
      values[e++] = -(fk[i] - fk1[i]) / (8.0 * n_);
    }
    for (int i = 0; i < kStates; ++i) {  // Simpson rows
      for (int j = 0; j < kPointVars; ++j) values[e++] = (j == i ? -1.0 : 0.0) - h / 6.0 * Jk(i, j);
      for (int j = 0; j < kPointVars; ++j) values[e++] = -4.0 * h / 6.0 * Jc(i, j);
      for (int j = 0; j < kPointVars; ++j) values[e++] = (j == i ? 1.0 : 0.0) - h / 6.0 * Jk1(i, j);
      values[e++] = -(fk[i] + 4.0 * fc[i] + fk1[i]) / (6.0 * n_);
    }
    fk = fk1, Jk = Jk1;
  }
}

}  // namespace cpdip::swingup

namespace cpdip::swingup {
namespace {

// forward over forward: a Jet whose value and derivatives are Jets gives the
// Hessian of a scalar function in its derivatives' derivatives
using Jet2 = Eigen::AutoDiffScalar<Eigen::Matrix<Jet, kPointVars, 1>>;
using PointHessian = Eigen::Matrix<double, kPointVars, kPointVars>;

// the Hessian of w . f at a point z, and its gradient J^T w (the inner
// Jets' derivatives: the same forward pass as EvalWithJacobian's)
PointHessian WeightedHessian(const DriveModel& drive, const double* z, const State& w,
                             Eigen::Matrix<double, kPointVars, 1>& gradient) {
  Eigen::Matrix<Jet2, kStates, 1> x;
  Jet2 u;
  for (int i = 0; i < kPointVars; ++i) {
    Jet2 v;
    v.value() = Jet(z[i], kPointVars, i);
    v.derivatives().setConstant(Jet(0.0));
    v.derivatives()(i) = Jet(1.0);
    (i < kStates ? x[i] : u) = v;
  }
  const Eigen::Matrix<Jet2, kStates, 1> d = drive.Derivative(x, u);
  PointHessian H = PointHessian::Zero();
  PointJacobian J;
  for (int i = 0; i < kStates; ++i) {
    J.row(i) = d[i].value().derivatives().transpose();
    if (w[i] == 0.0) continue;
    for (int r = 0; r < kPointVars; ++r)
      H.row(r) += w[i] * d[i].derivatives()(r).derivatives().transpose();
  }
  gradient = J.transpose() * w;
  return H;
}

}  // namespace

double HermiteSimpson::Energy(const double* z) const {
  double sum = 0.0;
  for (int k = 0; k < n_; ++k) {
    const double a = z[Knot(k) + kControl], c = z[Mid(k) + kControl], b = z[Knot(k + 1) + kControl];
    sum += a * a + 4.0 * c * c + b * b;
  }
  return sum * Duration(z) / (6.0 * n_);
}

void HermiteSimpson::EnergyGradient(const double* z, double* grad) const {
  std::fill(grad, grad + NumVars(), 0.0);
  const double h6 = Duration(z) / (6.0 * n_);
  for (int k = 0; k < n_; ++k) {
    grad[Knot(k) + kControl] += 2.0 * h6 * z[Knot(k) + kControl];
    grad[Mid(k) + kControl] += 8.0 * h6 * z[Mid(k) + kControl];
    grad[Knot(k + 1) + kControl] += 2.0 * h6 * z[Knot(k + 1) + kControl];
  }
  grad[TimeIndex()] = Energy(z) / z[TimeIndex()];
}

void HermiteSimpson::HessianPattern(int* rows, int* cols) const {
  int e = 0;
  for (int p = 0; p <= 2 * n_; ++p) {  // point p at offset 7 p
    for (int r = 0; r < kPointVars; ++r)
      for (int c = 0; c <= r; ++c) rows[e] = kPointVars * p + r, cols[e] = kPointVars * p + c, ++e;
  }
  for (int p = 0; p <= 2 * n_; ++p)
    for (int c = 0; c < kPointVars; ++c) rows[e] = TimeIndex(), cols[e] = kPointVars * p + c, ++e;
  rows[e] = cols[e] = TimeIndex(), ++e;
}

void HermiteSimpson::HessianValues(const double* z, double sigma, const double* lambda,
                                   double* values) const {
  const double T = Duration(z), h = T / n_;
  // the weight of each point's f in lambda^T g
  auto weights = [&](int p) {
    State w = State::Zero();
    const int k = p / 2;
    if (p % 2 == 1) {  // midpoint k: Simpson's 4 h / 6
      for (int i = 0; i < kStates; ++i)
        w[i] = -(4.0 * h / 6.0) * lambda[kIntervalDefects * k + kStates + i];
      return w;
    }
    for (int i = 0; i < kStates; ++i) {
      if (k < n_)
        w[i] += -(h / 8.0) * lambda[kIntervalDefects * k + i] -
                (h / 6.0) * lambda[kIntervalDefects * k + kStates + i];
      if (k > 0)
        w[i] += (h / 8.0) * lambda[kIntervalDefects * (k - 1) + i] -
                (h / 6.0) * lambda[kIntervalDefects * (k - 1) + kStates + i];
    }
    return w;
  };
  const double h6 = T / (6.0 * n_);
  int e = 0;
  // T's row follows every point's block: point p's 7 entries at time_at + 7 p
  const int time_at = (2 * n_ + 1) * 28;
  for (int p = 0; p <= 2 * n_; ++p) {
    const double* zp = z + kPointVars * p;
    const State w = weights(p);
    Eigen::Matrix<double, kPointVars, 1> jtw;
    PointHessian H = WeightedHessian(drive_, zp, w, jtw);
    // Simpson's energy: d2/du2 of h/6 (u_k^2 + 4 u_c^2 + u_k+1^2)
    const int k = p / 2;
    const double count = p % 2 == 1 ? 8.0 : 2.0 * ((k < n_ ? 1 : 0) + (k > 0 ? 1 : 0));
    H(kControl, kControl) += sigma * h6 * count;
    for (int r = 0; r < kPointVars; ++r)
      for (int c = 0; c <= r; ++c) values[e++] = H(r, c);
    // d/dT of the gradient: the defects are linear in h = T / N, so J^T w / T;
    // the energy's u-gradient is linear in T
    double* time_row = values + time_at + kPointVars * p;
    for (int c = 0; c < kPointVars; ++c) time_row[c] = jtw[c] / T;
    time_row[kControl] += sigma * count * zp[kControl] / (6.0 * n_);
  }
  values[time_at + kPointVars * (2 * n_ + 1)] = 0.0;  // g and E are linear in T
}

}  // namespace cpdip::swingup
