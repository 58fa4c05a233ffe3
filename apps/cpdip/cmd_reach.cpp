// cpdip roa | montecarlo | tune | robustness: how far the controller reaches.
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
#include "cpdip/docs/reach.hpp"
#include "cpdip/reach/reach.hpp"
#include "cpdip/reach/robustness.hpp"
#include "plot.hpp"

namespace cpdip::cli {

namespace {

namespace fs = std::filesystem;

// what every one of the three commands takes
struct Common {
  std::string scenario, preset, params, gain, out, estimator;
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
  AddEstimatorOption(c, o.estimator);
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
  return c;
}

using docs::ReachSetup;

ReachSetup Prepare(const Common& o) {
  Scenario scenario =
      ResolveScenario(o.scenario, o.preset, o.gain, "", 0.0, false, o.ideal, o.estimator, o.params);
  ReachSetup p = docs::PrepareReach(std::move(scenario), MakeCriterion(o),
                                    o.horizon_option && o.horizon_option->count() > 0);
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

void RunRoa(const RoaOptions& o) {
  InstallStopHandler();
  const ReachSetup p = Prepare(o.common);
  Progress progress("roa", o.common.json);
  std::unique_ptr<Executor> exec = MakeExecutor(p.criterion, o.common.threads, &progress);
  const bool want_plane = !o.plane.empty();
  if (!want_plane && (!o.range.empty() || !o.grid.empty())) {
    throw InputError("--range and --grid go with --plane A,B");
  }
  docs::RoaRequest rq;
  if (!o.ray.empty()) rq.ray = ParseState("--ray", o.ray);
  if (want_plane) rq.plane = ParsePlane(o);
  rq.ray_options.tolerance = o.tolerance;
  rq.ray_options.points = o.points;
  rq.ray_options.max_scale = o.max_scale;
  const docs::RoaAnswer a =
      docs::Roa(p, rq, *exec, [&progress](const std::string& l) { progress.Label(l); });
  if (!o.common.out.empty() && ClusterRoot() && a.ray) {
    const RayResult& r = *a.ray;
    std::string csv = "scale,caught,fell_at_s,x,th1,th2,xd,th1d,th2d\n";
    for (const auto& [scale, v] : r.tried) {
      const State x = scale * r.direction;
      csv += fmt::format("{},{},{},{}\n", scale, v.caught ? 1 : 0,
                         v.fell_at_s < 0 ? "" : fmt::format("{}", v.fell_at_s), fmt::join(x, ","));
    }
    WriteText(fs::path(o.common.out) / "roa_ray.csv", csv);
  }
  if (!o.common.out.empty() && ClusterRoot() && a.plane) {
    const PlaneResult& pl = *a.plane;
    const std::string x = StateNames()[static_cast<std::size_t>(pl.spec.axes[0])];
    const std::string y = StateNames()[static_cast<std::size_t>(pl.spec.axes[1])];
    std::string csv = fmt::format("i,j,{},{},caught,fell_at_s\n", x, y);
    for (std::size_t i = 0; i < pl.first.size(); ++i) {
      for (std::size_t k = 0; k < pl.second.size(); ++k) {
        const Verdict& v = pl.cell[i][k];
        if (!v.ran) continue;
        csv += fmt::format("{},{},{},{},{},{}\n", i, k, pl.first[i], pl.second[k], v.caught ? 1 : 0,
                           v.fell_at_s < 0 ? "" : fmt::format("{}", v.fell_at_s));
      }
    }
    WriteText(fs::path(o.common.out) / "roa_plane.csv", csv);
    // the figure, without a browser; a missing gnuplot costs the figure only
    try {
      PlotBasin((fs::path(o.common.out) / "roa_plane.csv").string(),
                (fs::path(o.common.out) / "roa_plane.svg").string(), x, y,
                fmt::format("cpdip roa: {} ({:.1f}% caught)", p.scenario.name,
                            100.0 * pl.fraction_caught));
    } catch (const ToolError& e) {
      std::cerr << "cpdip: warning: no roa_plane.svg: " << e.what() << '\n';
    }
  }
  progress.Finish();
  Emit(o.common, a.doc, a.text, a.partial);
}

// ---------------------------------------------------------------------------
// montecarlo

struct MonteCarloCliOptions {
  Common common;
  long samples = 0;
  std::string uncertainty;
  std::uint64_t seed = 1;
};

void RunMonteCarlo(const MonteCarloCliOptions& o) {
  InstallStopHandler();
  if (o.samples < 1) throw InputError("--samples N: expected N >= 1");
  const ReachSetup p = Prepare(o.common);
  MonteCarloOptions mo;
  mo.samples = o.samples;
  mo.uncertainties = ParseUncertainties(o.uncertainty, "--uncertainty");
  mo.seed = o.seed;
  ValidateUncertainties(p.base, mo.uncertainties);
  Progress progress("montecarlo", o.common.json);
  std::unique_ptr<Executor> exec = MakeExecutor(p.criterion, o.common.threads, &progress);
  const docs::MonteCarloAnswer a = docs::RunMonteCarlo(p, mo, *exec);
  progress.Finish();
  const MonteCarloResult& r = a.result;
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
  Emit(o.common, a.doc, a.text, r.partial);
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

void RunTune(const TuneCliOptions& o) {
  InstallStopHandler();
  const ReachSetup p = Prepare(o.common);
  docs::TuneRequest rq;
  rq.objective = o.objective;
  rq.budget = o.budget;
  for (const std::string& r : o.rays) rq.rays.push_back(ParseState("--ray", r));
  rq.tolerance = o.tolerance;
  rq.samples = o.samples;
  if (!o.uncertainty.empty()) rq.uncertainties = ParseUncertainties(o.uncertainty, "--uncertainty");
  rq.seed = o.seed;
  Progress progress("tune", o.common.json);
  std::unique_ptr<Executor> exec = MakeExecutor(p.criterion, o.common.threads, &progress);
  const docs::TuneAnswer a = docs::RunTune(p, rq, *exec);
  progress.Finish();
  Emit(o.common, a.doc, a.text, a.result.partial);
}

// ---------------------------------------------------------------------------
// robustness

struct RobustnessCliOptions {
  Common common;
  std::string criteria;
  int points = 21;
};

void RunRobustness(const RobustnessCliOptions& o) {
  InstallStopHandler();
  const ReachSetup p = Prepare(o.common);
  docs::RobustnessRequest rq;
  rq.criteria = o.criteria;
  rq.points = o.points;
  Progress progress("robustness", o.common.json);
  std::unique_ptr<Executor> exec = MakeExecutor(p.criterion, o.common.threads, &progress);
  const docs::RobustnessAnswer a = docs::RunRobustness(p, rq, *exec);
  progress.Finish();
  if (!o.common.out.empty() && ClusterRoot()) {
    std::string csv = "criterion,unit,value,caught,fell_at_s\n";
    for (const RobustnessScore& s : a.result.criteria) {
      for (std::size_t i = 0; i < s.values.size(); ++i) {
        const Verdict& v = s.verdicts[i];
        if (!v.ran) continue;
        csv += fmt::format("{},{},{},{},{}\n", s.name, s.unit, s.values[i], v.caught ? 1 : 0,
                           v.fell_at_s < 0 ? "" : fmt::format("{}", v.fell_at_s));
      }
    }
    WriteText(fs::path(o.common.out) / "robustness.csv", csv);
  }
  Emit(o.common, a.doc, a.text, a.result.partial);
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

  static RobustnessCliOptions ro;
  CLI::App* b = app.add_subcommand(
      "robustness",
      "Robustness benchmark: each criterion swept over its range, the others nominal; the "
      "score is the fraction caught");
  AddCommon(b, ro.common);
  b->add_option("--criteria", ro.criteria,
                "a,b,...: the criteria to sweep (default all): " +
                    fmt::format("{}", fmt::join(RobustnessCriterionNames(), ", ")));
  b->add_option("--points", ro.points, "values per criterion, ends included (default 21)");
  b->callback([] { RunRobustness(ro); });
}

}  // namespace cpdip::cli
