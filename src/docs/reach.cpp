#include "cpdip/docs/reach.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>

#include "cpdip/control/design.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/core/units.hpp"
#include "cpdip/docs/format.hpp"

namespace cpdip::docs {

ReachSetup PrepareReach(Scenario scenario, Criterion criterion, bool horizon_given) {
  criterion.Validate();
  ReachSetup p;
  p.scenario = std::move(scenario);
  p.criterion = criterion;
  // a swing-up is judged at its own end: caught and balanced at T + settle
  if (p.scenario.config.controller.tracking && !horizon_given) {
    p.criterion.horizon_s = p.scenario.config.duration_s;
  }
  p.base = JudgedConfig(p.scenario.config, p.criterion);
  ValidateSimulation(p.base);
  return p;
}

nlohmann::json CriterionJson(const Criterion& c, bool ideal) {
  return {{"text", c.Describe()},
          {"horizon_s", c.horizon_s},
          {"fall_angle_deg", c.fall_angle_rad / kRadPerDeg},
          {"settle_angle_deg", c.settle_angle_rad / kRadPerDeg},
          {"settle_cart_m", c.settle_cart_m},
          {"loop", ideal ? "ideal: exact full-state feedback, no saturation, no rail"
                         : "full: the scenario's sensors, filters, +-10 V, drive and rail"}};
}

nlohmann::json VerdictJson(const Verdict& v) {
  return v.ran ? nlohmann::json(v.caught ? 1 : 0) : nlohmann::json(nullptr);
}

nlohmann::json RayJson(const RayResult& r, int points) {
  nlohmann::json tried = nlohmann::json::array();
  for (const auto& [a, v] : r.tried) {
    tried.push_back(nlohmann::json{
        {"scale", a},
        {"caught", v.caught},
        {"fell_at_s", v.fell_at_s < 0 ? nlohmann::json(nullptr) : nlohmann::json(v.fell_at_s)}});
  }
  return {{"direction", VectorJson(r.direction)},
          {"radius", r.radius},
          {"upper", r.upper},
          {"bounded", r.bounded},
          {"tolerance", r.tolerance},
          {"points_per_round", points},
          {"rounds", r.rounds},
          {"runs", r.runs},
          {"x0_at_radius", VectorJson(r.radius * r.direction)},
          {"tried", tried}};
}

nlohmann::json PlaneJson(const PlaneResult& p) {
  const std::string a = StateNames()[static_cast<std::size_t>(p.spec.axes[0])];
  const std::string b = StateNames()[static_cast<std::size_t>(p.spec.axes[1])];
  nlohmann::json caught = nlohmann::json::array(), fell = nlohmann::json::array();
  for (const auto& row : p.cell) {
    nlohmann::json c = nlohmann::json::array(), f = nlohmann::json::array();
    for (const Verdict& v : row) {
      c.push_back(VerdictJson(v));
      f.push_back(v.fell_at_s < 0 ? nlohmann::json(nullptr) : nlohmann::json(v.fell_at_s));
    }
    caught.push_back(std::move(c));
    fell.push_back(std::move(f));
  }
  nlohmann::json boundary = nlohmann::json::array();
  for (const auto& q : p.boundary) boundary.push_back({q[0], q[1]});
  nlohmann::json j = {
      {"axes", {a, b}},      {"grid", {p.spec.grid[0], p.spec.grid[1]}}, {"caught", caught},
      {"fell_at_s", fell},   {"fraction_caught", p.fraction_caught},     {"runs", p.ran},
      {"boundary", boundary}};
  j[a] = p.first;
  j[b] = p.second;
  return j;
}

std::string PlaneText(const PlaneResult& p) {
  const std::string a = StateNames()[static_cast<std::size_t>(p.spec.axes[0])];
  const std::string b = StateNames()[static_cast<std::size_t>(p.spec.axes[1])];
  std::string t = fmt::format("plane {} x {}: {} of {} runs caught ({:.1f}%), {} boundary cells\n",
                              a, b, p.caught, p.ran, 100.0 * p.fraction_caught, p.boundary.size());
  if (p.first.size() > 101 || p.second.size() > 60) return t;
  t += fmt::format(
      "  ('#' caught, '.' not, ' ' not run; {} across from {:g} to {:g}, {} up from "
      "{:g} to {:g})\n",
      a, p.first.front(), p.first.back(), b, p.second.front(), p.second.back());
  for (std::size_t j = p.second.size(); j-- > 0;) {
    t += fmt::format("  {:+8.4f} |", p.second[j]);
    for (std::size_t i = 0; i < p.first.size(); ++i) {
      const Verdict& v = p.cell[i][j];
      t += !v.ran ? ' ' : (v.caught ? '#' : '.');
    }
    t += "|\n";
  }
  return t;
}

nlohmann::json MonteCarloJson(const MonteCarloResult& r, const MonteCarloOptions& mo,
                              bool nominal_caught) {
  nlohmann::json sens = nlohmann::json::array();
  for (const Sensitivity& s : r.sensitivity) {
    sens.push_back({{"key", s.key},
                    {"rel", s.rel},
                    {"correlation", s.correlation},
                    {"rate_below_nominal", s.rate_below},
                    {"rate_above_nominal", s.rate_above}});
  }
  nlohmann::json unc = nlohmann::json::array();
  for (const Uncertainty& u : mo.uncertainties) unc.push_back({{"key", u.key}, {"rel", u.rel}});
  return {{"samples", r.samples},
          {"ran", r.ran},
          {"caught", r.caught},
          {"success_rate", r.success_rate},
          {"ci95", {r.ci95.lo, r.ci95.hi}},
          {"sensitivity", sens},
          {"uncertainty", unc},
          {"seed", mo.seed},
          {"nominal_caught", nominal_caught}};
}

nlohmann::json TuneDesignJson(const TuneDesign& d) {
  nlohmann::json bryson = nlohmann::json::array();
  for (double e : d.bryson)
    bryson.push_back(std::isinf(e) ? nlohmann::json("inf") : nlohmann::json(e));
  return {{"bryson_errors", bryson},          {"umax_v", d.umax_v},
          {"Q_diagonal", VectorJson(d.q)},    {"R", d.r},
          {"K", VectorJson(d.K.transpose())}, {"objective", d.objective}};
}

RoaAnswer Roa(const ReachSetup& p, const RoaRequest& rq, Executor& exec,
              const std::function<void(const std::string&)>& label) {
  RoaAnswer a;
  nlohmann::json& j = a.doc;
  j = {{"criterion", CriterionJson(p.criterion, p.base.ideal)}, {"scenario", p.scenario.name}};
  a.text = fmt::format("criterion: {}\nloop: {}\n", p.criterion.Describe(),
                       j["criterion"]["loop"].get<std::string>());
  // the ray: as given; else, with no plane either, along the scenario's start
  std::optional<State> ray = rq.ray;
  if (!ray && !rq.plane) {
    ray = p.scenario.config.x0 - p.scenario.config.controller.x_ref;
    if (ray->isZero(0.0)) ray = (State() << 0, -0.3, 0.5, 0, 0, 0).finished();  // Fig 3's start
  }
  if (rq.plane) rq.plane->Validate();
  if (ray) {
    if (label) label("roa ray");
    const RayResult r = RayRadius(p.base, *ray, rq.ray_options, exec);
    a.partial = a.partial || r.partial;
    j["ray"] = RayJson(r, rq.ray_options.points);
    a.text += fmt::format(
        "ray [{}]: radius {:.6g}{} (caught at {:.6g} x the direction, not at {:.6g}; tolerance "
        "{:g}; {} runs in {} rounds)\n",
        fmt::join(*ray, ", "), r.radius, r.bounded ? "" : " or more (caught up to --max-scale)",
        r.radius, r.upper, r.tolerance, r.runs, r.rounds);
    a.ray = r;
  }
  if (rq.plane && !a.partial) {
    if (label) label("roa plane");
    const PlaneResult pl = PlaneBasin(p.base, *rq.plane, exec);
    a.partial = a.partial || pl.partial;
    j["plane"] = PlaneJson(pl);
    a.text += PlaneText(pl);
    a.plane = pl;
  }
  j["partial"] = a.partial;
  return a;
}

MonteCarloAnswer RunMonteCarlo(const ReachSetup& p, const MonteCarloOptions& mo, Executor& exec) {
  if (mo.samples < 1) {
    throw InputError(fmt::format("{} {}: expected 1 or more", mo.samples_name, mo.samples));
  }
  ValidateUncertainties(p.base, mo.uncertainties, mo.uncertainty_name);
  MonteCarloAnswer a;
  // the nominal rig first: what a zero uncertainty must give
  a.nominal_caught = exec.Run({p.base}).front().caught;
  a.result = MonteCarlo(p.base, mo, exec);
  const MonteCarloResult& r = a.result;
  nlohmann::json& j = a.doc;
  j = MonteCarloJson(r, mo, a.nominal_caught);
  j["criterion"] = CriterionJson(p.criterion, p.base.ideal);
  j["scenario"] = p.scenario.name;
  j["partial"] = r.partial;
  a.text = fmt::format(
      "criterion: {}\nloop: {}\nnominal rig: {}\n{} of {} samples caught: success rate {:.4f}, "
      "95% Wilson interval [{:.4f}, {:.4f}]\nsensitivity (largest first; correlation of the "
      "draw with being caught, rates below / above nominal):\n",
      p.criterion.Describe(), j["criterion"]["loop"].get<std::string>(),
      a.nominal_caught ? "caught" : "not caught", r.caught, r.ran, r.success_rate, r.ci95.lo,
      r.ci95.hi);
  for (const Sensitivity& s : r.sensitivity) {
    a.text += fmt::format("  {:<28} +-{:<6g} r = {:+.3f}   {:.3f} / {:.3f}\n", s.key, s.rel,
                          s.correlation, s.rate_below, s.rate_above);
  }
  return a;
}

TuneAnswer RunTune(const ReachSetup& p, const TuneRequest& rq, Executor& exec) {
  TuneObjective obj;
  if (rq.objective == "roa") {
    obj.kind = TuneObjective::Kind::kRoa;
    obj.rays = rq.rays;
    if (obj.rays.empty()) {
      // Fig 3's start, and each link alone tipped 0.1 rad both ways
      obj.rays.push_back((State() << 0, -0.3, 0.5, 0, 0, 0).finished());
      for (int i : {1, 2}) {
        for (double s : {0.1, -0.1}) {
          State d = State::Zero();
          d[i] = s;
          obj.rays.push_back(d);
        }
      }
    }
    obj.ray.tolerance = rq.tolerance;
  } else if (rq.objective == "montecarlo") {
    obj.kind = TuneObjective::Kind::kMonteCarlo;
    if (rq.uncertainties.empty()) {
      throw InputError(fmt::format("{} montecarlo: give {} (the rig keys' relative half-widths)",
                                   rq.objective_name, rq.uncertainty_name));
    }
    obj.montecarlo.samples = rq.samples;
    obj.montecarlo.uncertainties = rq.uncertainties;
    obj.montecarlo.seed = rq.seed;
    obj.montecarlo.samples_name = rq.samples_name;
    obj.montecarlo.uncertainty_name = rq.uncertainty_name;
    ValidateUncertainties(p.base, obj.montecarlo.uncertainties, rq.uncertainty_name);
  } else {
    throw InputError(
        fmt::format("{} {}: expected roa or montecarlo", rq.objective_name, rq.objective));
  }
  std::optional<ActuatorModel> actuator;
  if (p.scenario.design && !p.scenario.design->actuator.empty()) {
    actuator = ParseActuatorModel(p.scenario.design->actuator, "controller.actuator");
  }
  TuneAnswer a;
  a.result = Tune(p.base, obj, rq.budget, actuator, exec, rq.budget_name);
  const TuneResult& r = a.result;
  const double gain = r.paper.objective > 0 ? r.best.objective / r.paper.objective
                                            : (r.best.objective > 0 ? 1e300 : 1.0);
  nlohmann::json rays = nlohmann::json::array();
  for (const State& s : obj.rays) rays.push_back(VectorJson(s));
  nlohmann::json& j = a.doc;
  j = {{"criterion", CriterionJson(p.criterion, p.base.ideal)},
       {"scenario", p.scenario.name},
       {"objective",
        {{"kind", rq.objective},
         {"meaning", rq.objective == "roa" ? "the mean radius along the rays (roa --ray)"
                                           : "the Monte Carlo success rate"}}},
       {"budget", rq.budget},
       {"evaluations", r.evaluations},
       {"algorithm", r.algorithm},
       {"paper", TuneDesignJson(r.paper)},
       {"best", TuneDesignJson(r.best)},
       {"improvement", gain > 1e12 ? nlohmann::json(nullptr) : nlohmann::json(gain)},
       {"partial", r.partial}};
  if (obj.kind == TuneObjective::Kind::kRoa) {
    j["objective"]["rays"] = rays;
    j["objective"]["tolerance"] = rq.tolerance;
  }
  const auto design_text = [](const char* name, const TuneDesign& d) {
    return fmt::format(
        "{}: objective {:.6g}\n  Bryson errors [{}] (x m, th1 rad, th2 rad, xd m/s, th1d, th2d "
        "rad/s), umax {} V\n  Q = diag({:.6g}), R = {:.6g}\n  K = [{:.6g}]\n",
        name, d.objective, fmt::join(d.bryson, ", "), d.umax_v, fmt::join(d.q, ", "), d.r,
        fmt::join(d.K, ", "));
  };
  a.text = fmt::format("criterion: {}\nloop: {}\nobjective: {} ({} evaluations of {}, {})\n",
                       p.criterion.Describe(), j["criterion"]["loop"].get<std::string>(),
                       j["objective"]["meaning"].get<std::string>(), r.evaluations, rq.budget,
                       r.algorithm);
  a.text += design_text("the paper's Q, R", r.paper) + design_text("tuned", r.best);
  a.text += gain > 1e12 ? std::string("improvement: from nothing caught\n")
                        : fmt::format("improvement: {:.3f}x the paper's\n", gain);
  return a;
}

nlohmann::json RobustnessJson(const std::string& scenario, const RobustnessResult& r, int points) {
  nlohmann::json list = nlohmann::json::array();
  for (const RobustnessScore& s : r.criteria) {
    nlohmann::json caught = nlohmann::json::array(), fell = nlohmann::json::array();
    for (const Verdict& v : s.verdicts) {
      caught.push_back(VerdictJson(v));
      fell.push_back(v.fell_at_s < 0 ? nlohmann::json(nullptr) : nlohmann::json(v.fell_at_s));
    }
    list.push_back({{"name", s.name},
                    {"unit", s.unit},
                    {"meaning", s.meaning},
                    {"nominal", s.nominal},
                    {"values", s.values},
                    {"caught", caught},
                    {"fell_at_s", fell},
                    {"ran", s.ran},
                    {"score", s.score}});
  }
  return {{"scenario", scenario},
          {"points", points},
          {"criteria", list},
          {"overall", r.overall},
          {"partial", r.partial}};
}

RobustnessAnswer RunRobustness(const ReachSetup& p, const RobustnessRequest& rq, Executor& exec) {
  RobustnessAnswer a;
  a.result = Robustness(p.base, SelectCriteria(p.base, rq.criteria, rq.criteria_name), rq.points,
                        exec, rq.points_name);
  const RobustnessResult& r = a.result;
  a.doc = RobustnessJson(p.scenario.name, r, rq.points);
  a.doc["criterion"] = CriterionJson(p.criterion, p.base.ideal);
  a.text = fmt::format(
      "criterion: {}\nloop: {}\neach criterion at {} values from its range, the others "
      "nominal ('#' caught, '.' not, ' ' not run); the controller is the nominal rig's\n",
      p.criterion.Describe(), a.doc["criterion"]["loop"].get<std::string>(), rq.points);
  for (const RobustnessScore& s : r.criteria) {
    std::string strip;
    for (const Verdict& v : s.verdicts) strip += !v.ran ? ' ' : (v.caught ? '#' : '.');
    a.text += fmt::format("  {:<22} {:>9.4g} .. {:<9.4g} {:<9} score {:.3f}  {}\n", s.name,
                          s.values.front(), s.values.back(), s.unit, s.score, strip);
  }
  a.text += fmt::format("overall (the mean of the scores): {:.3f}\n", r.overall);
  return a;
}

}  // namespace cpdip::docs
