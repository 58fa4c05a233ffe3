#include "cpdip/io/scenario_file.hpp"

#include <fmt/format.h>

#include <toml++/toml.h>
#include <Eigen/LU>
#include <cmath>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>

#include "cpdip/control/lqr.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/io/rig_file.hpp"
#include "cpdip/model/circuit.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/numerics/linear_response.hpp"
#include "toml_input.hpp"

namespace cpdip {
namespace {

class Reader {
 public:
  Reader(const toml::table& root, std::string_view source) : root_(root), source_(source) {}

  std::string Where(const toml::node& n) const {
    return n.source().begin.line ? fmt::format("{}:{}", source_, n.source().begin.line)
                                 : std::string(source_);
  }
  [[noreturn]] void Fail(const toml::node& n, const std::string& key,
                         const std::string& what) const {
    std::ostringstream v;
    n.visit([&v](const auto& x) { v << x; });
    throw InputError(fmt::format("{}: {} = {}: expected {}", Where(n), key, v.str(), what));
  }
  // refuses keys of `table` not in `known`
  void Known(const toml::table& table, const std::string& prefix,
             const std::set<std::string>& known) const {
    for (auto&& [k, v] : table) {
      if (!known.count(std::string(k.str()))) {
        std::string list;
        for (const std::string& s : known) list += (list.empty() ? "" : ", ") + s;
        throw InputError(
            fmt::format("{}: unknown key \"{}{}\" (known: {})", Where(v), prefix, k.str(), list));
      }
    }
  }
  bool Number(const toml::table& t, const std::string& key, const std::string& full, double& out,
              double min, double max, bool min_open = false) const {
    const toml::node* n = t.get(key);
    if (!n) return false;
    double v;
    if (const auto* f = n->as_floating_point()) {
      v = f->get();
    } else if (const auto* i = n->as_integer()) {
      v = static_cast<double>(i->get());
    } else {
      Fail(*n, full, "a number");
    }
    const bool below = min_open ? !(v > min) : !(v >= min);
    if (!std::isfinite(v) || below || v > max) {
      Fail(*n, full,
           fmt::format("a finite number {} {} and <= {}", min_open ? ">" : ">=", min, max));
    }
    out = v;
    return true;
  }
  bool Bool(const toml::table& t, const std::string& key, bool& out) const {
    const toml::node* n = t.get(key);
    if (!n) return false;
    if (!n->as_boolean()) Fail(*n, key, "true or false");
    out = n->as_boolean()->get();
    return true;
  }
  bool Text(const toml::table& t, const std::string& key, const std::string& full, std::string& out,
            const std::set<std::string>& choices = {}) const {
    const toml::node* n = t.get(key);
    if (!n) return false;
    if (!n->as_string()) Fail(*n, full, "a string");
    out = n->as_string()->get();
    if (!choices.empty() && !choices.count(out)) {
      std::string list;
      for (const std::string& s : choices)
        list += (list.empty() ? "" : ", ") + fmt::format("\"{}\"", s);
      Fail(*n, full, "one of " + list);
    }
    return true;
  }
  bool Vector(const toml::table& t, const std::string& key, const std::string& full,
              Eigen::VectorXd& out, int size, bool nonneg = false) const {
    const toml::node* n = t.get(key);
    if (!n) return false;
    const auto* a = n->as_array();
    if (!a || static_cast<int>(a->size()) != size)
      Fail(*n, full, fmt::format("an array of {} numbers", size));
    out.resize(size);
    for (int i = 0; i < size; ++i) {
      const toml::node& e = *a->get(static_cast<std::size_t>(i));
      double v;
      if (const auto* f = e.as_floating_point()) {
        v = f->get();
      } else if (const auto* k = e.as_integer()) {
        v = static_cast<double>(k->get());
      } else {
        Fail(*n, full, fmt::format("an array of {} numbers (item {} is not one)", size, i + 1));
      }
      if (!std::isfinite(v) || (nonneg && v < 0)) {
        Fail(*n, full,
             fmt::format("{} numbers, finite{} (item {})", size, nonneg ? " and >= 0" : "", i + 1));
      }
      out[i] = v;
    }
    return true;
  }
  const toml::table* Table(const std::string& key) const {
    const toml::node* n = root_.get(key);
    if (!n) return nullptr;
    if (!n->is_table()) Fail(*n, key, fmt::format("a table [{}]", key));
    return n->as_table();
  }

  const toml::table& root_;
  std::string_view source_;
};

}  // namespace

Scenario PresetScenario(const std::string& name) {
  Scenario s;
  s.config = Preset(name);
  s.name = name;
  s.assumptions = PresetAssumptions(name);
  return s;
}

Scenario ParseScenario(std::string_view text, std::string_view source,
                       const std::filesystem::path& base_dir) {
  const toml::table root = io_detail::ParseToml(text, source);
  const Reader r(root, source);
  r.Known(root, "",
          {"name", "preset", "rig", "duration", "seed", "period", "substeps", "plant", "ideal",
           "initial_state", "reference", "controller", "noise", "disturbance", "limits"});
  Scenario s;
  std::string preset;
  if (r.Text(root, "preset", "preset", preset)) {
    try {
      s = PresetScenario(preset);
    } catch (const InputError& e) {
      throw InputError(fmt::format("{}: {}", r.Where(*root.get("preset")), e.what()));
    }
  } else {
    s.config = Preset("fig6");
    s.name = "scenario";
    s.assumptions = PresetAssumptions("fig6");
  }
  s.name = std::string(source);
  r.Text(root, "name", "name", s.name);
  SimulationConfig& c = s.config;
  std::string rig_path;
  if (r.Text(root, "rig", "rig", rig_path)) {
    const std::filesystem::path p = std::filesystem::path(rig_path).is_absolute()
                                        ? std::filesystem::path(rig_path)
                                        : base_dir / rig_path;
    c.rig = LoadRigFile(p);
    s.assumptions.push_back("rig: " + p.string());
  }
  r.Number(root, "duration", "duration", c.duration_s, 0.0, 1e6, true);
  double seed = static_cast<double>(c.seed);
  if (r.Number(root, "seed", "seed", seed, 0.0, 9.007199254740992e15)) {
    if (seed != std::floor(seed)) r.Fail(*root.get("seed"), "seed", "a whole number >= 0");
    c.seed = static_cast<std::uint64_t>(seed);
  }
  r.Number(root, "period", "period", c.period_s, 0.0, 1.0, true);
  double sub = c.substeps;
  if (r.Number(root, "substeps", "substeps", sub, 1.0, 10000.0)) {
    if (sub != std::floor(sub))
      r.Fail(*root.get("substeps"), "substeps", "a whole number from 1 to 10000");
    c.substeps = static_cast<int>(sub);
  }
  std::string plant;
  if (r.Text(root, "plant", "plant", plant, {"el", "bm"})) {
    c.plant = plant == "bm" ? PlantForm::kBraytonMoser : PlantForm::kEulerLagrange;
  }
  std::string integrator;
  if (r.Text(root, "integrator", "integrator", integrator, {"rk4", "dopri"})) {
    c.integrator = integrator == "dopri" ? Integrator::kDormandPrince : Integrator::kRk4;
  }
  r.Bool(root, "ideal", c.ideal);
  Eigen::VectorXd v;
  if (r.Vector(root, "initial_state", "initial_state", v, 6)) c.x0 = v;
  if (r.Vector(root, "reference", "reference", v, 6)) c.x_ref = v;

  if (const toml::table* t = r.Table("controller")) {
    r.Known(*t, "controller.", {"gain", "model", "q", "r", "bryson", "umax", "discrete"});
    if (r.Vector(*t, "gain", "controller.gain", v, 6)) {
      if (t->get("q") || t->get("r") || t->get("model") || t->get("discrete") || t->get("bryson") ||
          t->get("umax")) {
        r.Fail(*t->get("gain"), "controller.gain",
               "either a gain or an LQR design (model, q, r, discrete), not both");
      }
      c.K = v.transpose();
      s.assumptions.push_back("gain from the scenario file");
    } else {
      std::string model = "el";
      r.Text(*t, "model", "controller.model", model, {"el", "paper-circuit", "exact-circuit"});
      Eigen::VectorXd q(6);
      q << 10, 100, 2500, 0, 0.1, 0.1;
      double rr = 0.01;
      if (const toml::node* bn = t->get("bryson")) {
        // Bryson's rule: the largest acceptable errors (inf: no weight) and umax
        if (t->get("q") || t->get("r")) {
          r.Fail(*bn, "controller.bryson", "Bryson's errors or q and r, not both");
        }
        const auto* a = bn->as_array();
        if (!a || a->size() != 6)
          r.Fail(*bn, "controller.bryson", "an array of 6 numbers (inf allowed)");
        std::vector<double> errors;
        for (const toml::node& e : *a) {
          const auto* f = e.as_floating_point();
          const auto* i = e.as_integer();
          if (!f && !i) r.Fail(*bn, "controller.bryson", "an array of 6 numbers (inf allowed)");
          errors.push_back(f ? f->get() : static_cast<double>(i->get()));
        }
        double umax = 10.0;
        r.Number(*t, "umax", "controller.umax", umax, 0.0, 1e6, true);
        try {
          const BrysonWeights w = Bryson(errors, umax);
          q = w.Q.diagonal();
          rr = w.R(0, 0);
        } catch (const InputError& e) {
          throw InputError(fmt::format("{}: controller.bryson: {}", r.Where(*bn), e.what()));
        }
      } else if (t->get("umax")) {
        r.Fail(*t->get("umax"), "controller.umax", "it only with controller.bryson");
      } else {
        r.Vector(*t, "q", "controller.q", q, 6, true);
        r.Number(*t, "r", "controller.r", rr, 0.0, 1e12, true);
      }
      bool discrete = false;
      r.Bool(*t, "discrete", discrete);
      Eigen::MatrixXd a, b, to_mech = Eigen::MatrixXd::Identity(6, 6);
      if (model == "el") {
        const Linearization lin = EulerLagrangeModel(c.rig).Linearize(Equilibrium::kUpright);
        a = lin.A;
        b = lin.B;
      } else {
        const Circuit circ = model == "paper-circuit"
                                 ? PaperCircuit(c.rig)
                                 : ExactCircuit(EulerLagrangeModel(c.rig), Equilibrium::kUpright);
        a = circ.A;
        b = circ.B;
        to_mech = circ.to_mechanical;
      }
      const Eigen::MatrixXd qm = q.asDiagonal(), rm = Eigen::MatrixXd::Constant(1, 1, rr);
      try {
        const LqrResult lq = discrete ? SampledLqr(a, b, qm, rm, c.period_s) : Lqr(a, b, qm, rm);
        c.K = (lq.K * to_mech.inverse()).row(0);
      } catch (const InputError& e) {
        throw InputError(fmt::format("{}: [controller]: {}", r.Where(*t), e.what()));
      }
      s.assumptions.push_back(
          fmt::format("gain: LQR on the {} model{}", model, discrete ? ", discrete" : ""));
    }
  }
  if (const toml::table* t = r.Table("noise")) {
    r.Known(*t, "noise.", {"variance"});
    if (r.Vector(*t, "variance", "noise.variance", v, 3, true)) c.noise_variance = v;
  }
  if (const toml::table* t = r.Table("disturbance")) {
    r.Known(*t, "disturbance.",
            {"impulse_amplitude", "impulse_period", "impulse_width", "impulse_start", "pulse_force",
             "pulse_start", "pulse_duration"});
    Disturbances& d = c.disturbances;
    r.Number(*t, "impulse_amplitude", "disturbance.impulse_amplitude", d.impulse_amplitude_v, -1e4,
             1e4);
    r.Number(*t, "impulse_period", "disturbance.impulse_period", d.impulse_period_s, 0.0, 1e6,
             true);
    r.Number(*t, "impulse_width", "disturbance.impulse_width", d.impulse_width_s, 0.0, 1e6);
    r.Number(*t, "impulse_start", "disturbance.impulse_start", d.impulse_start_s, 0.0, 1e6);
    r.Number(*t, "pulse_force", "disturbance.pulse_force", d.pulse_force_n, -1e6, 1e6);
    r.Number(*t, "pulse_start", "disturbance.pulse_start", d.pulse_start_s, 0.0, 1e6);
    r.Number(*t, "pulse_duration", "disturbance.pulse_duration", d.pulse_duration_s, 0.0, 1e6);
  }
  if (const toml::table* t = r.Table("limits")) {
    r.Known(*t, "limits.", {"angle_deg", "rail"});
    double deg = c.angle_limit_rad * 180.0 / std::numbers::pi;
    if (r.Number(*t, "angle_deg", "limits.angle_deg", deg, 0.0, 180.0, true)) {
      c.angle_limit_rad = deg * std::numbers::pi / 180.0;
    }
    r.Number(*t, "rail", "limits.rail", c.rail_limit_m, 0.0, 1e3, true);
  }
  if (c.period_s > c.duration_s) {
    throw InputError(fmt::format("{}: period {} s is longer than the duration {} s", source,
                                 c.period_s, c.duration_s));
  }
  return s;
}

Scenario LoadScenarioFile(const std::filesystem::path& path) {
  return ParseScenario(io_detail::ReadText(path, "scenario"), path.string(), path.parent_path());
}

}  // namespace cpdip
