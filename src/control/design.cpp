#include "cpdip/control/design.hpp"

#include <fmt/format.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "cpdip/control/loop_analysis.hpp"
#include "cpdip/control/lqr.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/model/circuit.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/numerics/linear_response.hpp"

namespace cpdip {
namespace {

// the plant the design and the analysis see: continuous, or sampled
struct DesignPlant {
  Eigen::MatrixXd a, b;
  double period_s = 0.0;  // 0: continuous (the analysis functions' convention)
};

DesignPlant PlantOf(const DesignModel& model, bool discrete, double period_s) {
  if (!discrete) return {model.A, model.B, 0.0};
  const ZeroOrderHold d = DiscretizeZoh(model.A, model.B, period_s);
  return {d.Phi, d.Gamma, period_s};
}

// LQR on that plant: the CARE, or the DARE of the sampled plant (= SampledLqr)
LqrResult DesignOn(const DesignPlant& p, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R) {
  return p.period_s > 0.0 ? DiscreteLqr(p.a, p.b, Q, R) : Lqr(p.a, p.b, Q, R);
}

// the gain on the mechanical state: u = -K x_model = -K S^-1 x_mech
Eigen::Matrix<double, 1, 6> MechanicalGain(const DesignModel& model, const Eigen::MatrixXd& k) {
  if (k.rows() != 1 || k.cols() != 6 || model.to_mechanical.rows() != 6 ||
      model.to_mechanical.cols() != 6) {
    throw InputError(fmt::format(
        "model {}: K is {}x{} and to_mechanical {}x{}; expected 1x6 and 6x6", model.name, k.rows(),
        k.cols(), model.to_mechanical.rows(), model.to_mechanical.cols()));
  }
  return (k * model.to_mechanical.inverse()).row(0);
}

}  // namespace

ActuatorModel ParseActuatorModel(std::string_view text, std::string_view what) {
  if (text == "force") return ActuatorModel::kForce;
  if (text == "speed") return ActuatorModel::kSpeed;
  throw InputError(fmt::format("{} {}: expected force or speed", what, text));
}

DesignModel WithDrive(const DesignModel& m, const ActuatorParams& drive, ActuatorModel mode) {
  DesignModel out = m;
  const Eigen::Index n = m.A.rows();
  // dF/du and dF/dx on the mechanical state [x, th1, th2, xd, th1d, th2d]
  Eigen::RowVectorXd per_state = Eigen::RowVectorXd::Zero(n);
  double per_volt = drive.newton_per_volt;
  if (mode == ActuatorModel::kSpeed) {
    per_volt = drive.speed_loop_gain * drive.speed_per_volt;
    per_state(3) = -drive.speed_loop_gain;
  }
  // x_mech = to_mechanical x: F = per_volt u + per_state to_mechanical x
  out.A = m.A + m.B * per_state * m.to_mechanical;
  out.B = m.B * per_volt;
  out.name = m.name + (mode == ActuatorModel::kSpeed ? "+speed" : "+force");
  return out;
}

DesignModel MakeDesignModel(const Rig& rig, std::string_view name, std::string_view what) {
  DesignModel m;
  m.name = std::string(name);
  if (name == "el") {
    const Linearization lin = EulerLagrangeModel(rig).Linearize(Equilibrium::kUpright);
    m.A = lin.A;
    m.B = lin.B;
    m.to_mechanical = Eigen::MatrixXd::Identity(6, 6);
  } else if (name == "paper-circuit") {
    const Circuit c = PaperCircuit(rig);
    m.A = c.A;
    m.B = c.B;
    m.to_mechanical = c.to_mechanical;
  } else if (name == "exact-circuit") {
    const Circuit c = ExactCircuit(EulerLagrangeModel(rig), Equilibrium::kUpright);
    m.A = c.A;
    m.B = c.B;
    m.to_mechanical = c.to_mechanical;
  } else {
    throw InputError(fmt::format(
        "{} {}: expected \"el\" (the Euler-Lagrange linearisation), \"paper-circuit\" (eqs "
        "22-23 as printed) or \"exact-circuit\"",
        what, name));
  }
  return m;
}

DesignReport DesignAndAnalyse(const DesignModel& model, const DesignRequest& rq) {
  const DesignPlant p = PlantOf(model, rq.discrete, rq.period_s);
  DesignReport r;
  r.model = model.name;
  r.discrete = rq.discrete;
  if (rq.discrete) r.period_s = rq.period_s;
  r.Q = rq.Q;
  r.R = rq.R;
  // K and its cost matrix: designed, or the given K's
  if (rq.given_gain) {
    r.K = *rq.given_gain;
    r.P = CostMatrixOfGain(p.a, p.b, r.K, rq.Q, rq.R, p.period_s);
    r.designed = false;
  } else {
    LqrResult lq = DesignOn(p, rq.Q, rq.R);
    r.K = std::move(lq.K);
    r.P = std::move(lq.P);
    r.designed = true;
    r.riccati_relative_residual = lq.relative_residual;  // the DARE's when discrete
  }
  r.K_mechanical = MechanicalGain(model, r.K);
  // the analysis of the closed loop on the same plant
  r.closed_loop_poles = ClosedLoopPoles(p.a, p.b, r.K, p.period_s);
  r.margins = LoopMargins(p.a, p.b, r.K, p.period_s);
  r.controllability = Controllability(p.a, p.b);
  r.x0 = rq.x0;
  if (r.P) r.cost_to_go = rq.x0.dot(*r.P * rq.x0);
  if (rq.discrete && (rq.lag_s > 0.0 || rq.delay_periods > 0)) {
    r.drive_dynamics =
        SampledLoopWithDrive(model.A, model.B, r.K, rq.lag_s, rq.delay_periods, rq.period_s);
  }
  return r;
}

DriveDynamicsLoop SampledLoopWithDrive(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                       const Eigen::MatrixXd& K, double lag_s, int delay_periods,
                                       double period_s) {
  const Eigen::Index n = A.rows();
  if (K.rows() != 1 || K.cols() != n) {
    throw InputError(fmt::format("the loop with the drive: A {}x{}, K {}x{} do not match", A.rows(),
                                 A.cols(), K.rows(), K.cols()));
  }
  const SampledDrivePlant p = SampledPlantWithDrive(A, B, lag_s, delay_periods, period_s);
  DriveDynamicsLoop out;
  out.lag_s = lag_s;
  out.delay_periods = delay_periods;
  out.A = p.A;
  out.B = p.B;
  out.K = Eigen::MatrixXd::Zero(1, p.A.rows());
  out.K.leftCols(n) = K;
  out.closed_loop_poles = ClosedLoopPoles(out.A, out.B, out.K, period_s);
  for (const Pole& pole : out.closed_loop_poles) {
    out.spectral_radius = std::max(out.spectral_radius, std::abs(pole.value));
  }
  out.margins = LoopMargins(out.A, out.B, out.K, period_s);
  return out;
}

Eigen::Matrix<double, 1, 6> DesignGain(const Rig& rig, std::string_view model,
                                       const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                                       bool discrete, double period_s,
                                       std::optional<ActuatorModel> drive) {
  if (discrete && (!(period_s > 0.0) || !std::isfinite(period_s))) {
    throw InputError(fmt::format("sample period {} s: expected a finite period > 0", period_s));
  }
  DesignModel m = MakeDesignModel(rig, model);
  if (drive) m = WithDrive(m, rig.actuator, *drive);
  return MechanicalGain(m, DesignOn(PlantOf(m, discrete, period_s), Q, R).K);
}

}  // namespace cpdip
