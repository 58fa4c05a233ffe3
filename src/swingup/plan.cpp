#include "cpdip/swingup/plan.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <numbers>

#include <fmt/format.h>

#include "cpdip/core/error.hpp"
#include "cpdip/numerics/rk4.hpp"
#include "cpdip/swingup/collocation.hpp"
#include "cpdip/swingup/dynamics.hpp"
#include "cpdip/swingup/problem.hpp"

namespace cpdip::swingup {
namespace {

using Ipopt::Index;
using Ipopt::Number;

std::string StatusName(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level:
      return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected:
      return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates:
      return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop:
      return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found:
      return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed:
      return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation:
      return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded:
      return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition:
      return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option:
      return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected:
      return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception:
      return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown:
      return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory:
      return "Insufficient_Memory";
    case Ipopt::Internal_Error:
      return "Internal_Error";
  }
  return "unknown";
}

// The transcription. Variables: for k = 0..N-1 the block [x_k, u_k, x_c, u_c]
// (14), then [x_N, u_N], then T when the duration is free. Constraints: per
// interval 6 Hermite rows then 6 Simpson rows; then, in speed mode with a
// force limit, the drive's force at every knot and midpoint (2N + 1 rows).
class Transcription : public Ipopt::TNLP {
 public:
  Transcription(const DriveModel& dm, const PlanRequest& r, double duration_s, bool free_time,
                const Collocation* warm)
      : dm_(dm),
        r_(r),
        n_(r.intervals),
        free_time_(free_time),
        warm_(warm),
        hs_(dm, r.intervals, free_time, duration_s),
        problem_(MakeCollocationProblem(dm, r, duration_s, free_time, warm)) {
    u_max_ = problem_.u_max_v;
    force_rows_ = problem_.force_rows;
  }
  Index NumVars() const { return hs_.NumVars(); }
  Index NumDefects() const { return hs_.NumDefects(); }
  Index NumForceRows() const { return force_rows_ ? 2 * n_ + 1 : 0; }
  // the variable offset of knot k and of midpoint k
  static Index Knot(int k) { return HermiteSimpson::Knot(k); }
  static Index Mid(int k) { return HermiteSimpson::Mid(k); }
  Index TimeIndex() const { return hs_.TimeIndex(); }
  double Duration(const Number* z) const { return hs_.Duration(z); }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = NumVars();
    m = NumDefects() + NumForceRows();
    nnz_jac_g = hs_.JacobianNonZeros() + NumForceRows() * 2;
    nnz_h_lag = hs_.HessianNonZeros();
    index_style = C_STYLE;
    return true;
  }

  // the problem's bounds and guess (swingup/problem.hpp), as they are
  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    (void)n, (void)m;
    std::copy(problem_.z_lower.begin(), problem_.z_lower.end(), x_l);
    std::copy(problem_.z_upper.begin(), problem_.z_upper.end(), x_u);
    std::copy(problem_.g_lower.begin(), problem_.g_lower.end(), g_l);
    std::copy(problem_.g_upper.begin(), problem_.g_upper.end(), g_u);
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* z, bool init_z, Number* z_L, Number* z_U,
                          Index m, bool init_lambda, Number* lambda) override {
    (void)init_x;
    std::copy(problem_.guess.begin(), problem_.guess.end(), z);
    // the same problem solved before: IPOPT's multipliers too
    if (problem_.same_as_warm) {
      if (init_z && static_cast<Index>(warm_->z_lower.size()) == n) {
        std::copy(warm_->z_lower.begin(), warm_->z_lower.end(), z_L);
        std::copy(warm_->z_upper.begin(), warm_->z_upper.end(), z_U);
      }
      if (init_lambda && static_cast<Index>(warm_->lambda.size()) == m)
        std::copy(warm_->lambda.begin(), warm_->lambda.end(), lambda);
    }
    return true;
  }

  // min-time: T + w int u^2, w small enough that the energy term stays a
  // tie-break (at most 1% of T at full voltage throughout)
  double EnergyWeight() const { return free_time_ ? 0.01 / (u_max_ * u_max_) : 1.0; }

  bool eval_f(Index, const Number* z, bool, Number& obj) override {
    obj = EnergyWeight() * hs_.Energy(z) + (free_time_ ? z[TimeIndex()] : 0.0);
    return true;
  }

  bool eval_grad_f(Index, const Number* z, bool, Number* grad) override {
    hs_.EnergyGradient(z, grad);
    const double w = EnergyWeight();
    for (Index j = 0; j < NumVars(); ++j) grad[j] *= w;
    if (free_time_) grad[TimeIndex()] += 1.0;
    return true;
  }

  bool eval_g(Index, const Number* z, bool, Index, Number* g) override {
    hs_.Defects(z, g);
    if (force_rows_) {
      Index row = NumDefects();
      for (int k = 0; k <= n_; ++k) {
        g[row++] = dm_.Force(z[Knot(k) + kControl], z[Knot(k) + 3]);
        if (k < n_) g[row++] = dm_.Force(z[Mid(k) + kControl], z[Mid(k) + 3]);
      }
    }
    return true;
  }

  bool eval_jac_g(Index, const Number* z, bool, Index, Index, Index* iRow, Index* jCol,
                  Number* values) override {
    const Index defect_entries = hs_.JacobianNonZeros();
    if (values == nullptr) {
      hs_.JacobianPattern(iRow, jCol);
      if (force_rows_) {
        Index e = defect_entries, row = NumDefects();
        for (int k = 0; k <= n_; ++k) {
          for (const Index base : {Knot(k), k < n_ ? Mid(k) : Index{-1}}) {
            if (base < 0) continue;
            iRow[e] = row, jCol[e] = base + 3, ++e;
            iRow[e] = row, jCol[e] = base + kControl, ++e;
            ++row;
          }
        }
      }
      return true;
    }
    hs_.JacobianValues(z, values);
    if (force_rows_) {
      Index e = defect_entries;
      for (int p = 0; p < 2 * n_ + 1; ++p) values[e++] = dm_.beta, values[e++] = dm_.alpha;
    }
    return true;
  }

  bool eval_h(Index, const Number* z, bool, Number obj_factor, Index, const Number* lambda, bool,
              Index, Index* iRow, Index* jCol, Number* values) override {
    if (values == nullptr) {
      hs_.HessianPattern(iRow, jCol);
    } else {
      // the force rows are linear: only the defects and the energy curve
      hs_.HessianValues(z, obj_factor * EnergyWeight(), lambda, values);
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* z, const Number* z_L,
                         const Number* z_U, Index m, const Number*, const Number* lambda, Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    Collocation& c = result_;
    c.duration_s = Duration(z);
    c.x.assign(n_ + 1, State::Zero());
    c.u.assign(n_ + 1, 0.0);
    c.x_mid.assign(n_, State::Zero());
    c.u_mid.assign(n_, 0.0);
    for (int k = 0; k <= n_; ++k) {
      c.x[k] = Eigen::Map<const State>(z + Knot(k));
      c.u[k] = z[Knot(k) + kControl];
      if (k == n_) break;
      c.x_mid[k] = Eigen::Map<const State>(z + Mid(k));
      c.u_mid[k] = z[Mid(k) + kControl];
    }
    c.z.assign(z, z + n);
    c.z_lower.assign(z_L, z_L + n);
    c.z_upper.assign(z_U, z_U + n);
    c.lambda.assign(lambda, lambda + m);
  }

  const Collocation& result() const { return result_; }
  bool SameAsWarm() const { return problem_.same_as_warm; }
  double u_max() const { return u_max_; }

 private:
  DriveModel dm_;
  PlanRequest r_;
  int n_;
  bool free_time_;
  const Collocation* warm_;
  double u_max_ = 0.0;
  bool force_rows_ = false;
  HermiteSimpson hs_;
  CollocationProblem problem_;
  Collocation result_;
};

struct Solve {
  Ipopt::ApplicationReturnStatus status = Ipopt::Internal_Error;
  Collocation collocation;
  int iterations = 0;
};

Solve RunIpopt(const DriveModel& dm, const PlanRequest& r, double duration_s, bool free_time,
               const Collocation* warm) {
  // one solver at a time in the process, from its making to its end:
  // Debian's IPOPT solves with the sequential MUMPS, whose state is global
  // (two solves on two threads of a Monte Carlo of replanned swings crash
  // in dmumps_c); a study of many plans runs them side by side as MPI ranks
  static std::mutex ipopt_mutex;
  const std::lock_guard<std::mutex> lock(ipopt_mutex);
  Ipopt::SmartPtr<Transcription> nlp = new Transcription(dm, r, duration_s, free_time, warm);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  Ipopt::OptionsList& o = *app->Options();
  o.SetIntegerValue("print_level", 0);
  o.SetStringValue("sb", "yes");  // no banner
  o.SetNumericValue("tol", r.tolerance);
  o.SetNumericValue("constr_viol_tol", r.tolerance);
  o.SetNumericValue("acceptable_tol", 1e-6);
  o.SetIntegerValue("max_iter", r.max_iterations);
  o.SetStringValue("linear_solver", "mumps");
  // IPOPT relaxes every bound, the defects' zero among them, by 1e-8 unless told
  // not to: the defects then stay within constr_viol_tol
  o.SetNumericValue("bound_relax_factor", 0.0);
  if (nlp->SameAsWarm()) {
    o.SetStringValue("warm_start_init_point", "yes");
    o.SetNumericValue("warm_start_bound_push", 1e-9);
    o.SetNumericValue("warm_start_mult_bound_push", 1e-9);
    o.SetNumericValue("mu_init", 1e-6);
  }
  Solve s;
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    s.status = Ipopt::Invalid_Option;
    return s;
  }
  s.status = app->OptimizeTNLP(nlp);
  if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics(); Ipopt::IsValid(stats))
    s.iterations = stats->IterationCount();
  s.collocation = nlp->result();
  return s;
}

bool Converged(Ipopt::ApplicationReturnStatus s) {
  return s == Ipopt::Solve_Succeeded || s == Ipopt::Solved_To_Acceptable_Level;
}

void Check(const PlanRequest& r) {
  auto bad = [](std::string_view what, double v, std::string_view expected) {
    throw InputError(fmt::format("swing-up plan: {} = {} ({})", what, v, expected));
  };
  const PlanLimits& L = r.limits;
  if (!(r.intervals >= 10 && r.intervals <= 5000))
    bad("intervals", r.intervals, "expected 10 .. 5000");
  // a swing-up is seconds long; the bound keeps the 1 ms samples (and their
  // gains) within memory
  constexpr double kLongest = 600.0;
  if (!r.min_time && !(r.duration_s > 0.0 && r.duration_s <= kLongest))
    bad("duration", r.duration_s, "expected a duration > 0 s and at most 600 s");
  if (r.min_time && !(r.min_duration_s > 0.0 && r.min_duration_s < r.max_duration_s &&
                      r.max_duration_s <= kLongest))
    bad("the shortest duration searched", r.min_duration_s,
        "expected 0 < shortest < longest <= 600 s");
  if (!(std::isfinite(L.max_voltage_v) && L.max_voltage_v > 0.0))
    bad("max voltage", L.max_voltage_v, "expected a finite voltage > 0 V");
  if (!(L.force_limit_n > 0.0)) bad("force limit", L.force_limit_n, "expected > 0 N");
  if (!(std::isfinite(L.rail_half_travel_m) && L.rail_half_travel_m > 0.0))
    bad("rail half travel", L.rail_half_travel_m, "expected a finite travel > 0 m");
  if (!(L.rail_margin_m >= 0.0 && L.rail_margin_m < L.rail_half_travel_m))
    bad("rail margin", L.rail_margin_m, "expected 0 <= margin < the rail's half travel");
  if (!(L.max_link_rate_rad_s > 0.0)) bad("link rate limit", L.max_link_rate_rad_s, "expected > 0");
  if (!(L.max_cart_speed_m_s > 0.0)) bad("cart speed limit", L.max_cart_speed_m_s, "expected > 0");
  if (!(std::isfinite(r.tolerance) && r.tolerance > 0.0 && r.tolerance < 1e-2))
    bad("tolerance", r.tolerance, "expected 0 < tolerance < 1e-2");
  if (r.start && !r.start->allFinite()) {
    throw InputError("swing-up plan: the start state must be finite");
  }
  if (r.min_time && (r.start || r.warm_offset_s != 0.0)) {
    throw InputError(
        "swing-up plan: a replan (a start or a warm offset) has its duration given: expected "
        "min_time false");
  }
  if (!std::isfinite(r.warm_offset_s) || r.warm_offset_s < 0.0)
    bad("warm offset", r.warm_offset_s, "expected a finite offset >= 0 s");
}

// the 1 ms samples of a converged collocation, and its figures
void Sample(const Rig& rig, Plan& plan, double max_voltage_v) {
  const Collocation& c = plan.collocation;
  const DriveModel dm = DriveModel::Of(EulerLagrangeModel(rig));
  const double Ts = plan.period_s;
  const int samples = static_cast<int>(std::lround(c.duration_s / Ts));
  plan.t.resize(samples + 1);
  plan.x.resize(samples + 1);
  plan.u.resize(samples + 1);
  // the command held over each sample: the collocation's quadratic at the
  // sample's middle, within the voltage limit (the bound holds at the knots
  // and midpoints only: where the command switches between the limits the
  // quadratic overshoots between them, by 0.9 V in the built-in rig's plan);
  // the last sample (the upright rest) holds 0 V
  for (int j = 0; j <= samples; ++j) {
    plan.t[j] = j * Ts;
    plan.u[j] =
        j == samples
            ? 0.0
            : std::clamp(InterpolateCollocation(dm, c, std::min((j + 0.5) * Ts, c.duration_s)).u,
                         -max_voltage_v, max_voltage_v);
  }
  // the states: within each interval the model itself, integrated from the
  // interval's knot under the held commands (classical RK4, 0.125 ms steps:
  // a local error near 1e-14 at the plan's rates), so that every sample is
  // on a true motion of the model; each knot starts afresh from the
  // collocation's state, which the defects keep within the method's local
  // error of where the previous interval's motion ended
  const int n = c.intervals();
  const double h = c.duration_s / n;
  auto advance = [&](State y, double u, double span) {
    const int steps = std::max(1, static_cast<int>(std::ceil(span / 1.25e-4 - 1e-9)));
    const auto f = [&](const State& s) { return State(dm.Derivative<double>(s, u)); };
    for (int i = 0; i < steps; ++i) y = Rk4Step(f, y, span / steps);
    return y;
  };
  int j = 0;
  for (int k = 0; k < n; ++k) {
    const double t_end = k + 1 == n ? c.duration_s : (k + 1) * h;
    double t = k * h;
    State y = c.x[k];
    for (; j < samples && plan.t[j] < t_end - 1e-12; ++j) {
      // from t to the sample's time: under the command of the sample before
      if (plan.t[j] > t + 1e-12) {
        y = advance(y, plan.u[std::max(j - 1, 0)], plan.t[j] - t);
        t = plan.t[j];
      }
      plan.x[j] = y;
    }
  }
  plan.x[samples] = c.x.back();  // the upright rest
  plan.max_abs_u_v = plan.max_abs_x_m = plan.max_abs_force_n = 0.0;
  auto visit = [&](const State& x, double u) {
    plan.max_abs_u_v = std::max(plan.max_abs_u_v, std::abs(u));
    plan.max_abs_x_m = std::max(plan.max_abs_x_m, std::abs(x[0]));
    plan.max_abs_force_n = std::max(plan.max_abs_force_n, std::abs(dm.Force(u, x[3])));
  };
  for (int k = 0; k < c.intervals(); ++k) visit(c.x[k], c.u[k]), visit(c.x_mid[k], c.u_mid[k]);
  visit(c.x.back(), c.u.back());
  double energy = 0.0;
  for (int k = 0; k < c.intervals(); ++k)
    energy += c.u[k] * c.u[k] + 4.0 * c.u_mid[k] * c.u_mid[k] + c.u[k + 1] * c.u[k + 1];
  plan.energy_v2s = energy * c.duration_s / (6.0 * c.intervals());
  plan.defect_max = MaxDefect(rig, c);
}

}  // namespace

PlanLimits LimitsOf(const Rig& rig) {
  PlanLimits L;
  L.max_voltage_v = rig.actuator.max_voltage_v;
  L.force_limit_n = rig.actuator.force_limit_n;
  L.rail_half_travel_m = rig.rail.half_travel_m;
  return L;
}

PlanPoint Interpolate(const Rig& rig, const Collocation& c, double t) {
  return InterpolateCollocation(DriveModel::Of(EulerLagrangeModel(rig)), c, t);
}

double MaxDefect(const Rig& rig, const Collocation& c) {
  const int n = c.intervals();
  const HermiteSimpson hs(DriveModel::Of(EulerLagrangeModel(rig)), n, false, c.duration_s);
  std::vector<double> z(hs.NumVars()), g(hs.NumDefects());
  for (int k = 0; k <= n; ++k) {
    std::copy(c.x[k].begin(), c.x[k].end(), z.begin() + HermiteSimpson::Knot(k));
    z[HermiteSimpson::Knot(k) + kControl] = c.u[k];
    if (k == n) break;
    std::copy(c.x_mid[k].begin(), c.x_mid[k].end(), z.begin() + HermiteSimpson::Mid(k));
    z[HermiteSimpson::Mid(k) + kControl] = c.u_mid[k];
  }
  hs.Defects(z.data(), g.data());
  double worst = 0.0;
  for (const double d : g) worst = std::max(worst, std::abs(d));
  return worst;
}

Plan PlanSwingUp(const Rig& rig, const PlanRequest& request, const Plan* warm) {
  Check(request);
  const EulerLagrangeModel model(rig);
  const DriveModel dm = DriveModel::Of(model);
  Plan plan;
  plan.limits = request.limits;
  const auto start = std::chrono::steady_clock::now();
  const bool replan = request.start.has_value() || request.warm_offset_s != 0.0;
  if (warm != nullptr && request.warm_offset_s != 0.0 &&
      !(request.warm_offset_s > 0.0 && request.warm_offset_s < warm->duration_s)) {
    throw InputError(
        fmt::format("swing-up plan: warm offset {} s: expected within the warm plan's 0 .. {} s",
                    request.warm_offset_s, warm->duration_s));
  }
  const Collocation* warm_c = warm != nullptr && warm->collocation.intervals() > 0 &&
                                      (replan || warm->collocation.intervals() == request.intervals)
                                  ? &warm->collocation
                                  : nullptr;
  Solve s;
  if (!request.min_time) {
    // the duration on the loop's 1 ms grid
    const double T = std::max(1.0, std::round(request.duration_s / plan.period_s)) * plan.period_s;
    s = RunIpopt(dm, request, T, false, warm_c);
    plan.solver.iterations = s.iterations;
  } else {
    // a plan at the longest duration searched (or the warm one), then T free,
    // then again at the shortest T rounded up to the loop's 1 ms
    Solve first = warm_c != nullptr ? Solve{Ipopt::Solve_Succeeded, *warm_c, 0}
                                    : RunIpopt(dm, request, request.max_duration_s, false, nullptr);
    plan.solver.iterations += first.iterations;
    s = first;
    if (Converged(first.status)) {
      Solve fast = RunIpopt(dm, request, first.collocation.duration_s, true, &first.collocation);
      plan.solver.iterations += fast.iterations;
      if (Converged(fast.status)) {
        const double T =
            std::ceil(fast.collocation.duration_s / plan.period_s - 1e-9) * plan.period_s;
        Solve fixed = RunIpopt(dm, request, T, false, &fast.collocation);
        plan.solver.iterations += fixed.iterations;
        s = Converged(fixed.status) ? fixed : fast;
      } else {
        s = fast;
      }
    }
  }
  plan.solver.time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  plan.solver.status = StatusName(s.status);
  plan.collocation = s.collocation;
  if (plan.collocation.intervals() == 0) return plan;
  plan.duration_s = plan.collocation.duration_s;
  Sample(rig, plan, request.limits.max_voltage_v);
  // within every limit, to the solver's tolerance (scaled: a bound of 10 V
  // met to 1e-9 relative)
  const PlanLimits& L = request.limits;
  const double slack = 1e-6;
  plan.feasible = Converged(s.status) && plan.max_abs_u_v <= L.max_voltage_v * (1 + slack) &&
                  plan.max_abs_x_m <= L.MaxCartTravel() * (1 + slack) + slack &&
                  plan.max_abs_force_n <= L.force_limit_n * (1 + slack) && plan.defect_max < 1e-6;
  return plan;
}

NeededLimits FindNeededLimits(const Rig& rig, const PlanRequest& request) {
  NeededLimits needed;
  auto feasible = [&](double voltage, double rail) {
    PlanRequest r = request;
    r.limits.max_voltage_v = voltage;
    r.limits.rail_half_travel_m = rail;
    return PlanSwingUp(rig, r, nullptr).feasible;
  };
  // bisection on a log scale between the rig's value (infeasible) and 10x,
  // to 2% (7 solves after the bracket)
  auto least = [&](double from, auto&& ok) -> std::optional<double> {
    double lo = from, hi = 10.0 * from;
    if (!ok(hi)) return std::nullopt;
    while (hi / lo > 1.02) {
      const double mid = std::sqrt(lo * hi);
      (ok(mid) ? hi : lo) = mid;
    }
    return hi;
  };
  const double v0 = request.limits.max_voltage_v, rail0 = request.limits.rail_half_travel_m;
  needed.max_voltage_searched_v = 10.0 * v0;
  needed.rail_searched_m = 10.0 * rail0;
  // each with the other limit as the request has it
  needed.max_voltage_v = least(v0, [&](double v) { return feasible(v, rail0); });
  needed.rail_half_travel_m = least(rail0, [&](double rail) { return feasible(v0, rail); });
  return needed;
}

}  // namespace cpdip::swingup
