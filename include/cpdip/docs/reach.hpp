#pragma once
// How far the controller reaches, as both fronts run and report it (`cpdip
// roa | montecarlo | tune`, cpdip.roa, cpdip.montecarlo, cpdip.tune): the
// judged scenario, the runs through an Executor (all cores, or the
// program's MPI ranks), and the answer as JSON and text. docs/reach.md.

#include <nlohmann/json.hpp>

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "cpdip/io/scenario_file.hpp"
#include "cpdip/reach/reach.hpp"
#include "cpdip/reach/robustness.hpp"

namespace cpdip::docs {

/// What roa, montecarlo and tune share: the scenario, the criterion of
/// caught, and the configuration the runs are judged on.
struct ReachSetup {
  Scenario scenario;
  Criterion criterion;
  SimulationConfig base;  ///< JudgedConfig(scenario.config, criterion), validated
};
/// The criterion validated, a swing-up judged at its own end (caught and
/// balanced at T + settle) unless `horizon_given`; InputError otherwise.
ReachSetup PrepareReach(Scenario scenario, Criterion criterion, bool horizon_given);

/// {"text", "horizon_s", "fall_angle_deg", "settle_angle_deg", "settle_cart_m", "loop"}
nlohmann::json CriterionJson(const Criterion& c, bool ideal);
/// 1 caught, 0 not, null not run
nlohmann::json VerdictJson(const Verdict& v);
nlohmann::json RayJson(const RayResult& r, int points);
nlohmann::json PlaneJson(const PlaneResult& p);
/// the plane as a character map ('#' caught, '.' not)
std::string PlaneText(const PlaneResult& p);
nlohmann::json MonteCarloJson(const MonteCarloResult& r, const MonteCarloOptions& mo,
                              bool nominal_caught);
/// {"bryson_errors", "umax_v", "Q_diagonal", "R", "K", "objective"}
nlohmann::json TuneDesignJson(const TuneDesign& d);

/// `roa`: the radius along a ray, a grid on a plane, or both. Without
/// either, the ray along the scenario's start (Fig 3's when that is upright).
struct RoaRequest {
  std::optional<State> ray;
  std::optional<PlaneSpec> plane;
  RayOptions ray_options;
};
struct RoaAnswer {
  nlohmann::json doc;  ///< `cpdip roa --json`
  std::string text;    ///< what it prints without --json
  bool partial = false;
  std::optional<RayResult> ray;
  std::optional<PlaneResult> plane;
};
/// `label` (optional) is told which part runs, "roa ray" or "roa plane".
RoaAnswer Roa(const ReachSetup& setup, const RoaRequest& request, Executor& executor,
              const std::function<void(const std::string&)>& label = {});

struct MonteCarloAnswer {
  nlohmann::json doc;  ///< `cpdip montecarlo --json`
  std::string text;
  MonteCarloResult result;
  bool nominal_caught = false;  ///< the nominal rig, run first
};
/// InputError for uncertainties the scenario cannot take.
MonteCarloAnswer RunMonteCarlo(const ReachSetup& setup, const MonteCarloOptions& options,
                               Executor& executor);

/// `tune`: the objective "roa" (the mean radius along `rays`, default Fig
/// 3's start and +-0.1 rad of each link) or "montecarlo" (the success rate
/// over `uncertainties`).
struct TuneRequest {
  std::string objective = "roa";
  int budget = 40;
  std::vector<State> rays;
  double tolerance = 1e-2;
  long samples = 100;
  std::vector<Uncertainty> uncertainties;
  std::uint64_t seed = 1;
  std::string uncertainty_name = "--uncertainty", objective_name = "--objective",
              budget_name = "--budget", samples_name = "--samples";
};
struct TuneAnswer {
  nlohmann::json doc;  ///< `cpdip tune --json`
  std::string text;
  TuneResult result;
};
TuneAnswer RunTune(const ReachSetup& setup, const TuneRequest& request, Executor& executor);

/// `robustness`: every criterion named (all without), `points` values each.
struct RobustnessRequest {
  std::string criteria;  ///< "a,b,c"; empty: all
  int points = 21;
  std::string criteria_name = "--criteria", points_name = "--points";
};
struct RobustnessAnswer {
  nlohmann::json doc;  ///< `cpdip robustness --json`
  std::string text;
  RobustnessResult result;
};
/// InputError for an unknown criterion, a point count out of range, or a
/// criterion the scenario's values give an empty or non-finite range.
RobustnessAnswer RunRobustness(const ReachSetup& setup, const RobustnessRequest& request,
                               Executor& executor);
/// {"scenario", "criterion", "points", "criteria": [{"name", "unit", "meaning",
/// "nominal", "values", "caught", "fell_at_s", "score"}], "overall", "partial"}
nlohmann::json RobustnessJson(const std::string& scenario, const RobustnessResult& r, int points);

}  // namespace cpdip::docs
