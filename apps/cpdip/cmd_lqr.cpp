// cpdip lqr: design an LQR (continuous or sampled) or analyse a given K.

#include <fmt/format.h>

#include <Eigen/LU>
#include <iostream>

#include "cli_util.hpp"
#include "commands.hpp"
#include "cpdip/control/lqr.hpp"
#include "cpdip/core/error.hpp"
#include "lqr_report.hpp"

namespace cpdip::cli {
namespace {

struct LqrOptions {
  std::string params;
  std::string model = "el";
  std::string q = "10,100,2500,0,0.1,0.1";
  double r = 0.01;
  std::string bryson;
  double umax = 10.0;
  bool discrete = false;
  double ts = 1e-3;
  std::string gain;
  std::string x0 = "0,-0.3,0.5,0,0,0";
  bool json = false;
};

void RunLqr(const LqrOptions& o, const CLI::App& app) {
  if (!o.bryson.empty() && (app.count("--q") || app.count("--r"))) {
    throw InputError("--bryson sets Q and R from the largest errors: give it without --q and --r");
  }
  if (app.count("--umax") && o.bryson.empty()) {
    throw InputError("--umax is the largest input of Bryson's rule: give --bryson too");
  }
  if (app.count("--ts") && !o.discrete) {
    throw InputError("--ts is the sample period of a discrete design: give --discrete too");
  }
  const DesignModel model = MakeDesignModel(LoadRigOption(o.params), o.model);
  DesignRequest rq;
  if (!o.bryson.empty()) {
    const BrysonWeights w = Bryson(ParseNumberList("--bryson", o.bryson, 6, true), o.umax);
    rq.Q = w.Q;
    rq.R = w.R;
  } else {
    const std::vector<double> q = ParseNumberList("--q", o.q, 6);
    rq.Q = Eigen::Map<const Eigen::VectorXd>(q.data(), 6).asDiagonal();
    if (!(o.r > 0.0) || !std::isfinite(o.r)) {
      throw InputError(fmt::format("--r {}: expected a finite weight > 0", o.r));
    }
    rq.R = Eigen::MatrixXd::Constant(1, 1, o.r);
  }
  rq.discrete = o.discrete;
  rq.period_s = o.ts;
  if (o.discrete && (!(o.ts > 0.0) || !std::isfinite(o.ts))) {
    throw InputError(fmt::format("--ts {}: expected a finite sample period > 0 s", o.ts));
  }
  if (!o.gain.empty()) {
    const std::vector<double> k = ParseNumberList("--gain", o.gain, 6);
    // the given K acts on the mechanical state; in the model's coordinates it is K S
    const Eigen::MatrixXd k_mech = Eigen::Map<const Eigen::MatrixXd>(k.data(), 1, 6);
    rq.given_gain = k_mech * model.to_mechanical;
  }
  const std::vector<double> x0 = ParseNumberList("--x0", o.x0, 6);
  rq.x0 = model.to_mechanical.inverse() * Eigen::Map<const Eigen::VectorXd>(x0.data(), 6);
  const DesignReport report = DesignAndAnalyse(model, rq);
  if (o.json) {
    EmitJson(DesignJson(report));
  } else {
    std::cout << DesignText(report);
  }
}

}  // namespace

void AddLqrCommand(CLI::App& app) {
  static LqrOptions opt;
  CLI::App* c = app.add_subcommand(
      "lqr", "Design an LQR (u = -Kx) or analyse a given K: poles, margins, cost-to-go");
  c->add_option("--model", opt.model,
                "el (default: the Euler-Lagrange linearisation), paper-circuit (eqs 22-23), "
                "exact-circuit");
  c->add_option("--q", opt.q, "diagonal of Q (default the paper's 10,100,2500,0,0.1,0.1)");
  c->add_option("--r", opt.r, "R (default the paper's 0.01)");
  c->add_option("--bryson", opt.bryson,
                "largest acceptable error of each state (inf: no weight): Q = diag(1/e^2)");
  c->add_option("--umax", opt.umax, "largest input for Bryson's rule, R = 1/umax^2 (default 10)");
  c->add_flag("--discrete", opt.discrete,
              "design on the zero-order-hold plant at --ts (MATLAB dlqr convention)");
  c->add_option("--ts", opt.ts, "sample period for --discrete, s (default 0.001)");
  c->add_option("--gain", opt.gain,
                "analyse this K (on [x, th1, th2, xd, th1d, th2d]) instead of designing one");
  c->add_option("--x0", opt.x0,
                "initial state for the cost-to-go, mechanical order (default 0,-0.3,0.5,0,0,0)");
  c->add_option("--params", opt.params, "rig file (TOML); the built-in rig when absent");
  c->add_flag("--json", opt.json, "machine-readable JSON on stdout");
  c->callback([c] { RunLqr(opt, *c); });
}

}  // namespace cpdip::cli
