#pragma once
/// @file
/// The simulated rig: what the rig's hardware did between the computer's
/// samples. The nonlinear model (Euler-Lagrange or Brayton-Moser) integrated
/// by RK4 (fixed sub-steps) or adaptive Dormand-Prince with the command held,
/// the drive's volts to force, a force pulse, the encoders and the
/// measurement noise, and an optional computation delay (the DS1103's: the
/// command written at t_k takes effect at t_k + delay; 0 by default).
///
/// Parameters (SimulatedPlantParams, constant) are apart from the working
/// memory (the state, the clock, the commands, the noise generator).

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "cpdip/model/brayton_moser.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/numerics/sincos.hpp"
#include "cpdip/plant/actuator.hpp"
#include "cpdip/plant/plant.hpp"
#include "cpdip/plant/sensors.hpp"

namespace cpdip {

namespace lanes {
struct Block;
}  // namespace lanes

enum class PlantForm { kEulerLagrange, kBraytonMoser };

/// How the plant is integrated over each period (the command held).
enum class Integrator {
  kRk4,            ///< classical RK4, `substeps` fixed steps: the fast default
  kDormandPrince,  ///< adaptive Dormand-Prince 5(4) to rtol 1e-10: for accuracy checks
};

struct SimulatedPlantParams {
  Rig rig = DefaultRig();
  PlantForm form = PlantForm::kEulerLagrange;
  Integrator integrator = Integrator::kRk4;
  int substeps = 4;  ///< RK4 steps per Advance
  /// Exact sensors (Read gives the full state) and the command taken as the
  /// force itself (1 N per V, no drive law, no pulse): the ideal loop.
  bool ideal = false;
  Eigen::Vector3d noise_variance = Eigen::Vector3d::Zero();  ///< m^2, rad^2, rad^2
  ForcePulse force_pulse;
  double computation_delay_s = 0.0;  ///< in [0, the period)
  /// The drive's transport delay in whole periods: a command written takes
  /// effect at the Write this many Writes later (0 V before), 0 to
  /// kMaxCommandDelayPeriods. The one delay line: sim/'s
  /// EffectivePlantParams puts the rig's actuator.delay_s and a scenario's
  /// drive_delay here (rig.actuator.delay_s itself is not read by the plant).
  /// The rig's actuator.lag_s is the plant's own (a state of the drive).
  int command_delay_periods = 0;
  /// White Gaussian noise added to each command at the drive, its standard
  /// deviation in V (0: none), drawn from a stream of its own seeded by
  /// `seed` (the measurement noise's draws stay what they were).
  double command_noise_v = 0.0;
  std::uint64_t seed = 1;  ///< of the measurement noise (and the command's)
  static constexpr int kMaxCommandDelayPeriods = 128;
  /// InputError naming what is wrong (the rig included).
  void Validate() const;
  /// Whether Advance integrates the Euler-Lagrange model by RK4 with a force
  /// constant over the step (ideal, or the force-mode drive without a lag; no
  /// computation delay): such plants can advance in lockstep.
  bool ConstantForceRk4() const;
};

class SimulatedPlant final : public Plant {
 public:
  /// Validates the parameters; the rig starts at rest in `x0` at t = 0.
  SimulatedPlant(const SimulatedPlantParams& params, const State& x0);

  /// The encoders (and noise) at the current time; ideal: the exact state.
  Measurement Read() noexcept override;
  /// The command from now on (after the computation delay, if any).
  void Write(double u_v) noexcept override;
  /// Integrates over dt with the command held. The clock reads t0 + n dt
  /// after n steps of the same dt, so it equals k * Ts exactly.
  void Advance(double dt);
  /// Moves the clock by dt with the rig held still where it is (the
  /// operator's hand before a run is armed): positions kept, rates zeroed.
  void Hold(double dt);
  /// The operator's hand puts the rig at `x`'s positions, at rest (a
  /// tuning session re-arming after a trip: the links lifted back); the
  /// clock and the drive go on.
  void Place(const State& x) noexcept;

  const State& state() const { return x_; }
  /// The command the drive applies now, V (after its noise and delay).
  double command_v() const { return pending_ ? u_pending_ : u_active_; }
  /// The voltage the drive acts on, V: the command through the drive's lag
  /// (actuator.lag_s; without one, the command in effect).
  double drive_v() const { return lag_s_ > 0.0 ? drive_v_ : u_active_; }
  double time() const { return t_; }
  /// The Brayton-Moser plant's state left its domain (|th1| or |th1 + th2|
  /// reached pi/2): the plant stops there.
  bool left_domain() const { return left_domain_; }
  const SimulatedPlantParams& params() const { return params_; }

  /// How many plants AdvanceLockstep takes at once.
  static constexpr int kLockstepLanes = 16;
  /// The SIMD lanes of a lockstep group, kept from one period to the next,
  /// so that a plant's constants are packed into its lane only when it takes
  /// the lane (a batch's runs keep their lanes until one of them ends).
  class LockstepGroup {
   public:
    LockstepGroup();
    ~LockstepGroup();
    LockstepGroup(const LockstepGroup&) = delete;
    LockstepGroup& operator=(const LockstepGroup&) = delete;

   private:
    friend class SimulatedPlant;
    std::unique_ptr<lanes::Block> block_;
    // the serial of the plant whose constants each lane holds (0: none)
    std::array<std::uint64_t, kLockstepLanes> packed_{};
  };
  /// Advances up to kLockstepLanes ConstantForceRk4 plants with equal
  /// sub-steps by the same dt, one plant per SIMD lane of `group` (AVX-512,
  /// AVX2 or SSE2 as the CPU has them; src/plant/lanes.hpp). Each lane
  /// evaluates exactly the expressions of its own Advance, in the same order,
  /// with the same SLEEF sin/cos: its result does not depend on the others
  /// or on the group, and is bit for bit that of Advance.
  static void AdvanceLockstep(std::span<SimulatedPlant* const> plants, double dt,
                              LockstepGroup& group);

 private:
  double ForceNow(double u_v, const State& z) const noexcept;
  // the drive's noise and delay line on a command written (Write's, when
  // either is there)
  double Drive(double u_v) noexcept;
  // over `duration` with the command u_v held: through the drive's lag when
  // there is one, a sub-step at a time (Steps)
  void Integrate(double duration, double u_v);
  // n sub-steps over `duration` with the drive acting on u_v throughout
  void Steps(double duration, int n, double u_v);
  void IntegrateStickSlip(double h, double u_v);
  // `substeps` constant-force RK4 steps of h, sin and cos carried between
  // them (and between periods while the angles stay those they were for)
  void StepConstantForce(double force_n, double h, int n);
  // the sin and cos of x_'s angles: those carried over when x_'s angles are
  // still the ones they belong to, else computed
  const EulerLagrangeModel::Trig& CarriedTrig() noexcept;
  // keeps t as the sin and cos of x_'s angles as they are now
  void CarryTrig(const EulerLagrangeModel::Trig& t) noexcept {
    trig_ = t;
    trig_th1_ = x_[1];
    trig_th2_ = x_[2];
  }
  void Tick(double dt) noexcept {
    // t = t_base + n dt: after n periods of Ts from 0 it is exactly n * Ts
    if (dt != last_dt_) {
      t_base_ = t_;
      ticks_ = 0;
      last_dt_ = dt;
    }
    ++ticks_;
    t_ = t_base_ + static_cast<double>(ticks_) * dt;
  }

  // working memory, first: a batch's period touches it for every run, and
  // the few cache lines it takes here are those the period reads
  State x_;
  double t_ = 0.0, t_base_ = 0.0, last_dt_ = 0.0;
  long ticks_ = 0;
  double u_active_ = 0.0, u_pending_ = 0.0;
  bool pending_ = false;
  bool left_domain_ = false;
  double drive_v_ = 0.0;   ///< the drive's lag: the voltage it acts on
  bool stuck_ = false;     ///< rail friction: the cart held by stiction
  double slip_dir_ = 0.0;  ///< rail friction: the way a cart breaking away moves
  // Rk4StepConstantForce's carried sin and cos, and the angles they are of
  // (NaN until the first step, so that they do not match any)
  EulerLagrangeModel::Trig trig_{};
  double trig_th1_ = std::numeric_limits<double>::quiet_NaN();
  double trig_th2_ = std::numeric_limits<double>::quiet_NaN();

  const SimulatedPlantParams params_;
  const bool constant_force_rk4_;  ///< params_.ConstantForceRk4(), asked every period
  // one number per plant constructed (copies share it, and their constants):
  // which plant's constants a LockstepGroup's lane holds
  const std::uint64_t serial_;
  const EulerLagrangeModel el_;
  std::optional<BraytonMoserModel> bm_;
  const Actuator actuator_;
  const double lag_s_;  ///< params_.rig.actuator.lag_s (0 in the ideal loop)
  const bool
      stick_slip_;  ///< the rig's rail friction, Coulomb and stiction (not in the ideal loop)
  const bool drive_effects_;  ///< a command delay or command noise
  // the drive's delay line (the last commands written, the oldest at
  // delay_head_) and its noise's generator (none, or one): on the heap, and
  // only when the run has them, so that a batch's plants stay as small as
  // they were (a generator is 2.5 KB)
  std::vector<double> delay_line_;
  std::size_t delay_head_ = 0;
  std::vector<GaussianNoise> command_noise_;
  // last: its 2.6 KB (a Mersenne Twister's state) are read only by the loop
  // with sensors
  SensorModel sensors_;
};

// Inline: a loop's period (loop/period.hpp) copies the measurement field by
// field. Out of line, the copy read it back in 16-byte halves of 8-byte
// stores, which the CPU cannot forward: a stall that took a third of
// StepPeriod's time in a batch.
inline Measurement SimulatedPlant::Read() noexcept {
  Measurement m;
  m.t_s = t_;
  if (params_.ideal) {
    m.positions = x_.head<3>();
    m.full_state = x_;
    m.has_full_state = true;
  } else {
    m.positions = sensors_.Read(x_.head<3>());
  }
  return m;
}

// Inline, as Read is: a batch writes every run's command every period.
inline void SimulatedPlant::Write(double u_v) noexcept {
  if (drive_effects_) u_v = Drive(u_v);
  if (params_.computation_delay_s > 0.0) {
    u_pending_ = u_v;
    pending_ = true;
  } else {
    u_active_ = u_v;
  }
}

// the force on the cart for command u in state z (the pulse at the step's start)
inline double SimulatedPlant::ForceNow(double u_v, const State& z) const noexcept {
  if (params_.ideal) return u_v;
  return actuator_.Force(u_v, z[3]) + params_.force_pulse.ForceAt(t_);
}

inline const EulerLagrangeModel::Trig& SimulatedPlant::CarriedTrig() noexcept {
  if (!(x_[1] == trig_th1_ && x_[2] == trig_th2_)) {
    SinCos2(x_[1], x_[2], trig_.s1, trig_.c1, trig_.s2, trig_.c2);
  }
  return trig_;
}

}  // namespace cpdip
