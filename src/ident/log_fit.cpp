#include "cpdip/ident/log_fit.hpp"

#include <ceres/ceres.h>
#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <memory>
#include <thread>

#include "cpdip/core/error.hpp"
#include "log_model.hpp"

namespace cpdip {

namespace {

using ident::Constant;
using ident::kConstants;

struct KeyInfo {
  const char* key;
  int constant;  ///< ident::Constant, or -1 for the delay (scanned)
  double lower;  ///< the fit's bound
  double scale;  ///< a typical size, for a key whose value is 0
};

// the keys the model of the counts has (the schema's spelling)
constexpr KeyInfo kKeys[] = {
    {"cart.mass", ident::kCartMass, 1e-6, 0.1},
    {"cart.friction", ident::kCartFriction, 0.0, 0.1},
    {"cart.coulomb_friction", ident::kCoulomb, 0.0, 0.05},
    {"link1.mass", ident::kLink1Mass, 1e-6, 0.01},
    {"link1.com", ident::kLink1Com, 0.0, 0.01},
    {"link1.length", ident::kLink1Length, 1e-6, 0.01},
    {"link1.inertia", ident::kLink1Inertia, 0.0, 1e-4},
    {"link1.friction", ident::kLink1Friction, 0.0, 1e-4},
    {"link2.mass", ident::kLink2Mass, 1e-6, 0.01},
    {"link2.com", ident::kLink2Com, 0.0, 0.01},
    {"link2.inertia", ident::kLink2Inertia, 0.0, 1e-5},
    {"link2.friction", ident::kLink2Friction, 0.0, 1e-5},
    {"gravity", ident::kGravity, 1e-6, 1.0},
    {"actuator.newton_per_volt", ident::kNewtonPerVolt, 1e-6, 0.1},
    {"actuator.speed_per_volt", ident::kSpeedPerVolt, 1e-6, 0.01},
    {"actuator.speed_loop_gain", ident::kSpeedLoopGain, 1e-6, 1.0},
    {"actuator.lag_s", ident::kLag, 1e-6,
     1e-3},  // (> 0: the model's derivative in it is smooth there)
    {"actuator.delay_s", -1, 0.0, 1e-3},
};

constexpr int kMaxKeys = 12;

std::array<double, kConstants> Constants(const Rig& r) {
  std::array<double, kConstants> p{};
  p[ident::kCartMass] = r.cart.mass_kg;
  p[ident::kLink1Mass] = r.link1.mass_kg;
  p[ident::kLink2Mass] = r.link2.mass_kg;
  p[ident::kLink1Com] = r.link1.com_m;
  p[ident::kLink2Com] = r.link2.com_m;
  p[ident::kLink1Length] = r.link1.length_m;
  p[ident::kLink1Inertia] = r.link1.inertia_kg_m2;
  p[ident::kLink2Inertia] = r.link2.inertia_kg_m2;
  p[ident::kGravity] = r.gravity_m_per_s2;
  p[ident::kCartFriction] = r.cart.friction_n_s_per_m;
  p[ident::kLink1Friction] = r.link1.friction_n_m_s_per_rad;
  p[ident::kLink2Friction] = r.link2.friction_n_m_s_per_rad;
  p[ident::kCoulomb] = r.cart.coulomb_friction_n;
  p[ident::kNewtonPerVolt] = r.actuator.newton_per_volt;
  p[ident::kSpeedPerVolt] = r.actuator.speed_per_volt;
  p[ident::kSpeedLoopGain] = r.actuator.speed_loop_gain;
  p[ident::kLag] = r.actuator.lag_s;
  return p;
}

double* Member(Rig& r, int c) {
  switch (c) {
    case ident::kCartMass:
      return &r.cart.mass_kg;
    case ident::kLink1Mass:
      return &r.link1.mass_kg;
    case ident::kLink2Mass:
      return &r.link2.mass_kg;
    case ident::kLink1Com:
      return &r.link1.com_m;
    case ident::kLink2Com:
      return &r.link2.com_m;
    case ident::kLink1Length:
      return &r.link1.length_m;
    case ident::kLink1Inertia:
      return &r.link1.inertia_kg_m2;
    case ident::kLink2Inertia:
      return &r.link2.inertia_kg_m2;
    case ident::kGravity:
      return &r.gravity_m_per_s2;
    case ident::kCartFriction:
      return &r.cart.friction_n_s_per_m;
    case ident::kLink1Friction:
      return &r.link1.friction_n_m_s_per_rad;
    case ident::kLink2Friction:
      return &r.link2.friction_n_m_s_per_rad;
    case ident::kCoulomb:
      return &r.cart.coulomb_friction_n;
    case ident::kNewtonPerVolt:
      return &r.actuator.newton_per_volt;
    case ident::kSpeedPerVolt:
      return &r.actuator.speed_per_volt;
    case ident::kSpeedLoopGain:
      return &r.actuator.speed_loop_gain;
    case ident::kLag:
      return &r.actuator.lag_s;
    default:
      return nullptr;
  }
}

// what every window's cost reads
struct Shared {
  std::array<double, kConstants> base{};
  std::array<int, kMaxKeys> index{};  ///< the constant each fitted key is
  int n = 0;                          ///< fitted continuous keys
  ident::Form form;
  bool lagged = false;  ///< a lag in the model (fitted, or the rig's > 0)
  double ts = 1e-3;
  int substeps = 2;
  std::vector<double> u;  ///< the commands after the dead time, one per period
  const std::vector<Eigen::Vector3d>* y = nullptr;
  const RunRecord* run = nullptr;                    ///< for which readings are new
  Eigen::Vector3d weight = Eigen::Vector3d::Ones();  ///< 1 / each channel's noise
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  ///< the encoders' mean reading error
};

// the lag's voltage is the commands' own: run from this many periods before
// a window (the drive's lag is at most 1 s; e^-5 of a 0.1 s lag is left)
constexpr std::size_t kLagHistory = 500;

// the lag's voltage at period k0 (0 without a lag: the model then uses the command)
template <class T>
T LagVoltageAt(const Shared& s, const T& lag, std::size_t k0) {
  if (!s.lagged) return T(0.0);
  using std::exp;
  const std::size_t h0 = k0 > kLagHistory ? k0 - kLagHistory : 0;
  T v(s.u[h0]);
  if (!(lag > ident::kNoLag)) return T(k0 > 0 ? s.u[k0 - 1] : s.u[0]);
  const T decay = exp(-s.ts / lag);
  for (std::size_t k = h0; k < k0; ++k) v = s.u[k] + (v - s.u[k]) * decay;
  return v;
}

// A window simulated from its start under the constants p: each(j, x)
// sees the state at the window's j-th period (before its command acts)
template <class T, class Each>
void SimulateWindow(const Shared& s, const std::array<T, kConstants>& p, std::size_t k0,
                    std::size_t length, const T* start, Each&& each) {
  const ident::Model<T> m = ident::MakeModel(p, s.form, s.ts, s.substeps);
  T v = LagVoltageAt(s, p[ident::kLag], k0);
  Eigen::Matrix<T, 6, 1> x;
  for (int i = 0; i < 6; ++i) x[i] = start[i];
  for (std::size_t j = 0; j < length; ++j) {
    each(j, x);
    // (without a lag the period sets v to the command)
    if (j + 1 < length) ident::Period(m, x, v, s.u[k0 + j]);
  }
}

// A window's residuals from its start under the constants p: each
// position read against the one simulated, over the channel's noise
template <class T>
void WindowResiduals(const Shared& s, const std::array<T, kConstants>& p, std::size_t k0,
                     std::size_t length, const T* start, T* r) {
  const std::vector<Eigen::Vector3d>& y = *s.y;
  SimulateWindow(s, p, k0, length, start, [&](std::size_t j, const Eigen::Matrix<T, 6, 1>& x) {
    const std::size_t k = k0 + j;
    // (a stale reading, one the controller predicted, is a missing one)
    const bool fresh = s.run->Fresh(k);
    for (int c = 0; c < 3; ++c) {
      r[3 * j + static_cast<std::size_t>(c)] =
          fresh ? T((x[c] - s.offset[c] - y[k][c]) * s.weight[c]) : T(0.0);
    }
  });
}

// The model's constants: the rig's, the fitted keys' from theta
template <class T>
std::array<T, kConstants> WithKeys(const Shared& s, const T* theta) {
  std::array<T, kConstants> p;
  for (std::size_t i = 0; i < p.size(); ++i) p[i] = T(s.base[i]);
  for (int i = 0; i < s.n; ++i)
    p[static_cast<std::size_t>(s.index[static_cast<std::size_t>(i)])] = theta[i];
  return p;
}

// A window's residuals in its start and the keys
template <int N>
struct WindowCost {
  const Shared* s;
  std::size_t k0, length;
  template <class T>
  bool operator()(const T* start, const T* theta, T* r) const {
    WindowResiduals(*s, WithKeys(*s, theta), k0, length, start, r);
    return true;
  }
};

using WindowStates = std::vector<std::array<double, 6>>;

// One window's residuals in its start alone, the keys held (the windows'
// starts fitted one by one before they are fitted with the keys)
struct StartCost {
  const Shared* s;
  std::array<double, kConstants> p;
  std::size_t k0, length;
  template <class T>
  bool operator()(const T* start, T* r) const {
    std::array<T, kConstants> q;
    for (std::size_t i = 0; i < q.size(); ++i) q[i] = T(p[i]);
    WindowResiduals(*s, q, k0, length, start, r);
    return true;
  }
};

// Each window's start fitted alone under the keys theta, from `states`,
// where `refit` says. A joint fit from starts far off (the logged estimate
// is the controller's, of its own model) crawls: its one trust region is
// kept small by the worst window; alone, each window has its own. On two
// threads, the windows split between them.
void FitStarts(const Shared& s, const std::vector<double>& theta,
               const std::vector<std::size_t>& starts, std::size_t length, WindowStates& states,
               const std::vector<bool>& refit, int threads) {
  const std::array<double, kConstants> p = WithKeys(s, theta.data());
  const auto part = [&](std::size_t first, std::size_t stride) {
    for (std::size_t w = first; w < starts.size(); w += stride) {
      if (!refit[w]) continue;
      ceres::Problem problem;
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<StartCost, ceres::DYNAMIC, 6>(
              new StartCost{&s, p, starts[w], length}, static_cast<int>(3 * length)),
          nullptr, states[w].data());
      ceres::Solver::Options o;
      o.linear_solver_type = ceres::DENSE_QR;
      o.max_num_iterations = 30;
      o.function_tolerance = 1e-6;
      o.logging_type = ceres::SILENT;
      ceres::Solver::Summary summary;
      ceres::Solve(o, &problem, &summary);
    }
  };
  if (threads >= 2 && starts.size() >= 2) {
    std::thread other(part, 1, 2);
    part(0, 2);
    other.join();
  } else {
    part(0, 1);
  }
}

struct Solved {
  double cost = 0.0;
  int iterations = 0;
  bool converged = false;
  std::vector<double> theta;
  WindowStates states;      ///< each window's fitted start
  Eigen::MatrixXd reduced;  ///< J_theta' J_theta less the windows' states (Schur), when asked
  std::vector<Eigen::Vector3d> residuals;  ///< per fitted period (unweighted), when asked
  std::vector<double> gradient;  ///< the cost's in the keys, when some are held at a bound
};

// GCC 12 sees Eigen's vectorised 1 x 1 products (N = 1) read past their
// object (-Warray-bounds): a known false positive of its (GCC bug 106247)
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Warray-bounds"
#endif
template <int N>
Solved SolveN(const Shared& s, const std::vector<std::size_t>& starts, std::size_t length,
              WindowStates states, std::vector<double> theta, const std::vector<bool>& held,
              int max_iterations, int threads, bool analyse) {
  Solved out;
  out.states = std::move(states);
  ceres::Problem::Options po;
  ceres::Problem problem(po);
  for (std::size_t w = 0; w < starts.size(); ++w) {
    auto* cost = new ceres::AutoDiffCostFunction<WindowCost<N>, ceres::DYNAMIC, 6, N>(
        new WindowCost<N>{&s, starts[w], length}, static_cast<int>(3 * length));
    problem.AddResidualBlock(cost, nullptr, out.states[w].data(), theta.data());
  }
  // keys held at their bound: constant through the solve
  std::vector<int> constant;
  for (int i = 0; i < N; ++i) {
    if (held[static_cast<std::size_t>(i)]) constant.push_back(i);
  }
  if (static_cast<int>(constant.size()) == N) problem.SetParameterBlockConstant(theta.data());
  if (!constant.empty() && static_cast<int>(constant.size()) < N) {
    problem.SetManifold(theta.data(), new ceres::SubsetManifold(N, constant));
  }
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_SCHUR;
  o.num_threads = std::max(1, threads);
  o.max_num_iterations = max_iterations;
  o.function_tolerance = 1e-9;
  o.gradient_tolerance = 1e-14;
  o.parameter_tolerance = 1e-9;
  o.logging_type = ceres::SILENT;
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (auto& st : out.states) ordering->AddElementToGroup(st.data(), 0);
  ordering->AddElementToGroup(theta.data(), 1);
  o.linear_solver_ordering = ordering;
  ceres::Solver::Summary summary;
  ceres::Solve(o, &problem, &summary);
  out.cost = summary.final_cost;
  out.iterations = static_cast<int>(summary.iterations.size());
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  out.theta = theta;
  // from here the keys' every column, held or not
  if (!constant.empty()) {
    if (static_cast<int>(constant.size()) == N) {
      problem.SetParameterBlockVariable(theta.data());
    } else {
      problem.SetManifold(theta.data(), nullptr);
    }
  }
  if (!constant.empty()) {
    ceres::Problem::EvaluateOptions go;
    go.num_threads = o.num_threads;
    go.parameter_blocks = {theta.data()};
    problem.Evaluate(go, nullptr, nullptr, &out.gradient, nullptr);
  }
  if (!analyse) return out;

  // the residuals, and the Jacobian reduced to the keys: for each window,
  // S -= B' A^-1 B with A its states' normal block and B their coupling
  ceres::CRSMatrix jac;
  std::vector<double> res;
  ceres::Problem::EvaluateOptions eo;
  eo.num_threads = o.num_threads;
  // the columns: every window's state in order, then the keys
  for (auto& st : out.states) eo.parameter_blocks.push_back(st.data());
  eo.parameter_blocks.push_back(theta.data());
  problem.Evaluate(eo, nullptr, &res, nullptr, &jac);
  out.residuals.resize(res.size() / 3);
  for (std::size_t i = 0; i < out.residuals.size(); ++i) {
    for (int c = 0; c < 3; ++c)
      out.residuals[i][c] = res[3 * i + static_cast<std::size_t>(c)] / s.weight[c];
  }
  const int theta_col = static_cast<int>(6 * starts.size());
  Eigen::Matrix<double, N, N> S = Eigen::Matrix<double, N, N>::Zero();
  const std::size_t rows_per = 3 * length;
  for (std::size_t w = 0; w < starts.size(); ++w) {
    Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, N> B = Eigen::Matrix<double, 6, N>::Zero();
    Eigen::Matrix<double, N, N> C = Eigen::Matrix<double, N, N>::Zero();
    for (std::size_t rr = w * rows_per; rr < (w + 1) * rows_per; ++rr) {
      Eigen::Matrix<double, 6, 1> js = Eigen::Matrix<double, 6, 1>::Zero();
      Eigen::Matrix<double, N, 1> jt = Eigen::Matrix<double, N, 1>::Zero();
      for (int e = jac.rows[rr]; e < jac.rows[rr + 1]; ++e) {
        const int col = jac.cols[static_cast<std::size_t>(e)];
        const double val = jac.values[static_cast<std::size_t>(e)];
        if (col >= theta_col) {
          jt[col - theta_col] = val;
        } else {
          js[col - static_cast<int>(6 * w)] = val;
        }
      }
      A += js * js.transpose();
      B += js * jt.transpose();
      C += jt * jt.transpose();
    }
    S += C - B.transpose() * A.ldlt().solve(B);
  }
  out.reduced = S;
  return out;
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

// The model's state `length` periods on from x0 at period k0 under the
// keys theta: where the next window starts, as the window's own fit has it
// at its end (the residuals there small), a start far better than the
// estimate of a controller's model of another rig.
std::array<double, 6> Propagate(const Shared& s, const std::vector<double>& theta, std::size_t k0,
                                std::size_t length, const std::array<double, 6>& x0) {
  const std::array<double, kConstants> p = WithKeys(s, theta.data());
  double v = LagVoltageAt(s, p[ident::kLag], k0);
  Eigen::Matrix<double, 6, 1> x = Eigen::Map<const Eigen::Matrix<double, 6, 1>>(x0.data());
  const ident::Model<double> m = ident::MakeModel(p, s.form, s.ts, s.substeps);
  for (std::size_t k = k0; k < k0 + length && k < s.u.size(); ++k) {
    ident::Period(m, x, v, s.u[k]);
  }
  std::array<double, 6> out{};
  for (int i = 0; i < 6; ++i) out[static_cast<std::size_t>(i)] = x[i];
  return out;
}

// Each window's readings as the model predicts them from its start under
// the keys theta, window after window (LogFitSeries)
std::vector<Eigen::Vector3d> Predicted(const Shared& s, const std::vector<double>& theta,
                                       const std::vector<std::size_t>& starts, std::size_t length,
                                       const WindowStates& states) {
  const std::array<double, kConstants> p = WithKeys(s, theta.data());
  std::vector<Eigen::Vector3d> out;
  out.reserve(starts.size() * length);
  for (std::size_t w = 0; w < starts.size(); ++w) {
    SimulateWindow(s, p, starts[w], length, states[w].data(),
                   [&](std::size_t, const Eigen::Matrix<double, 6, 1>& x) {
                     out.push_back(x.head<3>() - s.offset);  // (the floor's reading)
                   });
  }
  return out;
}

Solved Solve(const Shared& s, const std::vector<std::size_t>& starts, std::size_t length,
             const WindowStates& states, const std::vector<double>& theta,
             const std::vector<bool>& held, int max_iterations, int threads, bool analyse) {
  switch (s.n) {
#define CPDIP_SOLVE(K) \
  case K:              \
    return SolveN<K>(s, starts, length, states, theta, held, max_iterations, threads, analyse);
    CPDIP_SOLVE(1)
    CPDIP_SOLVE(2)
    CPDIP_SOLVE(3)
    CPDIP_SOLVE(4)
    CPDIP_SOLVE(5)
    CPDIP_SOLVE(6)
    CPDIP_SOLVE(7)
    CPDIP_SOLVE(8)
    CPDIP_SOLVE(9)
    CPDIP_SOLVE(10)
    CPDIP_SOLVE(11)
    CPDIP_SOLVE(12)
#undef CPDIP_SOLVE
    default:
      throw InputError(
          fmt::format("identify: {} keys: expected 1 to {} continuous keys", s.n, kMaxKeys));
  }
}

// The keys' lower bounds by an active set, not by Ceres' bounds: Ceres
// projects a step that would cross a bound onto it, and a key resting
// there (the rail's viscous friction, say, with a Coulomb friction beside
// it) then slows Levenberg-Marquardt to a crawl (its steps' ratio of
// actual to predicted decrease stays near 1/4: 50 iterations, where the
// unbounded problem converges in 10). So: solve with the keys free; hold
// each that ends below its bound at the bound, and solve again; let go of
// a held key whose gradient points inside (the cost falls as it rises);
// until neither happens (the Karush-Kuhn-Tucker point of the bounded
// problem), at most twice the keys' number of rounds.
Solved SolveBounded(const Shared& s, const std::vector<std::size_t>& starts, std::size_t length,
                    const WindowStates& states, std::vector<double> theta,
                    const std::vector<double>& lower, std::vector<bool>& held, int max_iterations,
                    int threads, bool analyse) {
  const auto n = static_cast<std::size_t>(s.n);
  for (std::size_t i = 0; i < n; ++i) {
    if (held[i]) theta[i] = lower[i];
  }
  Solved r = Solve(s, starts, length, states, theta, held, max_iterations, threads, analyse);
  for (std::size_t round = 0; round < 2 * n; ++round) {
    bool changed = false;
    for (std::size_t i = 0; i < n; ++i) {
      if (!held[i] && r.theta[i] < lower[i]) {
        held[i] = true;
        r.theta[i] = lower[i];
        changed = true;
      } else if (held[i] && !r.gradient.empty() && r.gradient[i] < 0.0) {
        held[i] = false;
        changed = true;
      }
    }
    if (!changed) break;
    const int before = r.iterations;
    r = Solve(s, starts, length, r.states, r.theta, held, max_iterations, threads, analyse);
    r.iterations += before;
  }
  // (a key the last round let go of and that fell below again: at its
  // bound, and said so)
  for (std::size_t i = 0; i < n; ++i) {
    if (r.theta[i] < lower[i]) {
      r.theta[i] = lower[i];
      held[i] = true;
    }
  }
  return r;
}

double Resolution(const Rig& r, int channel) {
  const EncoderParams& e = r.encoders;
  const double per = e.quadrature ? 4.0 : 1.0;
  constexpr double kTwoPi = 6.283185307179586;
  if (channel == 0)
    return e.cart_travel_per_rev_m / (static_cast<double>(e.cart_counts_per_rev) * per);
  const auto lines = channel == 1 ? e.link1_counts_per_rev : e.link2_counts_per_rev;
  return kTwoPi / (static_cast<double>(lines) * per);
}

}  // namespace

const std::vector<std::string>& FittableKeys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> k;
    for (const KeyInfo& i : kKeys) k.emplace_back(i.key);
    return k;
  }();
  return keys;
}

LogFit FitLog(const Rig& start, const RunRecord& run, const LogFitOptions& o) {
  if (o.keys.empty()) throw InputError("identify: --fit: expected at least one rig key");
  // the keys: each known to the model, once
  std::vector<const KeyInfo*> keys;
  bool delay = false;
  for (const std::string& k : o.keys) {
    const KeyInfo* info = nullptr;
    for (const KeyInfo& i : kKeys) {
      if (k == i.key) info = &i;
    }
    bool in_schema = false;
    for (const SectionSpec& sec : RigSchema()) {
      for (const FieldSpec& f : sec.fields) in_schema = in_schema || QualifiedKey(sec, f) == k;
    }
    if (!in_schema) {
      throw InputError(
          fmt::format("identify: --fit {}: not a key of the rig schema (cpdip params "
                      "lists them); expected some of {}",
                      k, fmt::join(FittableKeys(), ", ")));
    }
    if (info == nullptr) {
      throw InputError(fmt::format(
          "identify: --fit {}: not in the model of the logged counts (it does not change how "
          "the rig moves under a command, as the encoders, the filters, the limits, the "
          "circuit and link 2's length do not); expected some of {}",
          k, fmt::join(FittableKeys(), ", ")));
    }
    if (std::find(keys.begin(), keys.end(), info) != keys.end()) {
      throw InputError(fmt::format("identify: --fit {}: given twice", k));
    }
    keys.push_back(info);
    if (info->constant < 0) delay = true;
  }
  const bool speed = start.actuator.model == ActuatorModel::kSpeed;
  for (const KeyInfo* k : keys) {
    const bool speed_key =
        k->constant == ident::kSpeedPerVolt || k->constant == ident::kSpeedLoopGain;
    if ((speed_key && !speed) || (k->constant == ident::kNewtonPerVolt && speed)) {
      throw InputError(fmt::format(
          "identify: --fit {}: the rig's drive is in {} mode, where this key does not act", k->key,
          speed ? "speed" : "force"));
    }
  }
  const double ts = run.period_s;
  if (!(ts > 0.0) || !std::isfinite(ts)) {
    throw InputError(fmt::format("identify: {}: period {} s: expected > 0", run.source, ts));
  }
  const auto length = static_cast<std::size_t>(std::llround(o.window_s / ts));
  if (!(o.window_s > 0.0) || length < 10) {
    throw InputError(fmt::format("identify: --window {} s: expected at least 10 periods ({} s)",
                                 o.window_s, 10 * ts));
  }
  if (length > run.size()) {
    throw InputError(
        fmt::format("identify: --window {} s is longer than the run ({} periods, {} s of {})",
                    o.window_s, run.size(), static_cast<double>(run.size()) * ts, run.source));
  }
  if (o.max_delay_periods < 0 || o.max_delay_periods > 100) {
    throw InputError(
        fmt::format("identify: --max-delay {}: expected 0 to 100 periods", o.max_delay_periods));
  }

  Shared s;
  s.base = Constants(start);
  s.form.speed = speed;
  s.form.paper_friction = start.friction_model == FrictionModel::kPaper;
  s.ts = ts;
  s.substeps = std::max(1, o.substeps);
  s.y = &run.measured;
  s.run = &run;
  std::vector<double> theta, lower;
  for (const KeyInfo* k : keys) {
    if (k->constant < 0) continue;
    s.index[static_cast<std::size_t>(s.n++)] = k->constant;
    theta.push_back(s.base[static_cast<std::size_t>(k->constant)]);
    lower.push_back(k->lower);
    if (k->constant == ident::kLag) s.lagged = true;
  }
  if (s.base[ident::kLag] > ident::kNoLag) s.lagged = true;
  if (s.n == 0) {
    throw InputError(
        "identify: --fit actuator.delay_s alone: the scan needs at least one "
        "continuous key beside it (actuator.newton_per_volt, say)");
  }
  if (s.n > kMaxKeys) {
    throw InputError(
        fmt::format("identify: --fit: {} continuous keys: expected at most {}", s.n, kMaxKeys));
  }
  // a lag fitted from 0 starts at a period's worth (the model's derivative
  // in the lag is nothing at none)
  for (int i = 0; i < s.n; ++i) {
    if (s.index[static_cast<std::size_t>(i)] == ident::kLag &&
        theta[static_cast<std::size_t>(i)] < ts) {
      theta[static_cast<std::size_t>(i)] = ts;
    }
  }
  for (int c = 0; c < 3; ++c) {
    const double q = Resolution(start, c);
    s.offset[c] = 0.5 * q;              // floor's reading: half a count low on average
    s.weight[c] = std::sqrt(12.0) / q;  // quantisation's deviation, until the residuals say
  }
  std::vector<std::size_t> starts;
  // the windows, end to end; a stale reading in one is a missing one, and
  // a window with fewer than half its readings new is left out (its start
  // would be seen too little)
  std::size_t fresh_readings = 0;
  for (std::size_t k0 = 0; k0 + length <= run.size(); k0 += length) {
    std::size_t fresh = 0;
    for (std::size_t j = 0; j < length; ++j) fresh += run.Fresh(k0 + j) ? 1 : 0;
    if (2 * fresh < length) continue;
    starts.push_back(k0);
    fresh_readings += fresh;
  }
  if (starts.empty()) {
    throw InputError(fmt::format(
        "identify: {}: no window of {} periods (--window {} s) with half its readings new: "
        "expected a run whose measurements came in time",
        run.source, length, o.window_s));
  }

  const int d0 = static_cast<int>(std::llround(start.actuator.delay_s / ts));
  const auto shift = [&](int d) {
    s.u.assign(run.size(), 0.0);
    for (std::size_t k = static_cast<std::size_t>(d); k < run.size(); ++k)
      s.u[k] = run.u_v[k - static_cast<std::size_t>(d)];
  };
  LogFit fit;
  int best_d = d0;
  // the windows' starts as logged (the controller's estimate)
  const auto logged = [&](const std::vector<std::size_t>& at) {
    WindowStates out(at.size());
    for (std::size_t w = 0; w < at.size(); ++w) {
      for (int i = 0; i < 6; ++i) out[w][static_cast<std::size_t>(i)] = run.estimate[at[w]][i];
    }
    return out;
  };
  WindowStates scanned;  // the scan's best fit's starts, on every scan_stride-th window
  std::vector<bool> held(theta.size(), false), scan_held;  // the keys at their bounds
  std::size_t scan_stride = 1;
  // the new readings a fit's residuals are of (the scan's windows: some)
  const auto readings = [&](const Solved& r) {
    if (r.residuals.size() == starts.size() * length) return fresh_readings;
    std::size_t n = 0;
    for (std::size_t w = 0; w < starts.size(); w += scan_stride) {
      for (std::size_t j = 0; j < length; ++j) n += run.Fresh(starts[w] + j) ? 1 : 0;
    }
    return n;
  };
  // each channel's noise from the residuals of a fit (at the weights so far)
  const auto reweight = [&](const Solved& r) {
    Eigen::Vector3d ms = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& e : r.residuals) ms += e.cwiseAbs2();
    ms /= static_cast<double>(readings(r));
    for (int c = 0; c < 3; ++c) {
      if (ms[c] > 0.0) s.weight[c] = 1.0 / std::sqrt(ms[c]);
    }
  };
  if (delay) {
    // the scan, on about 20 windows spread over the run (it compares
    // delays; the final fit uses all): the channels' noise from a fit at
    // the rig's delay, then the keys fitted at whole periods walking from
    // there, up and then down, each fit started from its neighbour's, each
    // walk ending where the cost rises past the interval's threshold (the
    // cost in the delay one valley: a fit at a wrong delay is worse the
    // further it is, the lag making up for a period at best)
    scan_stride = std::max<std::size_t>(1, (starts.size() + 10) / 20);
    std::vector<std::size_t> some;
    for (std::size_t w = 0; w < starts.size(); w += scan_stride) some.push_back(starts[w]);
    const int from = std::clamp(d0, 0, o.max_delay_periods);
    shift(from);
    WindowStates begin = logged(some);
    FitStarts(s, theta, some, length, begin, std::vector<bool>(some.size(), true), o.threads);
    const Solved first =
        SolveBounded(s, some, length, begin, theta, lower, held, 20, o.threads, true);
    reweight(first);
    fit.delay_costs.assign(static_cast<std::size_t>(o.max_delay_periods) + 1,
                           std::numeric_limits<double>::quiet_NaN());
    double best = std::numeric_limits<double>::infinity();
    const auto at = [&](int d, const Solved& near, std::vector<bool>& h) {
      shift(d);
      // (the starts first: the commands a period later move every window)
      WindowStates begin = near.states;
      FitStarts(s, near.theta, some, length, begin, std::vector<bool>(some.size(), true),
                o.threads);
      Solved r = SolveBounded(s, some, length, begin, near.theta, lower, h, 20, o.threads, false);
      fit.delay_costs[static_cast<std::size_t>(d)] = r.cost;
      if (r.cost < best) {
        best = r.cost;
        best_d = d;
        theta = r.theta;
        scanned = r.states;
        scan_held = h;
      }
      return r;
    };
    std::vector<bool> h0 = held;
    const Solved centre = at(from, first, h0);
    for (const int step : {1, -1}) {
      Solved near = centre;
      std::vector<bool> h = h0;
      for (int d = from + step; d >= 0 && d <= o.max_delay_periods; d += step) {
        const double before = near.cost;
        near = at(d, near, h);
        if (near.cost > before && 2.0 * (near.cost - best) > 3.84) break;
      }
    }
  }
  // the delays the scan cannot tell from the best at 95%: a likelihood
  // ratio (the residuals weighted by their own noise, so 2 x cost is a
  // chi-square) within 3.84, chi-square's 95% point at one degree
  int delay_lo = best_d, delay_hi = best_d;
  for (std::size_t d = 0; d < fit.delay_costs.size(); ++d) {
    // (NaN, a delay the walk did not reach, compares false)
    if (2.0 * (fit.delay_costs[d] - fit.delay_costs[static_cast<std::size_t>(best_d)]) <= 3.84) {
      delay_lo = std::min(delay_lo, static_cast<int>(d));
      delay_hi = std::max(delay_hi, static_cast<int>(d));
    }
  }
  shift(best_d);
  // every window's start: the scan's fit where it had the window; else
  // fitted alone under the scan's keys, from where the scan's fit ends for
  // the window after it, from the logged estimate beyond (a start
  // propagated further would grow with the rig's unstable pole)
  WindowStates states = logged(starts);
  std::vector<bool> refit(starts.size(), true);
  if (!scanned.empty()) {
    for (std::size_t w = 0; w < starts.size(); ++w) {
      if (w % scan_stride == 0) {
        states[w] = scanned[w / scan_stride];
        refit[w] = false;
      } else if (w % scan_stride == 1 && starts[w] == starts[w - 1] + length) {
        states[w] = Propagate(s, theta, starts[w - 1], length, states[w - 1]);
      }
    }
  }
  FitStarts(s, theta, starts, length, states, refit, o.threads);
  if (!scanned.empty()) held = scan_held;
  Solved r = SolveBounded(s, starts, length, states, theta, lower, held, o.max_iterations,
                          o.threads, true);
  // the residuals' own noise per channel, then once more with it as the
  // weights (from where the first ended)
  reweight(r);
  const int first_iterations = r.iterations;
  r = SolveBounded(s, starts, length, r.states, r.theta, lower, held, o.max_iterations, o.threads,
                   true);
  if (o.series) {
    fit.series.fitted = Predicted(s, r.theta, starts, length, r.states);
    for (std::size_t w = 0; w < starts.size(); ++w) {
      for (std::size_t j = 0; j < length; ++j) {
        fit.series.period.push_back(starts[w] + j);
        fit.series.window.push_back(static_cast<int>(w));
      }
    }
  }
  Eigen::Vector3d rms = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& e : r.residuals) rms += e.cwiseAbs2();
  rms = (rms / static_cast<double>(readings(r))).cwiseSqrt();

  // whiteness: each channel's autocorrelation within windows, at one
  // period (reported) and on until it first falls below 0 (Geyer's initial
  // positive sequence): the variance of a mean of correlated residuals
  // grows by 1 + 2 sum rho_k, the intervals by its root (an AR(1)'s
  // (1 + rho) / (1 - rho) when the residuals are one); the largest
  // channel's. (At one lag alone the drive's gain held the truth in 16 of
  // 20 seeded runs: its residuals stay correlated past a period.)
  const auto autocorrelation = [&](std::size_t lag) {
    Eigen::Vector3d num = Eigen::Vector3d::Zero(), den = Eigen::Vector3d::Zero();
    for (std::size_t w = 0; w < starts.size(); ++w) {
      for (std::size_t j = 0; j < length; ++j) {
        const Eigen::Vector3d& e = r.residuals[w * length + j];
        den += e.cwiseAbs2();
        if (j + lag < length) num += e.cwiseProduct(r.residuals[w * length + j + lag]);
      }
    }
    Eigen::Vector3d rho = Eigen::Vector3d::Zero();
    for (int c = 0; c < 3; ++c) rho[c] = den[c] > 0.0 ? num[c] / den[c] : 0.0;
    return rho;
  };
  fit.residual_lag1 = autocorrelation(1);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Array3i open = Eigen::Array3i::Ones();
  for (std::size_t lag = 1; lag < length / 2 && open.any(); ++lag) {
    const Eigen::Vector3d rho = autocorrelation(lag);
    for (int c = 0; c < 3; ++c) {
      if (!open[c]) continue;
      if (rho[c] <= 0.0) {
        open[c] = 0;
      } else {
        sum[c] += rho[c];
      }
    }
  }
  fit.interval_inflation = std::sqrt(1.0 + 2.0 * sum.maxCoeff());

  const auto covariance = [&](const Solved& q) {
    const std::size_t m = 3 * fresh_readings;
    const std::size_t p = static_cast<std::size_t>(s.n) + 6 * starts.size();
    const double sigma2 = m > p ? 2.0 * q.cost / static_cast<double>(m - p) : 1.0;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(q.reduced);
    const double top = eig.eigenvalues().maxCoeff();
    if (!(top > 0.0) || eig.eigenvalues().minCoeff() <= 1e-14 * top) {
      return Eigen::MatrixXd(
          Eigen::MatrixXd::Constant(s.n, s.n, std::numeric_limits<double>::infinity()));
    }
    return Eigen::MatrixXd(q.reduced.inverse() * sigma2 * fit.interval_inflation *
                           fit.interval_inflation);
  };
  const Eigen::MatrixXd cov = covariance(r);
  // the keys' intervals at every delay the scan cannot rule out, joined
  std::vector<std::pair<double, double>> hull(static_cast<std::size_t>(s.n));
  for (int k = 0; k < s.n; ++k) {
    const double h = 1.96 * std::sqrt(cov(k, k));
    hull[static_cast<std::size_t>(k)] = {r.theta[static_cast<std::size_t>(k)] - h,
                                         r.theta[static_cast<std::size_t>(k)] + h};
  }
  for (int d = delay_lo; d <= delay_hi; ++d) {
    if (d == best_d) continue;
    shift(d);
    std::vector<bool> h = held;
    const Solved q = SolveBounded(s, starts, length, r.states, r.theta, lower, h, o.max_iterations,
                                  o.threads, true);
    const Eigen::MatrixXd c = covariance(q);
    for (int k = 0; k < s.n; ++k) {
      const double h = 1.96 * std::sqrt(c(k, k));
      auto& [lo, hi] = hull[static_cast<std::size_t>(k)];
      lo = std::min(lo, q.theta[static_cast<std::size_t>(k)] - h);
      hi = std::max(hi, q.theta[static_cast<std::size_t>(k)] + h);
    }
  }

  if (o.series) {
    // the start rig at its best over the same windows: its keys, its dead
    // time, each window's start fitted alone under them
    shift(d0);
    std::vector<double> base;
    for (int k = 0; k < s.n; ++k)
      base.push_back(s.base[static_cast<std::size_t>(s.index[static_cast<std::size_t>(k)])]);
    WindowStates from = logged(starts);
    FitStarts(s, base, starts, length, from, std::vector<bool>(starts.size(), true), o.threads);
    fit.series.start = Predicted(s, base, starts, length, from);
  }

  fit.rig = start;
  int i = 0;
  std::vector<std::string> weak;
  for (const KeyInfo* k : keys) {
    FittedKey f;
    f.key = k->key;
    if (k->constant < 0) {
      f.start = start.actuator.delay_s;
      f.value = best_d * ts;
      f.ci95_lo = delay_lo * ts;
      f.ci95_hi = delay_hi * ts;
      fit.rig.actuator.delay_s = f.value;
    } else {
      f.start = s.base[static_cast<std::size_t>(k->constant)];
      f.value = r.theta[static_cast<std::size_t>(i)];
      f.std_error = std::sqrt(cov(i, i));
      // (the bound's side of an interval that reaches past it)
      f.ci95_lo = std::max(hull[static_cast<std::size_t>(i)].first, k->lower);
      f.ci95_hi = hull[static_cast<std::size_t>(i)].second;
      f.at_bound = held[static_cast<std::size_t>(i)];
      *Member(fit.rig, k->constant) = f.value;
      const double size = std::max({std::abs(f.value), std::abs(f.start), k->scale});
      if (!std::isfinite(f.std_error) || 0.5 * (f.ci95_hi - f.ci95_lo) > size) {
        weak.push_back(f.key);
      }
      ++i;
    }
    fit.fitted.push_back(f);
  }
  if (!weak.empty()) {
    throw InputError(fmt::format(
        "identify: {}: {} not identifiable from this run (the 95% interval wider than the value "
        "itself): the run does not excite {}; add an [excitation] to the scenario "
        "(docs/identification.md) or fit fewer keys",
        run.source, fmt::join(weak, ", "), weak.size() == 1 ? "it" : "them"));
  }
  fit.correlation = Eigen::MatrixXd::Identity(s.n, s.n);
  for (int a = 0; a < s.n; ++a) {
    for (int b = 0; b < s.n; ++b)
      fit.correlation(a, b) = cov(a, b) / std::sqrt(cov(a, a) * cov(b, b));
  }
  std::vector<std::string> continuous;
  for (const KeyInfo* k : keys) {
    if (k->constant >= 0) continuous.emplace_back(k->key);
  }
  for (int a = 0; a < s.n; ++a) {
    for (int b = a + 1; b < s.n; ++b) {
      if (std::abs(fit.correlation(a, b)) > 0.99) {
        fit.indistinguishable.emplace_back(continuous[static_cast<std::size_t>(a)],
                                           continuous[static_cast<std::size_t>(b)]);
      }
    }
  }
  fit.residual_rms = rms;
  fit.periods = fresh_readings;
  fit.windows = static_cast<int>(starts.size());
  fit.iterations = first_iterations + r.iterations;
  fit.converged = r.converged;
  fit.method = fmt::format(
      "multiple shooting: {} windows of {} periods ({} s), each from a state of its own (fitted "
      "alone first, the keys held), simulated under the logged commands (RK4, {} step{} a "
      "period); Levenberg-Marquardt (Ceres, automatic derivatives, the windows' states "
      "eliminated by a Schur complement), the keys' lower bounds by an active set, the residuals "
      "weighted by each channel's own RMS{}",
      fit.windows, length, static_cast<double>(length) * ts, s.substeps, s.substeps == 1 ? "" : "s",
      delay ? fmt::format("; the dead time by a walk over whole periods within 0 to {}, on {} "
                          "windows",
                          o.max_delay_periods, (starts.size() + scan_stride - 1) / scan_stride)
            : "");
  return fit;
}

}  // namespace cpdip
