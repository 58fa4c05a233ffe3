// cpdip lqr: design an LQR (continuous or sampled) or analyse a given K.

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <Eigen/LU>
#include <iostream>

#include "cli_util.hpp"
#include "commands.hpp"
#include "cpdip/control/lqr.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/docs/design.hpp"
#include "cpdip/io/mat_file.hpp"
#include "cpdip/paper/paper.hpp"

namespace cpdip::cli {
namespace {

// the paper's Q diagonal (Section 3) as the --q option writes it: "10,100,2500,0,0.1,0.1"
std::string PaperQText() { return fmt::format("{}", fmt::join(paper::kQDiagonal, ",")); }
// Fig 3's switch-on state as --x0 writes it: "0,-0.3,0.5,0,0,0"
std::string Fig3Text() {
  const Eigen::Matrix<double, 6, 1> x = paper::Fig3InitialState();
  return fmt::format("{}", fmt::join(x.data(), x.data() + x.size(), ","));
}

struct LqrOptions {
  std::string params;
  std::string model = "el";
  std::string actuator;  // "": the model's input is the force (1 V = 1 N)
  std::string q = PaperQText();
  double r = paper::kR;
  std::string bryson;
  double umax = paper::kUMaxVolts;
  bool discrete = false;
  double ts = paper::kTs;
  std::string gain;
  std::string x0 = Fig3Text();
  std::string mat;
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
  const Rig rig = LoadRigOption(o.params);
  DesignModel model = MakeDesignModel(rig, o.model);
  if (!o.actuator.empty()) {
    model = WithDrive(model, rig.actuator, ParseActuatorModel(o.actuator, "--actuator"));
  }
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
  if (o.discrete) {
    // the rig's drive dynamics, analysed in the sampled loop (the design leaves them out)
    rq.lag_s = rig.actuator.lag_s;
    const double periods = rig.actuator.delay_s / o.ts;
    rq.delay_periods = static_cast<int>(std::llround(periods));
    if (std::abs(periods - rq.delay_periods) > 1e-9 * std::max(1.0, periods)) {
      throw InputError(fmt::format(
          "actuator.delay_s = {} s is not a whole number of --ts {} s periods: the sampled loop "
          "holds a dead time of whole periods",
          rig.actuator.delay_s, o.ts));
    }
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
  if (!o.mat.empty()) {
    // MATLAB's names: the model's A, B, the weights, K and P (model coordinates)
    mat::Writer w(o.mat);
    w.Matrix("A", model.A);
    w.Matrix("B", model.B);
    w.Matrix("Q", report.Q);
    w.Matrix("R", report.R);
    w.Matrix("K", report.K);
    if (report.P) w.Matrix("P", *report.P);
    w.Matrix("K_mechanical", report.K_mechanical);
    w.Matrix("to_mechanical", model.to_mechanical);
    if (report.period_s) w.Matrix("Ts", Eigen::MatrixXd::Constant(1, 1, *report.period_s));
    if (report.drive_dynamics) {
      // the sampled loop with the drive's lag and dead time: x+ = A_drive x + B_drive u, u =
      // -K_drive x
      w.Matrix("A_drive", report.drive_dynamics->A);
      w.Matrix("B_drive", report.drive_dynamics->B);
      w.Matrix("K_drive", report.drive_dynamics->K);
    }
    w.Text("model", report.model);
    w.Close();
  }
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
  c->add_option("--q", opt.q, fmt::format("diagonal of Q (default the paper's {})", PaperQText()));
  c->add_option("--r", opt.r, fmt::format("R (default the paper's {})", paper::kR));
  c->add_option("--bryson", opt.bryson,
                "largest acceptable error of each state (inf: no weight): Q = diag(1/e^2)");
  c->add_option(
      "--umax", opt.umax,
      fmt::format("largest input for Bryson's rule, R = 1/umax^2 (default {})", paper::kUMaxVolts));
  c->add_flag("--discrete", opt.discrete,
              "design on the zero-order-hold plant at --ts (MATLAB dlqr convention)");
  c->add_option(
      "--ts", opt.ts,
      fmt::format("sample period for --discrete, s (default {}, the paper's Ts)", paper::kTs));
  c->add_option("--gain", opt.gain,
                "analyse this K (on [x, th1, th2, xd, th1d, th2d]) instead of designing one");
  c->add_option(
      "--x0", opt.x0,
      fmt::format("initial state for the cost-to-go, mechanical order (default {})", Fig3Text()));
  c->add_option("--params", opt.params, "rig file (TOML); the built-in rig when absent");
  c->add_option("--actuator", opt.actuator,
                "design for the drive: force (newton_per_volt) or speed (the rig's speed loop, "
                "input the speed command in V); default: the input is the force, 1 V = 1 N");
  c->add_option("--mat", opt.mat,
                "also write A, B, Q, R, K and P (and K_mechanical, Ts) to this .mat file");
  c->add_flag("--json", opt.json, "machine-readable JSON on stdout");
  c->callback([c] { RunLqr(opt, *c); });
}

}  // namespace cpdip::cli
