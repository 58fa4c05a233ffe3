#include "cpdip/plant/simulated_plant.hpp"

#include <fmt/format.h>

#include <array>
#include <atomic>
#include <cmath>

#include "../numerics/simd_level.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/core/splitmix.hpp"
#include "cpdip/numerics/dopri.hpp"
#include "cpdip/numerics/rk4.hpp"
#include "cpdip/numerics/sincos.hpp"
#include "lanes.hpp"

namespace cpdip {

void SimulatedPlantParams::Validate() const {
  cpdip::Validate(rig, "rig \"" + rig.name + "\"");
  if (substeps < 1 || substeps > 10000) {
    throw InputError(
        fmt::format("substeps {}: expected 1 to 10000 RK4 steps per period", substeps));
  }
  if (!(noise_variance.array() >= 0.0).all() || !noise_variance.allFinite()) {
    throw InputError("noise variances must be finite and >= 0");
  }
  if (!std::isfinite(force_pulse.force_n) || !std::isfinite(force_pulse.start_s) ||
      !(force_pulse.duration_s >= 0.0) || !std::isfinite(force_pulse.duration_s)) {
    throw InputError("force pulse: force and start must be finite, duration finite and >= 0");
  }
  if (rig.cart.HasRailFriction() && !ideal &&
      (form != PlantForm::kEulerLagrange || integrator != Integrator::kRk4)) {
    throw InputError(
        "cart.coulomb_friction / cart.static_friction: the stick-slip rail needs the "
        "Euler-Lagrange plant by RK4");
  }
  if (!(computation_delay_s >= 0.0) || !std::isfinite(computation_delay_s)) {
    throw InputError(
        fmt::format("computation delay {} s: expected a finite delay >= 0", computation_delay_s));
  }
  if (command_delay_periods < 0 || command_delay_periods > kMaxCommandDelayPeriods) {
    throw InputError(fmt::format("command delay {} periods: expected 0 to {} whole periods",
                                 command_delay_periods, kMaxCommandDelayPeriods));
  }
  if (!(command_noise_v >= 0.0) || !std::isfinite(command_noise_v)) {
    throw InputError(fmt::format("command noise {} V: expected a finite standard deviation >= 0 V",
                                 command_noise_v));
  }
}

bool SimulatedPlantParams::ConstantForceRk4() const {
  return form == PlantForm::kEulerLagrange && integrator == Integrator::kRk4 &&
         (ideal || (rig.actuator.model == ActuatorModel::kForce && rig.actuator.lag_s == 0.0)) &&
         computation_delay_s == 0.0 && (ideal || !rig.cart.HasRailFriction());
}

namespace {
const SimulatedPlantParams& Validated(const SimulatedPlantParams& p) {
  p.Validate();
  return p;
}

std::uint64_t NextSerial() noexcept {
  static std::atomic<std::uint64_t> next{1};
  return next.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

SimulatedPlant::SimulatedPlant(const SimulatedPlantParams& params, const State& x0)
    : x_(x0),
      params_(Validated(params)),
      constant_force_rk4_(params_.ConstantForceRk4()),
      serial_(NextSerial()),
      el_(params_.rig),
      actuator_{params_.rig.actuator},
      lag_s_(params_.ideal ? 0.0 : params_.rig.actuator.lag_s),
      stick_slip_(params_.rig.cart.HasRailFriction() && !params_.ideal),
      drive_effects_(params_.command_delay_periods > 0 || params_.command_noise_v > 0.0),
      sensors_(params_.rig, params_.ideal ? Eigen::Vector3d::Zero() : params_.noise_variance,
               params_.seed) {
  // the command's noise: a stream of its own (seeded by the seed's
  // SplitMix64 image), so that the measurement noise's draws are those of
  // the same seed without it
  if (params_.command_noise_v > 0.0) {
    std::uint64_t state = params_.seed;
    command_noise_.emplace_back(SplitMix64(state));
  }
  delay_line_.assign(static_cast<std::size_t>(params_.command_delay_periods), 0.0);
  if (!x0.allFinite()) throw InputError("the initial state must be finite");
  stuck_ = stick_slip_ && x0[3] == 0.0;
  if (params_.form == PlantForm::kBraytonMoser) bm_.emplace(params_.rig);
}

// Rail friction beyond viscous, as a hybrid model over each RK4 step (no
// sign function to chatter): a stuck cart stays while the force that holds
// it (the one that makes xdd = 0; xdd is affine in the force) is within
// Fs, the links moving on; past Fs it breaks away the way the rest pushes
// it. A moving cart feels -Fc sign(xd); a step over which xd would change
// sign ends with the cart stopped and stuck, to be judged again at the next.
void SimulatedPlant::IntegrateStickSlip(double h, double u) {
  const double fc = params_.rig.cart.coulomb_friction_n;
  const double fs = params_.rig.cart.StaticLimit();
  // the force on the cart, beyond the drive's, that holds it still
  const auto holding = [&](const State& z) {
    const double drive = ForceNow(u, z);
    const double a = el_.Derivative(z, drive)[3];
    const double b = el_.Derivative(z, drive + 1.0)[3] - a;
    return -a / b;
  };
  if (stuck_) {
    State z = x_;
    z[3] = 0.0;
    const double need = holding(z);
    if (std::abs(need) <= fs) {
      const auto f = [&](const State& s) {
        State d = el_.Derivative(s, ForceNow(u, s) + holding(s));
        d[0] = 0.0;
        d[3] = 0.0;
        return d;
      };
      x_ = Rk4Step(f, z, h);
      x_[3] = 0.0;
      return;
    }
    stuck_ = false;
    slip_dir_ = need > 0.0 ? -1.0 : 1.0;  // it moves against the force that could not hold it
  }
  const double dir = x_[3] > 0.0 ? 1.0 : (x_[3] < 0.0 ? -1.0 : slip_dir_);
  const auto f = [&](const State& s) { return el_.Derivative(s, ForceNow(u, s) - fc * dir); };
  State next = Rk4Step(f, x_, h);
  if (next[3] * dir <= 0.0) {
    next[3] = 0.0;
    stuck_ = true;
  }
  x_ = next;
}

namespace {

// n constant-force RK4 steps, sin and cos carried: the single loop's hot path
[[gnu::always_inline]] inline void ConstantForceSteps(const EulerLagrangeModel& el, State& x,
                                                      EulerLagrangeModel::Trig& t, double force,
                                                      double h, int n) {
  // the first step of the period anchors the carried sin/cos on SLEEF's
  for (int i = 0; i < n; ++i) x = el.Rk4StepConstantForce(x, force, h, t, i == 0);
}

// The same steps compiled for AVX2 on a CPU that has it: VEX's three-operand
// forms take the SSE2 code's register copies out of the chain of dependent
// operations. Without FMA (not enabled here), each operation rounds as in
// the SSE2 code: the results are bit for bit the same.
[[gnu::target("avx2")]] void ConstantForceStepsAvx2(const EulerLagrangeModel& el, State& x,
                                                    EulerLagrangeModel::Trig& t, double force,
                                                    double h, int n) {
  ConstantForceSteps(el, x, t, force, h, n);
}

void ConstantForceStepsSse2(const EulerLagrangeModel& el, State& x, EulerLagrangeModel::Trig& t,
                            double force, double h, int n) {
  ConstantForceSteps(el, x, t, force, h, n);
}

}  // namespace

void SimulatedPlant::StepConstantForce(double force, double h, int n) {
  EulerLagrangeModel::Trig t = CarriedTrig();
  State x = x_;
  if (simd::CurrentLevel() == simd::Level::kSse2) {
    ConstantForceStepsSse2(el_, x, t, force, h, n);
  } else {
    ConstantForceStepsAvx2(el_, x, t, force, h, n);
  }
  x_ = x;
  CarryTrig(t);
}

void SimulatedPlant::Integrate(double duration, double u) {
  if (left_domain_ || !(duration > 0.0)) return;
  const int n = params_.substeps;
  if (!(lag_s_ > 0.0)) {
    Steps(duration, n, u);
    return;
  }
  const double h = duration / n;
  // The drive's lag, exactly: over a sub-step from v0 with u held, v(s) = u
  // + (v0 - u) e^(-s / lag). The drive acts through each sub-step on v's
  // mean over it, u + (v0 - u) (lag / h) (1 - e^(-h / lag)), so that a
  // force-mode drive's impulse over the sub-step is exact; the force within
  // a sub-step is held (h = Ts / substeps, a quarter of a millisecond by
  // default).
  const double decay = std::exp(-h / lag_s_);
  const double mean = lag_s_ / h * -std::expm1(-h / lag_s_);
  for (int i = 0; i < n && !left_domain_; ++i) {
    const double v_mean = u + (drive_v_ - u) * mean;
    drive_v_ = u + (drive_v_ - u) * decay;
    Steps(h, 1, v_mean);
  }
}

void SimulatedPlant::Steps(double duration, int n, double u) {
  const double h = duration / n;
  if (stick_slip_) {
    for (int i = 0; i < n; ++i) IntegrateStickSlip(h, u);
    return;
  }
  if (params_.integrator == Integrator::kDormandPrince) {
    const auto f = [&](const State& z) {
      const double force = ForceNow(u, z);
      return bm_ ? bm_->MechanicalDerivative(z, force) : el_.Derivative(z, force);
    };
    DopriOptions o;
    o.initial_step = h;
    try {
      x_ = DopriIntegrate(f, x_, duration, o);
    } catch (const BmDomainError&) {
      left_domain_ = true;
    }
  } else if (bm_) {
    const auto f = [&](const State& z) { return bm_->MechanicalDerivative(z, ForceNow(u, z)); };
    try {
      for (int i = 0; i < n; ++i) x_ = Rk4Step(f, x_, h);
    } catch (const BmDomainError&) {
      left_domain_ = true;
    }
  } else if (params_.ideal || !actuator_.DependsOnState()) {
    // the force does not depend on the state: evaluated once for the step
    // (the lockstep lanes of plant/lanes.hpp compute exactly this step)
    StepConstantForce(ForceNow(u, x_), h, n);
  } else {
    const auto f = [&](const State& z) { return el_.Derivative(z, ForceNow(u, z)); };
    for (int i = 0; i < n; ++i) x_ = Rk4Step(f, x_, h);
  }
}

double SimulatedPlant::Drive(double u_v) noexcept {
  if (!command_noise_.empty()) {
    u_v += command_noise_.front().Sample(params_.command_noise_v * params_.command_noise_v);
  }
  if (delay_line_.empty()) return u_v;
  // a ring of the last d commands: the oldest leaves as the newest enters
  const double out = delay_line_[delay_head_];
  delay_line_[delay_head_] = u_v;
  delay_head_ = delay_head_ + 1 == delay_line_.size() ? 0 : delay_head_ + 1;
  return out;
}

void SimulatedPlant::Advance(double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw InputError(fmt::format("plant: advance by {} s: expected a finite step > 0", dt));
  }
  if (pending_) {
    // the computation delay: the previous command until it has passed
    const double delay = std::min(params_.computation_delay_s, dt);
    Integrate(delay, u_active_);
    u_active_ = u_pending_;
    pending_ = false;
    Integrate(dt - delay, u_active_);
  } else {
    Integrate(dt, u_active_);
  }
  Tick(dt);
}

void SimulatedPlant::Place(const State& x) noexcept {
  x_.head<3>() = x.head<3>();
  x_.tail<3>().setZero();
  stuck_ = stick_slip_;
  left_domain_ = false;
}

void SimulatedPlant::Hold(double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw InputError(fmt::format("plant: hold for {} s: expected a finite step > 0", dt));
  }
  x_.tail<3>().setZero();
  stuck_ = stick_slip_;
  if (pending_) {
    u_active_ = u_pending_;
    pending_ = false;
  }
  // the drive's lag goes on as the hand holds the cart
  if (lag_s_ > 0.0) drive_v_ = u_active_ + (drive_v_ - u_active_) * std::exp(-dt / lag_s_);
  Tick(dt);
}

SimulatedPlant::LockstepGroup::LockstepGroup() : block_(std::make_unique<lanes::Block>()) {}
SimulatedPlant::LockstepGroup::~LockstepGroup() = default;

void SimulatedPlant::AdvanceLockstep(std::span<SimulatedPlant* const> plants, double dt,
                                     LockstepGroup& group) {
  if (plants.empty()) return;
  if (plants.size() > static_cast<std::size_t>(kLockstepLanes)) {
    throw InputError(fmt::format("lockstep: at most {} plants at once", kLockstepLanes));
  }
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw InputError(fmt::format("plant: advance by {} s: expected a finite step > 0", dt));
  }
  const int substeps = plants[0]->params_.substeps;
  lanes::Block& block = *group.block_;
  const auto pack_constants = [&](std::size_t l, const SimulatedPlant& p) {
    if (group.packed_[l] == p.serial_) return;
    const std::array<double, lanes::kCoefficients> k = p.el_.Coefficients();
    for (int i = 0; i < lanes::kCoefficients; ++i)
      block.coef[i][l] = k[static_cast<std::size_t>(i)];
    group.packed_[l] = p.serial_;
  };
  for (std::size_t l = 0; l < plants.size(); ++l) {
    SimulatedPlant& p = *plants[l];
    if (!p.constant_force_rk4_ || p.params_.substeps != substeps) {
      throw InputError("lockstep: every plant must be EL, RK4, constant force, equal sub-steps");
    }
    pack_constants(l, p);
    for (int i = 0; i < 6; ++i) block.x[i][l] = p.x_[i];
    const EulerLagrangeModel::Trig& t = p.CarriedTrig();
    block.trig[lanes::kS1][l] = t.s1;
    block.trig[lanes::kC1][l] = t.c1;
    block.trig[lanes::kS2][l] = t.s2;
    block.trig[lanes::kC2][l] = t.c2;
    block.force[l] = p.ForceNow(p.u_active_, p.x_);
  }
  // the lanes past the last plant compute a copy of the first, unread
  for (std::size_t l = plants.size(); l < static_cast<std::size_t>(lanes::kLanes); ++l) {
    pack_constants(l, *plants[0]);
    for (int i = 0; i < 6; ++i) block.x[i][l] = block.x[i][0];
    for (int i = 0; i < 4; ++i) block.trig[i][l] = block.trig[i][0];
    block.force[l] = block.force[0];
  }
  lanes::Advance(block, dt / substeps, substeps);
  for (std::size_t l = 0; l < plants.size(); ++l) {
    SimulatedPlant& p = *plants[l];
    for (int i = 0; i < 6; ++i) p.x_[i] = block.x[i][l];
    p.CarryTrig({block.trig[lanes::kS1][l], block.trig[lanes::kC1][l], block.trig[lanes::kS2][l],
                 block.trig[lanes::kC2][l]});
    p.Tick(dt);
  }
}

}  // namespace cpdip
