// The loop's parts on their own: the controller against closed forms of its
// law and its filters, the supervisor's every trip and its latch, the
// simulated plant's computation delay against the exact sampled solution,
// and the period step's promise to allocate nothing.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <numbers>
#include <utility>

#include "cpdip/control/controller.hpp"
#include "cpdip/control/kalman.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/loop/period.hpp"
#include "cpdip/loop/supervisor.hpp"
#include "cpdip/numerics/linear_response.hpp"
#include "cpdip/paper/presets.hpp"
#include "cpdip/plant/simulated_plant.hpp"
#include "cpdip/sim/simulator.hpp"

// Counting every allocation of this test program: the real-time promise of
// Controller::Step, Supervisor::Update and the period step is that a loop
// calls them without one. (GCC cannot see that the replaced new and delete
// below pair malloc with free, hence the pragma.)
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
namespace {
std::atomic<long> g_allocations{0};
}
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  ++g_allocations;
  return std::malloc(n == 0 ? 1 : n);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }

namespace cpdip {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

ControllerParams PaperController() {
  ControllerParams p = ControllerParams::FromRig(DefaultRig());
  p.K << 31.6228, -152.2980, -363.5368, 28.6113, -40.1372, -25.3043;  // eq 31
  return p;
}

Measurement At(double t, double x, double th1, double th2) {
  Measurement m;
  m.t_s = t;
  m.positions << x, th1, th2;
  return m;
}

TEST(Controller, AConstantInputGivesTheProportionalLawOnceTheFiltersSettle) {
  ControllerParams p = PaperController();
  p.x_ref << 0.01, 0.0, 0.0, 0.0, 0.0, 0.0;
  Controller c(p);
  const double x = 0.03, th1 = 0.004, th2 = -0.002;
  // switched on elsewhere: the filters must forget their start
  c.Reset(At(0.0, 0.0, 0.0, 0.0));
  ControllerOutput out;
  for (int k = 0; k < 2000; ++k) out = c.Step(At(k * 1e-3, x, th1, th2));
  // u = -K (y - x_ref) with zero rates, written out by hand
  const double expected = -(p.K(0, 0) * (x - 0.01) + p.K(0, 1) * th1 + p.K(0, 2) * th2);
  // the slowest transient, zeta Wc = 0.9 * 2 pi * 10 = 56.5/s, is e^-113 after 2 s: the
  // rates are round-off (1e-13 rad/s at most), times gains of ~40 and a margin of 10
  EXPECT_NEAR(out.u_v, expected, 1e-10);
  EXPECT_NEAR(out.estimate[3], 0.0, 1e-12);
  EXPECT_EQ(out.estimate[1], th1);  // positions pass through as read
  EXPECT_FALSE(out.saturated);
  // started at rest on the reading itself, the rates are exactly 0 at once (the
  // only difference left: Eigen's dot product sums in another order, ulps of 1 V)
  c.Reset(At(0.0, x, th1, th2));
  const ControllerOutput first = c.Step(At(0.0, x, th1, th2));
  EXPECT_EQ(first.estimate.tail<3>(), Eigen::Vector3d::Zero());
  EXPECT_NEAR(first.u_v, expected, 1e-14);
}

TEST(Controller, ARampOnAnAngleReadsItsSlopeAsTheRate) {
  // the Tustin filter's steady-state response to a ramp a t is a exactly:
  // (1 - z^-1) H(z) aT z^-1 / (1 - z^-1)^2 at z = 1 gives aT 2 b0 / (1 + a1 + a2) = a
  ControllerParams p = PaperController();
  p.max_voltage_v = kInf;  // the law alone: the ramp's command passes 10 V
  Controller c(p);
  const double a = 0.3;  // rad/s on th2
  c.Reset(At(0.0, 0.0, 0.0, 0.0));
  ControllerOutput out;
  double t = 0.0;
  for (int k = 0; k < 3000; ++k) {
    t = k * 1e-3;
    out = c.Step(At(t, 0.0, 0.0, a * t));
  }
  // transient e^-56.5 t gone after 3 s (1e-74); round-off of a ramp of 0.9 rad
  // through a filter of gain ~1/T: 1e-12 rad/s
  EXPECT_NEAR(out.estimate[5], a, 1e-10);
  EXPECT_NEAR(out.estimate[4], 0.0, 1e-12);
  // the command: K3 th2 is ~330 V here, so its round-off (1e-13 V) and the
  // rate's (1e-10 rad/s times K6 = 25) bound the error by 1e-8 V
  EXPECT_NEAR(out.u_v, -(p.K(0, 2) * a * t + p.K(0, 5) * a), 1e-8);
}

TEST(Controller, TheLimitsHold) {
  ControllerParams p = PaperController();
  p.max_slew_v_per_s = 2000.0;  // 2 V per 1 ms period
  Controller c(p);
  c.Reset(At(0.0, 0.0, 0.0, 0.0));
  // a step that asks for -K y = +15.2 V: the command climbs 2 V a period to 10 V
  const Measurement m = At(0.0, 0.0, 0.1, 0.0);
  ASSERT_GT(Controller::Law(p, (State() << 0, 0.1, 0, 0, 0, 0).finished()), 10.0);
  double last = 0.0;
  for (int k = 1; k <= 8; ++k) {
    const ControllerOutput out = c.Step(m);
    EXPECT_DOUBLE_EQ(out.u_v, std::min(2.0 * k, 10.0)) << k;
    EXPECT_LE(std::abs(out.u_v - last), 2.0 + 1e-12);
    EXPECT_TRUE(out.saturated);
    last = out.u_v;
  }
  // without the slew limit, +-10 V at once, both ways
  p.max_slew_v_per_s = kInf;
  Controller d(p);
  d.Reset(m);
  EXPECT_EQ(d.Step(m).u_v, 10.0);
  EXPECT_EQ(d.Step(At(0.0, 0.0, -0.1, 0.0)).u_v, -10.0);
  // the test signal is added before the limit
  p.test_signal.impulse_amplitude_v = 50.0;
  p.test_signal.impulse_start_s = 0.0;
  Controller e(p);
  const Measurement rest = At(0.0, 0.0, 0.0, 0.0);
  e.Reset(rest);
  EXPECT_EQ(e.Step(rest).u_v, 10.0);
}

TEST(Controller, CountsAndPositionsGiveTheSameCommand) {
  const ControllerParams p = PaperController();
  Controller a(p), b(p);
  Measurement counts;
  counts.in_counts = true;
  counts.positions << 123.0, -45.0, 77.0;
  Measurement positions = counts;
  positions.in_counts = false;
  positions.positions = counts.positions.cwiseProduct(p.resolution);
  // the resolutions: 50 mm over 4096 counts, 2 pi over 4000 and 12000
  EXPECT_DOUBLE_EQ(p.resolution[0], 0.05 / 4096);
  EXPECT_DOUBLE_EQ(p.resolution[2], 2 * std::numbers::pi / 12000);
  a.Reset(counts);
  b.Reset(positions);
  EXPECT_EQ(a.Step(counts).u_v, b.Step(positions).u_v);
}

TEST(Controller, ParametersAreValidatedWithNyquist) {
  const auto refused = [](const ControllerParams& p, const char* what) {
    try {
      Controller c(p);
    } catch (const InputError& e) {
      return std::string(e.what()).find(what) != std::string::npos;
    }
    return false;
  };
  ControllerParams p = PaperController();
  p.period_s = 0.01;  // Nyquist 50 Hz: the 50 Hz cart filter is at it
  EXPECT_TRUE(refused(p, "cart filter cutoff 50 Hz is at or above the Nyquist frequency 50 Hz"));
  p.full_state = true;  // no filters: nothing to refuse
  EXPECT_NO_THROW(Controller{p});
  p = PaperController();
  p.K(0, 3) = std::nan("");
  EXPECT_TRUE(refused(p, "finite"));
  p = PaperController();
  p.max_voltage_v = 0.0;
  EXPECT_TRUE(refused(p, "max voltage"));
  p = PaperController();
  p.max_slew_v_per_s = -1.0;
  EXPECT_TRUE(refused(p, "slew"));
  p = PaperController();
  p.filters.damping = 0.0;
  EXPECT_TRUE(refused(p, "damping"));
}

// --------------------------------------------------------------------------

ControllerOutput Output(double x, double th1, double th2, double xd, double th1d, double th2d) {
  ControllerOutput o;
  o.estimate << x, th1, th2, xd, th1d, th2d;
  o.u_v = 1.5;
  return o;
}

SupervisorLimits Tight() {
  SupervisorLimits l;
  l.cart_travel_m = 0.3;
  l.angle_window_rad = 0.2;
  l.cart_rate_m_per_s = 1.0;
  l.link_rate_rad_per_s = 5.0;
  l.stale_after_s = 0.002;
  return l;
}

// the branch-free finiteness test the supervisor and the simulator ask of
// every period's state, against std::isfinite entry by entry, with every
// special value in every position
TEST(AllFinite, AgreesWithIsfiniteEntryByEntry) {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double specials[] = {0.0,
                             -0.0,
                             1.5,
                             -2.0e300,
                             std::numeric_limits<double>::max(),
                             -std::numeric_limits<double>::max(),
                             std::numeric_limits<double>::denorm_min(),
                             inf,
                             -inf,
                             nan,
                             -nan};
  for (int pos = 0; pos < 6; ++pos) {
    for (const double a : specials) {
      for (const double b : specials) {
        State x;
        x << 0.1, -0.2, 0.3, 1e10, -1e-10, 7.0;
        x[pos] = a;
        x[(pos + 3) % 6] = b;
        bool expected = true;
        for (int i = 0; i < 6; ++i) expected = expected && std::isfinite(x[i]);
        EXPECT_EQ(AllFinite(x), expected) << "entries " << x.transpose();
      }
    }
  }
}

TEST(Supervisor, EveryTripHasItsReason) {
  const Measurement m = At(1.0, 0, 0, 0);
  struct Case {
    Measurement m;
    ControllerOutput out;
    double now;
    TripReason reason;
    double value;
  };
  Measurement sick = m;
  sick.healthy = false;
  const std::vector<Case> cases = {
      {m, Output(0, 0, 0, 0, 0, 0), 1.0, TripReason::kNone, 0.0},
      {sick, Output(0, 0, 0, 0, 0, 0), 1.0, TripReason::kUnhealthy, 0.0},
      {m, Output(0, 0, 0, 0, 0, 0), 1.003, TripReason::kStale, 0.003},
      {m, Output(0, std::nan(""), 0, 0, 0, 0), 1.0, TripReason::kNonFinite, 0.0},
      {m, Output(-0.31, 0, 0, 0, 0, 0), 1.0, TripReason::kCartTravel, 0.31},
      {m, Output(0, 0.21, 0, 0, 0, 0), 1.0, TripReason::kAngleWindow, 0.21},
      // the top link's absolute angle th1 + th2, though neither alone passes
      {m, Output(0, 0.15, 0.1, 0, 0, 0), 1.0, TripReason::kAngleWindow, 0.25},
      {m, Output(0, 0, 0, 1.2, 0, 0), 1.0, TripReason::kCartRate, 1.2},
      {m, Output(0, 0, 0, 0, 0, -6.0), 1.0, TripReason::kLinkRate, 6.0},
  };
  for (const Case& c : cases) {
    Supervisor s(Tight());
    s.Arm();
    const double u = s.Update(c.m, c.out, c.now);
    EXPECT_EQ(s.trip().reason, c.reason) << ToString(c.reason);
    if (c.reason == TripReason::kNone) {
      EXPECT_EQ(s.state(), SupervisorState::kRunning);
      EXPECT_EQ(u, 1.5);
    } else {
      EXPECT_EQ(s.state(), SupervisorState::kTripped) << ToString(c.reason);
      EXPECT_EQ(u, 0.0) << ToString(c.reason);
      EXPECT_NEAR(s.trip().value, c.value, 1e-12) << ToString(c.reason);
      EXPECT_EQ(s.trip().t_s, c.now);
      EXPECT_FALSE(Describe(s.trip()).empty());
    }
  }
  // a NaN command is caught as well as a NaN estimate
  Supervisor s(Tight());
  s.Arm();
  ControllerOutput nan_u = Output(0, 0, 0, 0, 0, 0);
  nan_u.u_v = std::nan("");
  EXPECT_EQ(s.Update(m, nan_u, 1.0), 0.0);
  EXPECT_EQ(s.trip().reason, TripReason::kNonFinite);
}

TEST(Supervisor, ATripLatchesUntilClearedWithinLimits) {
  Supervisor s(Tight());
  const Measurement m = At(0.0, 0, 0, 0);
  const ControllerOutput ok = Output(0, 0, 0, 0, 0, 0), out = Output(0, 0.5, 0, 0, 0, 0);
  // disarmed: 0 V, no trip, whatever comes
  EXPECT_EQ(s.Update(m, out, 0.0), 0.0);
  EXPECT_EQ(s.state(), SupervisorState::kDisarmed);
  s.Arm();
  EXPECT_EQ(s.state(), SupervisorState::kArmed);
  EXPECT_EQ(s.Update(m, ok, 0.0), 1.5);
  EXPECT_EQ(s.state(), SupervisorState::kRunning);
  EXPECT_EQ(s.Update(m, out, 0.0), 0.0);  // trips
  ASSERT_TRUE(s.tripped());
  // latched: back within limits, still 0 V and tripped; Arm does not clear it
  for (int k = 0; k < 5; ++k) EXPECT_EQ(s.Update(m, ok, 0.0), 0.0);
  s.Arm();
  EXPECT_TRUE(s.tripped());
  EXPECT_EQ(s.trip().reason, TripReason::kAngleWindow);
  // a later trip from outside does not overwrite the first reason
  s.TripNow(TripReason::kOperator, 3.0);
  EXPECT_EQ(s.trip().reason, TripReason::kAngleWindow);
  // clearing while out of limits is refused
  EXPECT_FALSE(s.Clear(m, out, 0.0));
  EXPECT_TRUE(s.tripped());
  // within limits it clears to disarmed, and must be armed again
  EXPECT_TRUE(s.Clear(m, ok, 0.0));
  EXPECT_EQ(s.state(), SupervisorState::kDisarmed);
  EXPECT_EQ(s.Update(m, ok, 0.0), 0.0);
  s.Arm();
  EXPECT_EQ(s.Update(m, ok, 0.0), 1.5);
  // and trips from outside are latched too
  s.TripNow(TripReason::kOverrun, 4.0, 3.0, 3.0);
  EXPECT_EQ(s.Update(m, ok, 4.0), 0.0);
  EXPECT_EQ(s.trip().reason, TripReason::kOverrun);
}

TEST(Supervisor, LimitsAreValidated) {
  SupervisorLimits l;
  EXPECT_NO_THROW(Supervisor{l});  // all off
  l.angle_window_rad = 0.0;
  EXPECT_THROW(Supervisor{l}, InputError);
  l.angle_window_rad = std::nan("");
  EXPECT_THROW(Supervisor{l}, InputError);
}

// --------------------------------------------------------------------------

TEST(Simulator, TheSupervisorTripsOnTheEstimateAndHoldsZeroVolts) {
  SimulationConfig c = Preset("fig6");
  c.duration_s = 3.0;
  c.supervisor.angle_window_rad = 0.01;  // 0.57 deg: fig6 passes it in its first swing
  const SimulationResult r = Simulate(c);
  ASSERT_TRUE(r.tripped);
  EXPECT_EQ(r.trip_reason, "angle_window");
  // the trip is at the first sample whose *estimate* leaves the window
  double first = -1.0;
  for (const Sample& s : r.trajectory) {
    if (std::abs(s.estimated[1]) > 0.01 || std::abs(s.estimated[1] + s.estimated[2]) > 0.01) {
      first = s.t;
      break;
    }
  }
  EXPECT_EQ(*r.trip_at_s, first);
  for (const Sample& s : r.trajectory) {
    if (s.t >= first) {
      EXPECT_EQ(s.u, 0.0) << s.t;
    }
  }
  EXPECT_TRUE(r.fell);  // with 0 V the links fall, as a rig's would
  // the default limits trip none of the presets
  for (const std::string& name : PresetNames()) {
    EXPECT_FALSE(Simulate(Preset(name)).tripped) << name;
  }
}

TEST(Simulator, AComputationDelayFollowsTheExactDelayedSampledSolution) {
  // the ideal loop, small enough to be linear, with the command taking effect
  // d into each period: x(t_k + d) = e^{Ad} x_k + G_d u_{k-1},
  // x_{k+1} = e^{A(T-d)} x(t_k + d) + G_{T-d} u_k (zero-order holds)
  SimulationConfig c = Preset("fig6");
  c.ideal = true;
  c.duration_s = 2.0;
  c.computation_delay_s = 0.4e-3;
  c.x0 << 0.0, 1e-5, -1e-5, 0.0, 0.0, 0.0;
  const SimulationResult r = Simulate(c);
  ASSERT_FALSE(r.fell);
  const Linearization lin = EulerLagrangeModel(c.rig).Linearize(Equilibrium::kUpright);
  const ZeroOrderHold a = DiscretizeZoh(lin.A, lin.B, c.computation_delay_s);
  const ZeroOrderHold b = DiscretizeZoh(lin.A, lin.B, 1e-3 - c.computation_delay_s);
  Eigen::VectorXd x = c.x0;
  double u_prev = 0.0, worst = 0.0, peak = 0.0;
  for (const Sample& s : r.trajectory) {
    worst = std::max(worst, (s.x - x).cwiseAbs().maxCoeff());
    peak = std::max(peak, x.cwiseAbs().maxCoeff());
    const double u = -(c.controller.K * x)(0, 0);
    x = b.Phi * (a.Phi * x + a.Gamma * u_prev) + b.Gamma * u;
    u_prev = u;
  }
  // as the undelayed case (test_sim): O(|x|^2) nonlinearity and RK4's error,
  // far below 1e-6 of the largest state
  EXPECT_LT(worst, 1e-6 * peak);
  // and the delay matters: without it the run differs by more than that
  c.computation_delay_s = 0.0;
  const SimulationResult r0 = Simulate(c);
  double apart = 0.0;
  for (std::size_t k = 0; k < r.trajectory.size(); ++k) {
    apart = std::max(apart, (r.trajectory[k].x - r0.trajectory[k].x).cwiseAbs().maxCoeff());
  }
  EXPECT_GT(apart, 1e-3 * peak);
}

TEST(Simulator, BatchRefusesABadConfigurationBeforeRunningAny) {
  std::vector<SimulationConfig> configs(3, Preset("fig6"));
  configs[1].controller.period_s = 0.01;  // the 50 Hz cart filter at Nyquist
  try {
    SimulateBatch(configs, 2);
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("run 2: controller: cart filter cutoff"),
              std::string::npos)
        << e.what();
  }
}

TEST(Simulator, ARecordingNoMemoryHoldsIsRefused) {
  SimulationConfig c = Preset("fig6");
  c.duration_s = 1e6;  // 1e9 samples of ~150 bytes
  EXPECT_THROW(ValidateSimulation(c), InputError);
  c.record = false;  // a summary alone needs no memory per sample
  EXPECT_NO_THROW(ValidateSimulation(c));
}

TEST(Loop, ThePeriodStepAllocatesNothing) {
  SimulationConfig c = Preset("fig7");
  SimulatedPlant plant(EffectivePlantParams(c), c.x0);
  Controller controller(EffectiveControllerParams(c));
  Supervisor supervisor(EffectiveSupervisorLimits(c));
  supervisor.Arm();
  const Measurement m0;
  const ControllerOutput o0;
  static_assert(noexcept(controller.Step(m0)));
  static_assert(noexcept(supervisor.Update(m0, o0, 0.0)));
  static_assert(noexcept(plant.Read()));
  static_assert(noexcept(plant.Write(0.0)));
  double sum = 0.0;
  const long before = g_allocations.load();
  for (int k = 0; k < 1000; ++k) {
    const PeriodResult p = StepPeriod(plant, controller, supervisor, k == 0, k * 1e-3);
    sum += p.u_v;
    plant.Advance(1e-3);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(std::isfinite(sum));
  EXPECT_EQ(supervisor.state(), SupervisorState::kRunning);
}

// every estimator with every law (control/estimators.hpp, control/laws.hpp):
// the parts the parameters name, each period noexcept and allocation-free,
// the command finite, the schedule's periods planned and then the catch
TEST(Loop, EveryEstimatorWithEveryLawStepsWithoutAllocating) {
  struct Kind {
    const char* name;
    EstimatorKind estimator;
    bool full_state, on_error;
  };
  const Kind kinds[] = {{"filters", EstimatorKind::kFilters, false, false},
                        {"filters on the tracking error", EstimatorKind::kFilters, false, true},
                        {"kalman", EstimatorKind::kKalman, false, false},
                        {"ekf", EstimatorKind::kExtendedKalman, false, false},
                        {"tvkf", EstimatorKind::kPlanKalman, false, false},
                        {"filters-kalman", EstimatorKind::kFiltersThenKalman, false, true},
                        {"full state", EstimatorKind::kFilters, true, false}};
  for (const Kind& kind : kinds) {
    for (const bool schedule : {false, true}) {
      if (kind.on_error && !schedule) continue;  // (the error needs a plan)
      SCOPED_TRACE(std::string(kind.name) + (schedule ? ", a schedule" : ", stationary"));
      SimulationConfig c = Preset("fig7");
      c.controller.estimator = kind.estimator;
      c.ideal = kind.full_state;
      const int n = 300;
      if (schedule) {
        auto s = std::make_shared<TrackingSchedule>();
        for (int k = 0; k <= n; ++k) s->x.push_back(c.x0 * (1.0 - static_cast<double>(k) / n));
        s->u.assign(n, 0.0);
        s->K.assign(n, c.controller.K);
        // (the Kalman filter along the plan's linearisation: the upright model's)
        const EstimatorModel upright = DesignEstimatorModel(
            c.rig, 1e-3, EstimatorKind::kKalman, std::nullopt, Eigen::Vector3d::Constant(1e-6));
        s->Phi.assign(n, upright.Ad);
        s->Gamma.assign(n, upright.Bd);
        s->filter_tracking_error = kind.on_error;
        c.controller.tracking = s;
      }
      SimulatedPlant plant(EffectivePlantParams(c), c.x0);
      Controller controller(EffectiveControllerParams(c));
      EXPECT_EQ(controller.params().tracking != nullptr, schedule);
      Supervisor supervisor(EffectiveSupervisorLimits(c));
      supervisor.Arm();
      double sum = 0.0;
      int planned = 0;
      const long before = g_allocations.load();
      for (int k = 0; k < 600; ++k) {
        const PeriodResult p = StepPeriod(plant, controller, supervisor, k == 0, k * 1e-3);
        sum += p.u_v;
        planned += p.output.planned != nullptr;
        if (k == 100) controller.Skip(2);  // the skipped periods' prediction allocates nothing
        plant.Advance(1e-3);
      }
      EXPECT_EQ(g_allocations.load() - before, 0);
      EXPECT_TRUE(std::isfinite(sum));
      // the schedule's n periods, less the two skipped ones, are planned ones
      EXPECT_EQ(planned, schedule ? n - 2 : 0);
      EXPECT_EQ(controller.caught(), schedule);
      EXPECT_FALSE(supervisor.tripped()) << Describe(supervisor.trip());
    }
  }
}

// a swing-up's schedule (here a short made-up one: the catch comes at
// period 300) through the period step: no allocation, before or after the
// catch, and the hand-over at the schedule's end
TEST(Loop, TheTrackingPeriodAllocatesNothingAndHandsOverAtTheEnd) {
  SimulationConfig c = Preset("fig7");
  auto s = std::make_shared<TrackingSchedule>();
  const int n = 300;
  for (int k = 0; k <= n; ++k) s->x.push_back(c.x0 * (1.0 - static_cast<double>(k) / n));
  s->u.assign(n, 0.0);
  s->K.assign(n, c.controller.K);
  c.controller.tracking = s;
  SimulatedPlant plant(EffectivePlantParams(c), c.x0);
  Controller controller(EffectiveControllerParams(c));
  Supervisor supervisor(EffectiveSupervisorLimits(c));
  supervisor.Arm();
  const long before = g_allocations.load();
  int planned = 0, caught_at = -1;
  for (int k = 0; k < 1000; ++k) {
    const PeriodResult p = StepPeriod(plant, controller, supervisor, k == 0, k * 1e-3);
    planned += p.output.planned != nullptr;
    if (caught_at < 0 && controller.caught()) caught_at = k;
    plant.Advance(1e-3);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_EQ(planned, n);  // periods 0 .. n - 1 track the schedule
  EXPECT_EQ(caught_at, n);
  EXPECT_FALSE(supervisor.tripped()) << Describe(supervisor.trip());
}

// during a swing the angle window gives way to the tracking error, checked
// per coordinate; after the catch (no planned state) the window holds again
TEST(Supervisor, DuringASwingTheTrackingErrorTripsNotTheAngleWindow) {
  SupervisorLimits l;
  l.angle_window_rad = 0.5;
  l.tracking_error << 0.1, 0.2, 0.2, 1.0, 2.0, 2.0;
  Supervisor sup(l);
  sup.Arm();
  Measurement m;
  ControllerOutput out;
  out.estimate << 0.0, 3.0, 0.1, 0.0, 0.0, 0.0;  // hanging-ish: far outside the window
  const State plan{0.0, 2.9, 0.0, 0.0, 0.0, 0.0};
  out.planned = &plan;
  EXPECT_EQ(sup.Check(m, out, 0.0).reason, TripReason::kNone);
  out.estimate[1] = 3.25;  // 0.35 rad from the plan, over its 0.2 rad bound
  const Trip t = sup.Check(m, out, 0.5);
  EXPECT_EQ(t.reason, TripReason::kTracking);
  EXPECT_EQ(t.coordinate, 1);
  EXPECT_NEAR(t.value, 0.35, 1e-12);
  EXPECT_EQ(t.limit, 0.2);
  EXPECT_NE(Describe(t).find("th1 left the plan by 0.3500 rad"), std::string::npos) << Describe(t);
  EXPECT_EQ(ToString(t.reason), "tracking");
  EXPECT_EQ(sup.Update(m, out, 0.5), 0.0);  // latched at 0 V
  EXPECT_TRUE(sup.tripped());
  // the catch: no plan, the window again
  Supervisor after(l);
  after.Arm();
  out.planned = nullptr;
  out.estimate << 0.0, 0.6, 0.0, 0.0, 0.0, 0.0;
  EXPECT_EQ(after.Check(m, out, 1.0).reason, TripReason::kAngleWindow);
}

}  // namespace
}  // namespace cpdip
