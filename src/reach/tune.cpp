#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <nlopt.hpp>

#include "cpdip/control/design.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/paper/paper.hpp"
#include "cpdip/reach/reach.hpp"

namespace cpdip {

namespace {

constexpr std::array<int, 5> kSearched = {0, 1, 2, 4, 5};  // xd keeps the paper's zero weight
constexpr double kDecades = 2.0;                           // the search box about the paper's

TuneDesign Design(const SimulationConfig& base, const std::array<double, 6>& bryson, double umax,
                  const std::optional<ActuatorModel>& actuator) {
  TuneDesign d;
  d.bryson = bryson;
  d.umax_v = umax;
  for (int i = 0; i < 6; ++i) {
    const double e = bryson[static_cast<std::size_t>(i)];
    d.q[i] = std::isinf(e) ? 0.0 : 1.0 / (e * e);
  }
  d.r = 1.0 / (umax * umax);
  const Eigen::MatrixXd Q = d.q.asDiagonal();
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, d.r);
  d.K = DesignGain(base.rig, "el", Q, R, false, base.controller.period_s, actuator);
  return d;
}

double Score(const SimulationConfig& base, const TuneDesign& d, const TuneObjective& obj,
             Executor& executor) {
  SimulationConfig c = base;
  c.controller.K = d.K;
  if (obj.kind == TuneObjective::Kind::kMonteCarlo) {
    return MonteCarlo(c, obj.montecarlo, executor).success_rate;
  }
  double sum = 0.0;
  for (const State& ray : obj.rays) sum += RayRadius(c, ray, obj.ray, executor).radius;
  return sum / static_cast<double>(obj.rays.size());
}

}  // namespace

TuneResult Tune(const SimulationConfig& base, const TuneObjective& obj, int budget,
                const std::optional<ActuatorModel>& actuator, Executor& executor,
                const std::string& budget_name) {
  if (budget < 1 || budget > 100000) {
    throw InputError(fmt::format("{} {}: expected 1 to 100000 designs", budget_name, budget));
  }
  if (obj.kind == TuneObjective::Kind::kRoa && obj.rays.empty()) {
    throw InputError("tune: the roa objective needs at least one ray");
  }
  TuneResult r;
  std::array<double, 6> paper{};
  for (int i = 0; i < 6; ++i) {
    const double q = paper::kQDiagonal[static_cast<std::size_t>(i)];
    paper[static_cast<std::size_t>(i)] =
        q > 0 ? 1.0 / std::sqrt(q) : std::numeric_limits<double>::infinity();
  }
  const double umax = 1.0 / std::sqrt(paper::kR);
  r.paper = Design(base, paper, umax, actuator);
  r.paper.objective = Score(base, r.paper, obj, executor);
  r.best = r.paper;
  r.evaluations = 1;
  if (executor.stopped()) {
    r.partial = true;
    return r;
  }

  nlopt::opt opt(nlopt::LN_SBPLX, kSearched.size());
  r.algorithm = opt.get_algorithm_name();
  std::vector<double> x0(kSearched.size()), lo(x0.size()), hi(x0.size());
  for (std::size_t k = 0; k < kSearched.size(); ++k) {
    x0[k] = std::log10(paper[static_cast<std::size_t>(kSearched[k])]);
    lo[k] = x0[k] - kDecades;
    hi[k] = x0[k] + kDecades;
  }
  opt.set_lower_bounds(lo);
  opt.set_upper_bounds(hi);
  opt.set_initial_step(0.5);  // half a decade
  opt.set_maxeval(budget);    // its first is the paper's, scored already
  struct Context {
    const SimulationConfig* base;
    const TuneObjective* obj;
    const std::optional<ActuatorModel>* actuator;
    Executor* executor;
    std::array<double, 6> paper;
    double umax;
    TuneResult* r;
    nlopt::opt* opt;
    std::vector<double> x0;
  } ctx{&base, &obj, &actuator, &executor, paper, umax, &r, &opt, x0};
  opt.set_max_objective(
      [](const std::vector<double>& x, std::vector<double>&, void* data) {
        auto& c = *static_cast<Context*>(data);
        if (x == c.x0) return c.r->paper.objective;  // scored already: not twice
        std::array<double, 6> e = c.paper;
        for (std::size_t k = 0; k < kSearched.size(); ++k) {
          e[static_cast<std::size_t>(kSearched[k])] = std::pow(10.0, x[k]);
        }
        double score = 0.0;
        try {
          TuneDesign d = Design(*c.base, e, c.umax, *c.actuator);
          score = Score(*c.base, d, *c.obj, *c.executor);
          d.objective = score;
          if (score > c.r->best.objective) c.r->best = d;
        } catch (const NumericalError&) {
          score = 0.0;  // no trustworthy LQR design here: no basin
        }
        ++c.r->evaluations;
        if (c.executor->stopped()) {
          c.r->partial = true;
          c.opt->force_stop();
        }
        return score;
      },
      &ctx);
  if (budget > 1) {
    double f = 0.0;
    try {
      opt.optimize(x0, f);
    } catch (const nlopt::forced_stop&) {
      r.partial = true;
    } catch (const nlopt::roundoff_limited&) {
      // the best so far stands
    }
  }
  return r;
}

}  // namespace cpdip
