// Design: lqr, dlqr, lqrd, bryson, the analysis of a given K, and the whole
// design path of `cpdip lqr` (design()).

#include <fmt/format.h>

#include <Eigen/LU>

#include <cmath>
#include <limits>

#include "common.hpp"
#include "cpdip/control/analysis.hpp"
#include "cpdip/control/design.hpp"
#include "cpdip/control/lqr.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/docs/design.hpp"
#include "cpdip/numerics/linear_response.hpp"
#include "cpdip/paper/paper.hpp"

namespace cpdip::py {
namespace {

struct Weights {
  Eigen::MatrixXd A, B, Q, R;
};

// A n x n, B n x m, Q n x n (or its diagonal), R m x m (or a number)
Weights CheckWeights(const pyb::object& a, const pyb::object& b, const pyb::object& q,
                     const pyb::object& r) {
  Weights w;
  w.A = ToMatrix(a, "A");
  if (w.A.rows() != w.A.cols()) {
    throw InputError(
        fmt::format("A: expected a square matrix, got {} x {}", w.A.rows(), w.A.cols()));
  }
  const Eigen::Index n = w.A.rows();
  w.B = ToMatrix(b, "B", n);
  const Eigen::Index m = w.B.cols();
  Eigen::MatrixXd qm = ToMatrix(q, "Q");
  if (qm.cols() == 1 && qm.rows() == n && n > 1) qm = Eigen::MatrixXd(qm.col(0).asDiagonal());
  if (qm.rows() != n || qm.cols() != n) {
    throw InputError(fmt::format("Q: expected {0} x {0} (or its diagonal), got {1} x {2}", n,
                                 qm.rows(), qm.cols()));
  }
  w.Q = qm;
  Eigen::MatrixXd rm = ToMatrix(r, "R");
  if (rm.cols() == 1 && rm.rows() == m && m > 1) rm = Eigen::MatrixXd(rm.col(0).asDiagonal());
  if (rm.rows() != m || rm.cols() != m) {
    throw InputError(fmt::format("R: expected {0} x {0}, got {1} x {2}", m, rm.rows(), rm.cols()));
  }
  w.R = rm;
  return w;
}

// the margins as python-control's stability_margins and MATLAB's margin give
// them: an unbounded margin is inf (so 20 * log10 works), a gain that may
// drop to 0 a lower factor of 0 (-inf dB), no gain crossover a phase margin
// of inf; the frequencies None where there is none
pyb::dict MarginsDict(const Margins& mg) {
  const double inf = std::numeric_limits<double>::infinity();
  const auto opt = [](const std::optional<double>& v) {
    return v ? pyb::object(pyb::float_(*v)) : pyb::object(pyb::none());
  };
  const double upper = mg.gain_upper.value_or(inf), lower = mg.gain_lower.value_or(0.0);
  const auto db = [](double factor) { return 20.0 * std::log10(factor); };
  pyb::dict d;
  d["closed_loop_stable"] = mg.closed_loop_stable;
  d["gain_upper"] = upper;
  d["gain_upper_db"] = db(upper);
  d["gain_lower"] = lower;
  d["gain_lower_db"] = db(lower);
  d["phase_deg"] = mg.phase_deg.value_or(inf);
  d["gain_crossover_rad_s"] = opt(mg.gain_crossover_rad_s);
  d["phase_crossovers_rad_s"] = mg.phase_crossovers_rad_s;
  d["min_return_difference"] = mg.min_return_difference;
  return d;
}

// A square (n x n) and B with n rows
std::pair<Eigen::MatrixXd, Eigen::MatrixXd> System(const pyb::object& a, const pyb::object& b) {
  Eigen::MatrixXd A = ToMatrix(a, "A");
  if (A.rows() != A.cols()) {
    throw InputError(fmt::format("A: expected a square matrix, got {} x {}", A.rows(), A.cols()));
  }
  Eigen::MatrixXd B = ToMatrix(b, "B", A.rows());
  return {std::move(A), std::move(B)};
}

Eigen::MatrixXd GainOf(const pyb::object& k, Eigen::Index m, Eigen::Index n) {
  return ToMatrix(k, "K", m, n);
}

double PeriodOf(double ts) {
  if (!(ts >= 0.0) || !std::isfinite(ts)) {
    throw InputError(
        fmt::format("Ts = {}: expected a finite sample period >= 0 s (0: continuous)", ts));
  }
  return ts;
}

}  // namespace

void BindDesign(pyb::module_& m) {
  m.def(
      "lqr",
      [](const pyb::object& a, const pyb::object& b, const pyb::object& q, const pyb::object& r) {
        const Weights w = CheckWeights(a, b, q, r);
        const LqrResult res = Lqr(w.A, w.B, w.Q, w.R);
        return pyb::make_tuple(res.K, res.P);
      },
      pyb::arg("A"), pyb::arg("B"), pyb::arg("Q"), pyb::arg("R"),
      "(K, P), two values: the continuous LQR, u = -K x minimising the integral of x'Qx + "
      "u'Ru, P the CARE's stabilising solution (MATLAB's [K, S] = lqr(A, B, Q, R) without its "
      "E; python-control's lqr returns (K, S, E): the closed-loop poles E are cpdip.poles(A, "
      "B, K)). Q may be given as its diagonal, R as a number.");
  m.def(
      "dlqr",
      [](const pyb::object& a, const pyb::object& b, const pyb::object& q, const pyb::object& r) {
        const Weights w = CheckWeights(a, b, q, r);
        const LqrResult res = DiscreteLqr(w.A, w.B, w.Q, w.R);
        return pyb::make_tuple(res.K, res.P);
      },
      pyb::arg("A"), pyb::arg("B"), pyb::arg("Q"), pyb::arg("R"),
      "(K, P), two values: the discrete LQR on x[k+1] = A x[k] + B u[k], u[k] = -K x[k] "
      "(MATLAB's [K, S] = dlqr(...) without E; the poles: cpdip.poles(A, B, K, Ts)). A and B "
      "are the discrete system's: cpdip.c2d samples a continuous one.");
  m.def(
      "c2d",
      [](const pyb::object& a, const pyb::object& b, double ts) {
        const auto [A, B] = System(a, b);
        if (!(ts > 0.0) || !std::isfinite(ts)) {
          throw InputError(fmt::format("Ts = {}: expected a finite sample period > 0 s", ts));
        }
        const ZeroOrderHold z = DiscretizeZoh(A, B, ts);
        return pyb::make_tuple(z.Phi, z.Gamma);
      },
      pyb::arg("A"), pyb::arg("B"), pyb::arg("Ts"),
      "(Ad, Bd): the continuous system dx/dt = A x + B u sampled with a zero-order hold at Ts "
      "(s): x[k+1] = Ad x[k] + Bd u[k], Ad = exp(A Ts), Bd = the integral of exp(A t) B over "
      "[0, Ts] (MATLAB's c2d(sys, Ts, 'zoh'), python-control's sample_system, SciPy's "
      "cont2discrete). What poles, margins and cost_matrix take with Ts > 0.");
  m.def(
      "lqrd",
      [](const pyb::object& a, const pyb::object& b, const pyb::object& q, const pyb::object& r,
         double ts) {
        const Weights w = CheckWeights(a, b, q, r);
        if (!(ts > 0.0) || !std::isfinite(ts)) {
          throw InputError(fmt::format("Ts = {}: expected a finite sample period > 0 s", ts));
        }
        const LqrResult res = SampledLqr(w.A, w.B, w.Q, w.R, ts);
        return pyb::make_tuple(res.K, res.P);
      },
      pyb::arg("A"), pyb::arg("B"), pyb::arg("Q"), pyb::arg("R"), pyb::arg("Ts"),
      "(K, P): the continuous plant sampled with a zero-order hold at Ts (s), then dlqr on "
      "the same Q and R (`cpdip lqr --discrete`)");
  m.def(
      "bryson",
      [](const std::vector<double>& max_errors, double u_max) {
        const BrysonWeights w = Bryson(max_errors, u_max);
        return pyb::make_tuple(w.Q, w.R);
      },
      pyb::arg("max_errors"), pyb::arg("u_max") = paper::kUMaxVolts,
      "(Q, R) by Bryson's rule: Q = diag(1/e_i^2) (inf: no weight), R = 1/u_max^2 (V)");
  m.def(
      "poles",
      [](const pyb::object& a, const pyb::object& b, const pyb::object& k, double ts) {
        const auto [A, B] = System(a, b);
        const std::vector<Pole> p =
            ClosedLoopPoles(A, B, GainOf(k, B.cols(), A.rows()), PeriodOf(ts));
        Eigen::VectorXcd out(static_cast<Eigen::Index>(p.size()));
        for (std::size_t i = 0; i < p.size(); ++i) out[static_cast<Eigen::Index>(i)] = p[i].value;
        return out;
      },
      pyb::arg("A"), pyb::arg("B"), pyb::arg("K"), pyb::arg("Ts") = 0.0,
      "The closed loop's poles, eig(A - B K): s (Ts = 0: A, B continuous) or z (Ts > 0: A, B "
      "the discrete system x[k+1] = A x[k] + B u[k], e.g. from cpdip.c2d(A, B, Ts); not the "
      "continuous A, B), rightmost first");
  m.def(
      "margins",
      [](const pyb::object& a, const pyb::object& b, const pyb::object& k, double ts) {
        const auto [A, B] = System(a, b);
        if (B.cols() != 1) throw InputError("margins: expected one input (B n x 1)");
        return MarginsDict(LoopMargins(A, B, GainOf(k, 1, A.rows()), PeriodOf(ts)));
      },
      pyb::arg("A"), pyb::arg("B"), pyb::arg("K"), pyb::arg("Ts") = 0.0,
      "The loop's margins broken at the plant input, L(s) = K (sI - A)^-1 B (Ts = 0: A, B "
      "continuous), or L(z) = K (zI - A)^-1 B (Ts > 0: A, B the discrete system x[k+1] = A "
      "x[k] + B u[k], e.g. from cpdip.c2d(A, B, Ts); not the continuous A, B): the gain "
      "factors gain_upper (inf: unbounded) and gain_lower (0: the gain may drop to 0) with "
      "their *_db (20 log10), the phase margin phase_deg in deg (inf: no gain crossover), "
      "the crossover frequencies in rad/s (None: none), and the smallest |1 + L| (an LQR's "
      "is >= 1), as python-control's stability_margins gives them");
  m.def(
      "controllability",
      [](const pyb::object& a, const pyb::object& b) {
        const auto [A, B] = System(a, b);
        const ControllabilityReport c = Controllability(A, B);
        pyb::dict d;
        d["rank"] = c.rank;
        d["singular_values"] = c.singular_values;
        d["condition"] = c.condition;
        d["pbh_min"] = c.pbh_min;
        return d;
      },
      pyb::arg("A"), pyb::arg("B"),
      "The rank and singular values of [B, AB, ..., A^(n-1) B] and the PBH test's smallest "
      "singular value");
  m.def(
      "cost_matrix",
      [](const pyb::object& a, const pyb::object& b, const pyb::object& k, const pyb::object& q,
         const pyb::object& r, double ts) -> pyb::object {
        const Weights w = CheckWeights(a, b, q, r);
        const auto p =
            CostMatrixOfGain(w.A, w.B, GainOf(k, w.B.cols(), w.A.rows()), w.Q, w.R, PeriodOf(ts));
        if (!p) return pyb::none();
        return pyb::cast(*p);
      },
      pyb::arg("A"), pyb::arg("B"), pyb::arg("K"), pyb::arg("Q"), pyb::arg("R"),
      pyb::arg("Ts") = 0.0,
      "P with x0' P x0 the cost of a given K from x0 (a Lyapunov equation; Ts > 0: the Stein "
      "equation, A and B the discrete system, e.g. from cpdip.c2d); None when the loop is "
      "unstable");
  m.def(
      "design",
      [](const pyb::object& rig, const std::string& model, const pyb::object& q, double r,
         const pyb::object& bryson, double umax, bool discrete, double ts, const pyb::object& gain,
         const pyb::object& x0, const std::string& actuator) {
        const Rig rg = ToRig(rig);
        DesignModel dm = MakeDesignModel(rg, model, "model");
        if (!actuator.empty())
          dm = WithDrive(dm, rg.actuator, ParseActuatorModel(actuator, "actuator"));
        DesignRequest rq;
        if (!bryson.is_none()) {
          if (!q.is_none())
            throw InputError("bryson sets Q and R from the largest errors: give it without q");
          const BrysonWeights w = Bryson(bryson.cast<std::vector<double>>(), umax);
          rq.Q = w.Q;
          rq.R = w.R;
        } else {
          const Eigen::MatrixXd qd =
              q.is_none()
                  ? Eigen::MatrixXd(Eigen::Map<const Eigen::VectorXd>(paper::kQDiagonal.data(), 6))
                  : ToMatrix(q, "q", 6, 1);
          rq.Q = qd.col(0).asDiagonal();
          if (!(r > 0.0) || !std::isfinite(r)) {
            throw InputError(fmt::format("r = {}: expected a finite weight > 0", r));
          }
          rq.R = Eigen::MatrixXd::Constant(1, 1, r);
        }
        rq.discrete = discrete;
        if (discrete && (!(ts > 0.0) || !std::isfinite(ts))) {
          throw InputError(fmt::format("Ts = {}: expected a finite sample period > 0 s", ts));
        }
        rq.period_s = ts;
        if (!gain.is_none()) rq.given_gain = ToMatrix(gain, "gain", 1, 6) * dm.to_mechanical;
        const State x = x0.is_none() ? paper::Fig3InitialState() : ToState(x0, "x0");
        rq.x0 = dm.to_mechanical.inverse() * Eigen::VectorXd(x);
        return FromJson(docs::DesignJson(DesignAndAnalyse(dm, rq)));
      },
      pyb::kw_only(), pyb::arg("rig") = pyb::none(), pyb::arg("model") = "el",
      pyb::arg("q") = pyb::none(), pyb::arg("r") = paper::kR, pyb::arg("bryson") = pyb::none(),
      pyb::arg("umax") = paper::kUMaxVolts, pyb::arg("discrete") = false,
      pyb::arg("Ts") = paper::kTs, pyb::arg("gain") = pyb::none(), pyb::arg("x0") = pyb::none(),
      pyb::arg("actuator") = "",
      "The whole design path of `cpdip lqr` as its JSON (a dict): the model ('el', "
      "'paper-circuit', 'exact-circuit'), Q's diagonal q (default the paper's), r, or "
      "Bryson's largest errors; discrete at Ts; or a given gain analysed; the poles, margins, "
      "controllability and the cost-to-go from x0 (default Fig 3's).");
}

}  // namespace cpdip::py
