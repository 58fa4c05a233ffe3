#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include <algorithm>
#include <mutex>

#include "cpdip/swingup/problem.hpp"
#include "ipopt_solve.hpp"
#include "ipopt_status.hpp"

// The adapter from the collocation problem (swingup/problem.hpp: its bounds,
// guess and layout) and its derivatives (swingup/collocation.hpp) to IPOPT's
// TNLP.

namespace cpdip::swingup::detail {
namespace {

using Ipopt::Index;
using Ipopt::Number;

// The transcription. Variables: for k = 0..N-1 the block [x_k, u_k, x_c, u_c]
// (14), then [x_N, u_N], then T (fixed by its bounds, or free). Constraints: per
// interval 6 Hermite rows then 6 Simpson rows; then, in speed mode with a
// force limit, the drive's force at every knot and midpoint (2N + 1 rows).
class Transcription : public Ipopt::TNLP {
 public:
  Transcription(const DriveModel& dm, const PlanRequest& r, double duration_s, bool free_time,
                const Collocation* warm)
      : dm_(dm),
        n_(r.intervals),
        warm_(warm),
        hs_(dm, r.intervals),
        problem_(MakeCollocationProblem(dm, r, duration_s, free_time, warm)) {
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

  // the problem's objective: time_weight T + energy_weight E (E alone for a
  // fixed T; for the shortest, T with E a tie-break)
  bool eval_f(Index, const Number* z, bool, Number& obj) override {
    obj = problem_.energy_weight * hs_.Energy(z) + problem_.time_weight * z[TimeIndex()];
    return true;
  }

  bool eval_grad_f(Index, const Number* z, bool, Number* grad) override {
    hs_.EnergyGradient(z, grad);
    const double w = problem_.energy_weight;
    for (Index j = 0; j < NumVars(); ++j) grad[j] *= w;
    grad[TimeIndex()] += problem_.time_weight;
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
      hs_.HessianValues(z, obj_factor * problem_.energy_weight, lambda, values);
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
    c.free_time = problem_.free_time;
  }

  const Collocation& result() const { return result_; }
  bool SameAsWarm() const { return problem_.same_as_warm; }

 private:
  DriveModel dm_;
  int n_;
  const Collocation* warm_;
  bool force_rows_ = false;
  HermiteSimpson hs_;
  CollocationProblem problem_;
  Collocation result_;
};

}  // namespace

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
  const auto finish = [&s](Ipopt::ApplicationReturnStatus status) {
    s.status = StatusName(status);
    s.converged = Converged(status);
  };
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    finish(Ipopt::Invalid_Option);
    return s;
  }
  finish(app->OptimizeTNLP(nlp));
  if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics(); Ipopt::IsValid(stats))
    s.iterations = stats->IterationCount();
  s.collocation = nlp->result();
  return s;
}

}  // namespace cpdip::swingup::detail
