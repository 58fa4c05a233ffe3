#include "cpdip/swingup/tracking.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <unsupported/Eigen/AutoDiff>

#include "cpdip/control/lqr.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/numerics/linear_response.hpp"
#include "cpdip/numerics/spectral.hpp"
#include "cpdip/paper/paper.hpp"

namespace cpdip::swingup {

TrackingWeights TrackingWeights::Paper() {
  TrackingWeights w;
  w.Q = paper::Q();
  w.R = paper::kR;
  return w;
}

Linearization Linearize(const DriveModel& model, const State& x, double u) {
  using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, 7, 1>>;
  Eigen::Matrix<AD, 6, 1> xa;
  for (int i = 0; i < 6; ++i) xa[i] = AD(x[i], 7, i);
  const AD ua(u, 7, 6);
  const Eigen::Matrix<AD, 6, 1> f = model.Derivative<AD>(xa, ua);
  Linearization l;
  for (int i = 0; i < 6; ++i) {
    l.A.row(i) = f[i].derivatives().head<6>().transpose();
    l.B[i] = f[i].derivatives()[6];
  }
  return l;
}

namespace {

void CheckWeights(const TrackingWeights& w) {
  if (!w.Q.allFinite() || !std::isfinite(w.R) || !(w.R > 0.0)) {
    throw InputError("swing-up tracking: Q and R must be finite, R > 0");
  }
  if (!(w.Q - w.Q.transpose()).isZero(0.0) || SmallestSymmetricEigenvalue(w.Q) < 0.0) {
    throw InputError("swing-up tracking: Q must be symmetric positive semidefinite");
  }
}

}  // namespace

Matrix6 UprightCostToGo(const Rig& rig, const TrackingWeights& weights, double period_s) {
  CheckWeights(weights);
  const DriveModel model = DriveModel::Of(EulerLagrangeModel(rig));
  const Linearization l = Linearize(model, State::Zero(), 0.0);
  const LqrResult lqr =
      SampledLqr(l.A, l.B, weights.Q, Eigen::Matrix<double, 1, 1>::Constant(weights.R), period_s);
  return lqr.P;
}

std::shared_ptr<TrackingSchedule> TrackPlan(const Rig& rig, const Plan& plan,
                                            const TrackingWeights& weights) {
  if (!plan.feasible || plan.x.size() < 2 || plan.u.size() != plan.x.size()) {
    throw InputError("swing-up tracking: the plan is not feasible: nothing to track");
  }
  CheckWeights(weights);
  const DriveModel model = DriveModel::Of(EulerLagrangeModel(rig));
  const double Ts = plan.period_s;
  auto s = std::make_shared<TrackingSchedule>();
  s->period_s = Ts;
  const std::size_t n = plan.x.size() - 1;  // the commands of samples 0 .. n-1
  s->x = plan.x;
  s->u.assign(plan.u.begin(), plan.u.begin() + static_cast<std::ptrdiff_t>(n));
  s->K.resize(n);
  s->Phi.resize(n);
  s->Gamma.resize(n);
  Matrix6 P = UprightCostToGo(rig, weights, Ts);
  for (std::size_t j = n; j-- > 0;) {
    const Linearization l = Linearize(model, plan.x[j], plan.u[j]);
    const ZeroOrderHold zoh = DiscretizeZoh(l.A, l.B, Ts);
    const Matrix6 Phi = zoh.Phi;
    const Vector6 Gamma = zoh.Gamma;
    const Eigen::Matrix<double, 1, 6> GtP = Gamma.transpose() * P;
    const double denom = weights.R + GtP.dot(Gamma);
    const Gain K = (GtP * Phi) / denom;
    Matrix6 next = weights.Q + Phi.transpose() * P * (Phi - Gamma * K);
    P = 0.5 * (next + next.transpose());  // symmetric against round-off
    s->K[j] = K;
    s->Phi[j] = Phi;
    s->Gamma[j] = Gamma;
  }
  for (std::size_t j = 0; j < n; ++j) {
    if (!s->K[j].allFinite()) {
      throw NumericalError(
          fmt::format("swing-up tracking: the Riccati recursion diverged at sample {}", j));
    }
  }
  return s;
}

}  // namespace cpdip::swingup
