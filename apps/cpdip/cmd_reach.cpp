// cpdip roa | montecarlo | tune: how far the controller reaches (issue 15).
// The runs go through an Executor (cluster.hpp): all cores here, or split
// over MPI ranks, with the same answer; only rank 0 writes.

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <iostream>

#include "cli_util.hpp"
#include "cluster.hpp"
#include "commands.hpp"
#include "cpdip/control/design.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/core/units.hpp"
#include "cpdip/reach/reach.hpp"
#include "plot.hpp"

namespace cpdip::cli {

namespace {

namespace fs = std::filesystem;

// what every one of the three commands takes
struct Common {
  std::string scenario, preset, params, gain, out;
  bool ideal = false, json = false;
  int threads = 0;
  double horizon_s = 10.0, fall_deg = 90.0, settle_deg = 1.0, settle_cart_m = 0.05;
  CLI::Option* horizon_option = nullptr;  // given or not: a swing-up's default is its own
};

void AddCommon(CLI::App* c, Common& o) {
  c->add_option("scenario", o.scenario, "scenario file (TOML); see docs/simulation.md");
  c->add_option("--preset", o.preset, "fig3, fig6 (default), fig7, fig7-literal, fig8, swingup");
  c->add_option("--params", o.params, "rig file (TOML) under the scenario's gain");
  c->add_option("--gain", o.gain, "K on [x, th1, th2, xd, th1d, th2d] (u = -K (x - x_ref))");
  c->add_flag("--ideal", o.ideal,
              "the ideal loop: exact full-state feedback, no saturation, no rail; otherwise the "
              "scenario's signal chain, +-10 V and rail");
  o.horizon_option = c->add_option(
      "--horizon", o.horizon_s,
      "the criterion's T: judged at this time, s (default 10; a swing-up: its plan + 5 s)");
  c->add_option("--fall-angle", o.fall_deg,
                "the criterion: a link beyond this from upright has fallen, deg (default 90)");
  c->add_option("--settle-angle", o.settle_deg,
                "the criterion: both links within this of upright at T, deg (default 1)");
  c->add_option("--settle-cart", o.settle_cart_m,
                "the criterion: the cart within this of its reference at T, m (default 0.05)");
  c->add_option("--threads", o.threads, "threads per process (default 0: all cores)");
  c->add_option("--out", o.out, "write the answer's CSV and JSON into this folder");
  c->add_flag("--json", o.json, "the answer as JSON on stdout (no progress bar)");
}

Criterion MakeCriterion(const Common& o) {
  Criterion c;
  c.horizon_s = o.horizon_s;
  c.fall_angle_rad = o.fall_deg * kRadPerDeg;
  c.settle_angle_rad = o.settle_deg * kRadPerDeg;
  c.settle_cart_m = o.settle_cart_m;
  c.Validate();
  return c;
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

struct Prepared {
  Scenario scenario;
  Criterion criterion;
  SimulationConfig base;  // judged
};

Prepared Prepare(const Common& o) {
  Prepared p;
  p.scenario = ResolveScenario(o.scenario, o.preset, o.gain, "", 0.0, false, o.ideal);
  if (!o.params.empty()) SetRigOption(p.scenario, o.params);
  p.criterion = MakeCriterion(o);
  // a swing-up is judged at its own end: caught and balanced at T + settle
  if (p.scenario.config.controller.tracking && o.horizon_option && o.horizon_option->count() == 0) {
    p.criterion.horizon_s = p.scenario.config.duration_s;
  }
  p.base = JudgedConfig(p.scenario.config, p.criterion);
  ValidateSimulation(p.base);
  if (!o.out.empty() && ClusterRoot()) {
    std::error_code ec;
    fs::create_directories(o.out, ec);
    if (ec) throw InputError(fmt::format("--out {}: cannot create: {}", o.out, ec.message()));
  }
  return p;
}

State ParseState(const std::string& option, const std::string& text) {
  const std::vector<double> v = ParseNumberList(option, text, 6);
  return Eigen::Map<const State>(v.data());
}

nlohmann::json VerdictJson(const Verdict& v) {
  return v.ran ? nlohmann::json(v.caught ? 1 : 0) : nlohmann::json(nullptr);
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  if (!f) throw InputError(fmt::format("{}: cannot write", path.string()));
}

// the end of a command: the answer printed (rank 0), exit 130 after Ctrl-C
void Emit(const Common& o, const nlohmann::json& j, const std::string& text, bool partial) {
  if (!ClusterRoot()) {
    if (partial) throw ExitStatus{kStoppedExit};
    return;
  }
  if (!o.out.empty()) WriteText(fs::path(o.out) / "answer.json", j.dump(2) + "\n");
  const std::string ranks =
      ClusterSize() > 1 ? fmt::format("the runs were split over {} MPI ranks\n", ClusterSize())
                        : "";
  if (o.json) {
    EmitJson(j);
  } else {
    std::cout << text << ranks;
  }
  if (partial) {
    std::cout.flush();
    std::cerr << "cpdip: stopped: the answer above is partial\n";
    throw ExitStatus{kStoppedExit};
  }
}

// ---------------------------------------------------------------------------
// roa

struct RoaOptions {
  Common common;
  std::string ray, plane, range, grid;
  double tolerance = 1e-3, max_scale = 256.0;
  int points = 15;
};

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

std::array<double, 2> ParseRangePair(const std::string& text, std::size_t which) {
  const std::size_t comma = text.find(',');
  if (comma == std::string::npos) {
    throw InputError(fmt::format("--range {}: expected A:B,C:D", text));
  }
  std::string part = which == 0 ? text.substr(0, comma) : text.substr(comma + 1);
  for (char& ch : part) ch = ch == ':' ? ',' : ch;
  const std::vector<double> v = ParseNumberList("--range", part, 2);
  return {v[0], v[1]};
}

PlaneSpec ParsePlane(const RoaOptions& o) {
  PlaneSpec spec;
  const std::size_t comma = o.plane.find(',');
  if (comma == std::string::npos) {
    throw InputError(fmt::format("--plane {}: expected two state names, e.g. th1,th2", o.plane));
  }
  spec.axes = {StateIndex(o.plane.substr(0, comma), "--plane"),
               StateIndex(o.plane.substr(comma + 1), "--plane")};
  if (!o.range.empty()) {
    spec.first = ParseRangePair(o.range, 0);
    spec.second = ParseRangePair(o.range, 1);
  }
  if (!o.grid.empty()) {
    const std::vector<double> g = ParseNumberList("--grid", o.grid, 2);
    for (std::size_t i = 0; i < 2; ++i) {
      if (g[i] != std::floor(g[i]) || g[i] < 1 || g[i] > 2001) {
        throw InputError(
            fmt::format("--grid {}: expected N,M, whole numbers from 1 to 2001", o.grid));
      }
      spec.grid[i] = static_cast<int>(g[i]);
    }
  }
  spec.Validate();
  return spec;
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

void RunRoa(const RoaOptions& o) {
  InstallStopHandler();
  Prepared p = Prepare(o.common);
  Progress progress("roa", o.common.json);
  std::unique_ptr<Executor> exec = MakeExecutor(p.criterion, o.common.threads, &progress);
  nlohmann::json j = {{"criterion", CriterionJson(p.criterion, p.base.ideal)},
                      {"scenario", p.scenario.name}};
  std::string text = fmt::format("criterion: {}\nloop: {}\n", p.criterion.Describe(),
                                 j["criterion"]["loop"].get<std::string>());
  bool partial = false;
  const bool want_plane = !o.plane.empty();
  if (!want_plane && (!o.range.empty() || !o.grid.empty())) {
    throw InputError("--range and --grid go with --plane A,B");
  }
  // the ray: as given; else, with no plane either, along the scenario's start
  std::optional<State> ray;
  if (!o.ray.empty()) {
    ray = ParseState("--ray", o.ray);
  } else if (!want_plane) {
    ray = p.scenario.config.x0 - p.scenario.config.controller.x_ref;
    if (ray->isZero(0.0)) ray = (State() << 0, -0.3, 0.5, 0, 0, 0).finished();  // Fig 3's start
  }
  const PlaneSpec spec = want_plane ? ParsePlane(o) : PlaneSpec{};
  if (ray) {
    RayOptions ro;
    ro.tolerance = o.tolerance;
    ro.points = o.points;
    ro.max_scale = o.max_scale;
    progress.Label("roa ray");
    const RayResult r = RayRadius(p.base, *ray, ro, *exec);
    partial = partial || r.partial;
    j["ray"] = RayJson(r, o.points);
    text += fmt::format(
        "ray [{}]: radius {:.6g}{} (caught at {:.6g} x the direction, not at {:.6g}; tolerance "
        "{:g}; {} runs in {} rounds)\n",
        fmt::join(*ray, ", "), r.radius, r.bounded ? "" : " or more (caught up to --max-scale)",
        r.radius, r.upper, r.tolerance, r.runs, r.rounds);
    if (!o.common.out.empty() && ClusterRoot()) {
      std::string csv = "scale,caught,fell_at_s,x,th1,th2,xd,th1d,th2d\n";
      for (const auto& [a, v] : r.tried) {
        const State x = a * *ray;
        csv +=
            fmt::format("{},{},{},{}\n", a, v.caught ? 1 : 0,
                        v.fell_at_s < 0 ? "" : fmt::format("{}", v.fell_at_s), fmt::join(x, ","));
      }
      WriteText(fs::path(o.common.out) / "roa_ray.csv", csv);
    }
  }
  if (want_plane && !partial) {
    progress.Label("roa plane");
    const PlaneResult pl = PlaneBasin(p.base, spec, *exec);
    partial = partial || pl.partial;
    j["plane"] = PlaneJson(pl);
    text += PlaneText(pl);
    if (!o.common.out.empty() && ClusterRoot()) {
      const std::string a = StateNames()[static_cast<std::size_t>(spec.axes[0])];
      const std::string b = StateNames()[static_cast<std::size_t>(spec.axes[1])];
      std::string csv = fmt::format("i,j,{},{},caught,fell_at_s\n", a, b);
      for (std::size_t i = 0; i < pl.first.size(); ++i) {
        for (std::size_t k = 0; k < pl.second.size(); ++k) {
          const Verdict& v = pl.cell[i][k];
          if (!v.ran) continue;
          csv +=
              fmt::format("{},{},{},{},{},{}\n", i, k, pl.first[i], pl.second[k], v.caught ? 1 : 0,
                          v.fell_at_s < 0 ? "" : fmt::format("{}", v.fell_at_s));
        }
      }
      WriteText(fs::path(o.common.out) / "roa_plane.csv", csv);
      // the figure, without a browser; a missing gnuplot costs the figure only
      try {
        PlotBasin((fs::path(o.common.out) / "roa_plane.csv").string(),
                  (fs::path(o.common.out) / "roa_plane.svg").string(), a, b,
                  fmt::format("cpdip roa: {} ({:.1f}% caught)", p.scenario.name,
                              100.0 * pl.fraction_caught));
      } catch (const ToolError& e) {
        std::cerr << "cpdip: warning: no roa_plane.svg: " << e.what() << '\n';
      }
    }
  }
  progress.Finish();
  j["partial"] = partial;
  Emit(o.common, j, text, partial);
}

// ---------------------------------------------------------------------------
// montecarlo

struct MonteCarloCliOptions {
  Common common;
  long samples = 0;
  std::string uncertainty;
  std::uint64_t seed = 1;
};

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

void RunMonteCarlo(const MonteCarloCliOptions& o) {
  InstallStopHandler();
  if (o.samples < 1) throw InputError("--samples N: expected N >= 1");
  Prepared p = Prepare(o.common);
  MonteCarloOptions mo;
  mo.samples = o.samples;
  mo.uncertainties = ParseUncertainties(o.uncertainty, "--uncertainty");
  mo.seed = o.seed;
  ValidateUncertainties(p.base, mo.uncertainties);
  Progress progress("montecarlo", o.common.json);
  std::unique_ptr<Executor> exec = MakeExecutor(p.criterion, o.common.threads, &progress);
  // the nominal rig first: what a zero uncertainty must give
  const bool nominal = exec->Run({p.base}).front().caught;
  const MonteCarloResult r = MonteCarlo(p.base, mo, *exec);
  progress.Finish();
  nlohmann::json j = MonteCarloJson(r, mo, nominal);
  j["criterion"] = CriterionJson(p.criterion, p.base.ideal);
  j["scenario"] = p.scenario.name;
  j["partial"] = r.partial;
  std::string text = fmt::format(
      "criterion: {}\nloop: {}\nnominal rig: {}\n{} of {} samples caught: success rate {:.4f}, "
      "95% Wilson interval [{:.4f}, {:.4f}]\nsensitivity (largest first; correlation of the "
      "draw with being caught, rates below / above nominal):\n",
      p.criterion.Describe(), j["criterion"]["loop"].get<std::string>(),
      nominal ? "caught" : "not caught", r.caught, r.ran, r.success_rate, r.ci95.lo, r.ci95.hi);
  for (const Sensitivity& s : r.sensitivity) {
    text += fmt::format("  {:<28} +-{:<6g} r = {:+.3f}   {:.3f} / {:.3f}\n", s.key, s.rel,
                        s.correlation, s.rate_below, s.rate_above);
  }
  if (!o.common.out.empty() && ClusterRoot()) {
    std::string csv = "sample";
    for (const Uncertainty& u : mo.uncertainties) csv += "," + u.key;
    csv += ",caught,fell_at_s\n";
    for (std::size_t s = 0; s < r.verdicts.size(); ++s) {
      if (!r.verdicts[s].ran) continue;
      csv += std::to_string(s);
      for (std::size_t k = 0; k < mo.uncertainties.size(); ++k) {
        csv += fmt::format(",{}", 1.0 + mo.uncertainties[k].rel * r.draws[s][k]);
      }
      csv += fmt::format(
          ",{},{}\n", r.verdicts[s].caught ? 1 : 0,
          r.verdicts[s].fell_at_s < 0 ? "" : fmt::format("{}", r.verdicts[s].fell_at_s));
    }
    WriteText(fs::path(o.common.out) / "montecarlo.csv", csv);
  }
  Emit(o.common, j, text, r.partial);
}

// ---------------------------------------------------------------------------
// tune

struct TuneCliOptions {
  Common common;
  std::string objective = "roa";
  int budget = 40;
  std::vector<std::string> rays;
  double tolerance = 1e-2;
  long samples = 100;
  std::string uncertainty;
  std::uint64_t seed = 1;
};

nlohmann::json DesignJson(const TuneDesign& d) {
  nlohmann::json bryson = nlohmann::json::array();
  for (double e : d.bryson)
    bryson.push_back(std::isinf(e) ? nlohmann::json("inf") : nlohmann::json(e));
  return {{"bryson_errors", bryson},          {"umax_v", d.umax_v},
          {"Q_diagonal", VectorJson(d.q)},    {"R", d.r},
          {"K", VectorJson(d.K.transpose())}, {"objective", d.objective}};
}

void RunTune(const TuneCliOptions& o) {
  InstallStopHandler();
  Prepared p = Prepare(o.common);
  TuneObjective obj;
  if (o.objective == "roa") {
    obj.kind = TuneObjective::Kind::kRoa;
    for (const std::string& r : o.rays) obj.rays.push_back(ParseState("--ray", r));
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
    obj.ray.tolerance = o.tolerance;
  } else if (o.objective == "montecarlo") {
    obj.kind = TuneObjective::Kind::kMonteCarlo;
    if (o.uncertainty.empty()) {
      throw InputError("--objective montecarlo: give --uncertainty KEY=REL,...");
    }
    obj.montecarlo.samples = o.samples;
    obj.montecarlo.uncertainties = ParseUncertainties(o.uncertainty, "--uncertainty");
    obj.montecarlo.seed = o.seed;
    ValidateUncertainties(p.base, obj.montecarlo.uncertainties);
  } else {
    throw InputError(fmt::format("--objective {}: expected roa or montecarlo", o.objective));
  }
  std::optional<ActuatorModel> actuator;
  if (p.scenario.design && !p.scenario.design->actuator.empty()) {
    actuator = ParseActuatorModel(p.scenario.design->actuator, "controller.actuator");
  }
  Progress progress("tune", o.common.json);
  std::unique_ptr<Executor> exec = MakeExecutor(p.criterion, o.common.threads, &progress);
  const TuneResult r = Tune(p.base, obj, o.budget, actuator, *exec);
  progress.Finish();
  const double gain = r.paper.objective > 0 ? r.best.objective / r.paper.objective
                                            : (r.best.objective > 0 ? 1e300 : 1.0);
  nlohmann::json rays = nlohmann::json::array();
  for (const State& s : obj.rays) rays.push_back(VectorJson(s));
  nlohmann::json j = {
      {"criterion", CriterionJson(p.criterion, p.base.ideal)},
      {"scenario", p.scenario.name},
      {"objective",
       {{"kind", o.objective},
        {"meaning", o.objective == "roa" ? "the mean radius along the rays (roa --ray)"
                                         : "the Monte Carlo success rate"}}},
      {"budget", o.budget},
      {"evaluations", r.evaluations},
      {"algorithm", r.algorithm},
      {"paper", DesignJson(r.paper)},
      {"best", DesignJson(r.best)},
      {"improvement", gain > 1e12 ? nlohmann::json(nullptr) : nlohmann::json(gain)},
      {"partial", r.partial}};
  if (obj.kind == TuneObjective::Kind::kRoa) {
    j["objective"]["rays"] = rays;
    j["objective"]["tolerance"] = o.tolerance;
  }
  const auto design_text = [](const char* name, const TuneDesign& d) {
    return fmt::format(
        "{}: objective {:.6g}\n  Bryson errors [{}] (x m, th1 rad, th2 rad, xd m/s, th1d, th2d "
        "rad/s), umax {} V\n  Q = diag({:.6g}), R = {:.6g}\n  K = [{:.6g}]\n",
        name, d.objective, fmt::join(d.bryson, ", "), d.umax_v, fmt::join(d.q, ", "), d.r,
        fmt::join(d.K, ", "));
  };
  std::string text = fmt::format(
      "criterion: {}\nloop: {}\nobjective: {} ({} evaluations of {}, {})\n", p.criterion.Describe(),
      j["criterion"]["loop"].get<std::string>(), j["objective"]["meaning"].get<std::string>(),
      r.evaluations, o.budget, r.algorithm);
  text += design_text("the paper's Q, R", r.paper) + design_text("tuned", r.best);
  text += gain > 1e12 ? std::string("improvement: from nothing caught\n")
                      : fmt::format("improvement: {:.3f}x the paper's\n", gain);
  Emit(o.common, j, text, r.partial);
}

}  // namespace

void AddReachCommands(CLI::App& app) {
  static RoaOptions roa;
  CLI::App* r = app.add_subcommand(
      "roa", "The basin of attraction: its radius along a ray, or a grid on a plane");
  AddCommon(r, roa.common);
  r->add_option("--ray", roa.ray,
                "direction x,th1,th2,xd,th1d,th2d from upright (write --ray=0,-0.3,...); the "
                "radius is the largest factor of it that is caught (default: the scenario's "
                "start, or Fig 3's)");
  r->add_option("--plane", roa.plane, "two state names, e.g. th1,th2: a grid through upright");
  r->add_option("--range", roa.range, "with --plane: A:B,C:D (default -0.3:0.3,-0.3:0.3)");
  r->add_option("--grid", roa.grid, "with --plane: N,M values of the axes, ends included (21,21)");
  r->add_option("--tolerance", roa.tolerance, "relative tolerance of the radius (default 1e-3)");
  r->add_option("--points", roa.points, "scales per refinement round (default 15; 1: bisection)");
  r->add_option("--max-scale", roa.max_scale, "the largest scale tried (default 256)");
  r->callback([] { RunRoa(roa); });

  static MonteCarloCliOptions mc;
  CLI::App* m = app.add_subcommand("montecarlo",
                                   "Robustness: the success rate under rig-parameter uncertainty");
  AddCommon(m, mc.common);
  m->add_option("--samples", mc.samples, "the number of rigs drawn")->required();
  m->add_option("--uncertainty", mc.uncertainty,
                "KEY=REL,...: a rig file's dotted key (cart.mass, link1.com, ...; or "
                "noise.variance) and its relative half-width")
      ->required();
  m->add_option("--seed", mc.seed, "the draws' seed (default 1)");
  m->callback([] { RunMonteCarlo(mc); });

  static TuneCliOptions tu;
  CLI::App* t = app.add_subcommand(
      "tune", "Search Bryson's allowed errors for the LQR design that reaches furthest");
  AddCommon(t, tu.common);
  t->add_option("--objective", tu.objective, "roa (default) or montecarlo");
  t->add_option("--budget", tu.budget, "designs to try, the paper's first (default 40)");
  t->add_option("--ray", tu.rays,
                "roa: a direction (repeat for more; default Fig 3's start and +-0.1 rad of each "
                "link)");
  t->add_option("--tolerance", tu.tolerance, "roa: the radius' relative tolerance (default 1e-2)");
  t->add_option("--samples", tu.samples, "montecarlo: rigs per design (default 100)");
  t->add_option("--uncertainty", tu.uncertainty, "montecarlo: KEY=REL,...");
  t->add_option("--seed", tu.seed, "montecarlo: the draws' seed (the same for every design)");
  t->callback([] { RunTune(tu); });
}

}  // namespace cpdip::cli
