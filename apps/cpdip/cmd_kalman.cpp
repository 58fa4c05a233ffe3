// cpdip kalman: the steady-state Kalman filter of the sampled rig and the
// LQG loop it makes with a gain (issue 29, docs/estimation.md).

#include <iostream>

#include "cli_util.hpp"
#include "commands.hpp"
#include "cpdip/docs/kalman.hpp"

namespace cpdip::cli {

namespace {

struct KalmanOptions {
  std::string params, process_noise, measurement_noise, gain;
  double ts = 1e-3;
  bool json = false;
};

void RunKalman(const KalmanOptions& o) {
  docs::KalmanRequest rq;
  rq.rig = LoadRigOption(o.params);
  rq.period_s = o.ts;
  if (!o.process_noise.empty()) {
    const std::vector<double> w = ParseNumberList("--process-noise", o.process_noise, 6);
    rq.process_noise = Eigen::Matrix<double, 6, 1>(w.data());
  }
  if (!o.measurement_noise.empty()) {
    const std::vector<double> v = ParseNumberList("--measurement-noise", o.measurement_noise, 3);
    rq.measurement_noise = Eigen::Vector3d(v.data());
  }
  if (!o.gain.empty()) {
    const std::vector<double> k = ParseNumberList("--gain", o.gain, 6);
    rq.gain = Gain(k.data());
  }
  const docs::KalmanOutcome out = docs::DesignKalmanFor(rq);
  if (o.json) {
    EmitJson(docs::KalmanJson(out));
  } else {
    std::cout << docs::KalmanText(out);
  }
}

}  // namespace

void AddKalmanCommand(CLI::App& app) {
  static KalmanOptions o;
  CLI::App* c = app.add_subcommand(
      "kalman",
      "the steady-state Kalman filter of the rig's upright linearisation sampled at Ts (C: the "
      "three positions), and the LQG loop u_k = -K x_k|k: its poles and margins beside the "
      "state feedback's (docs/estimation.md)");
  c->add_option("--params", o.params, "rig file (TOML); the built-in rig when absent");
  c->add_option("--ts", o.ts, "the sample period, s (default 0.001)");
  c->add_option("--process-noise", o.process_noise,
                "diag W, w1,..,w6 in SI units squared (default: 1 m/s^2 and 10 rad/s^2 of "
                "unmodelled acceleration held over a period)");
  c->add_option("--measurement-noise", o.measurement_noise,
                "diag V, v1,v2,v3 in m^2, rad^2 (default: Fig 7's noise plus each encoder's "
                "quantisation, count^2 / 12)");
  c->add_option("--gain", o.gain, "the LQG loop's K, k1,..,k6 (default the paper's eq 31)");
  c->add_flag("--json", o.json, "machine-readable JSON on stdout");
  c->callback([] { RunKalman(o); });
}

}  // namespace cpdip::cli
