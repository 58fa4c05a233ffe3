#pragma once
/// @file
/// How far a controller reaches: the basin of attraction along a ray and on a
/// plane through upright, Monte Carlo robustness to rig-parameter error, and
/// the search over Bryson's allowed errors for the design that reaches
/// furthest. Every answer is many closed-loop runs judged by one Criterion;
/// the runs go through an Executor, which runs them on this machine
/// (LocalExecutor: SimulateBatch on all cores) or across MPI ranks (the
/// program's), and every algorithm here is deterministic given the verdicts,
/// so that both give the same answer.

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "cpdip/sim/simulator.hpp"

namespace cpdip {

/// When a run counts as *caught*: no link ever beyond `fall_angle_rad` from
/// upright (absolute angles |th1| and |th1 + th2|), and at t = horizon_s both
/// links within `settle_angle_rad` of upright (absolute angles) and the cart
/// within `settle_cart_m` of its reference.
struct Criterion {
  double horizon_s = 10.0;
  double fall_angle_rad = 1.5707963267948966;      ///< 90 deg
  double settle_angle_rad = 0.017453292519943295;  ///< 1 deg
  double settle_cart_m = 0.05;
  /// Throws InputError naming the field unless each is finite, > 0, the
  /// fall angle at most pi and the settle angle below it.
  void Validate() const;
  /// One line for humans, e.g. "caught: no link beyond 90 deg ..."
  std::string Describe() const;
};

/// `base` made into a judged run: the criterion's horizon and fall angle,
/// nothing recorded. With `ideal` (the ideal loop: no saturation, no fall
/// limit but the criterion's) the rail is taken away (|x| up to 1e9 m);
/// otherwise the scenario's signal chain, saturation and rail stay.
SimulationConfig JudgedConfig(const SimulationConfig& base, const Criterion& criterion);

/// The verdict on one run.
struct Verdict {
  bool ran = false;         ///< false: stopped before it ran (a partial answer)
  bool caught = false;      ///< by the criterion
  double fell_at_s = -1.0;  ///< when it fell (link past the fall angle, or off the rail); -1 none
};

/// The verdict of the criterion on a finished run of JudgedConfig.
Verdict Judge(const SimulationResult& result, const SimulationConfig& config,
              const Criterion& criterion);

/// Runs judged configurations and returns their verdicts in order.
class Executor {
 public:
  virtual ~Executor() = default;
  virtual std::vector<Verdict> Run(const std::vector<SimulationConfig>& configs) = 0;
  /// true once the work was asked to stop (Ctrl-C): the answer is partial
  virtual bool stopped() const = 0;
};

/// SimulateBatch on `threads` threads (0: all cores), judged by `criterion`;
/// `stop` (may be null) skips the runs not yet started once set; `progress`
/// (may be empty) is told the number of runs finished, from worker threads.
class LocalExecutor final : public Executor {
 public:
  LocalExecutor(Criterion criterion, int threads, const std::atomic<bool>* stop = nullptr,
                std::function<void(std::size_t)> progress = {});
  std::vector<Verdict> Run(const std::vector<SimulationConfig>& configs) override;
  bool stopped() const override;

 private:
  Criterion criterion_;
  int threads_;
  const std::atomic<bool>* stop_;
  std::function<void(std::size_t)> progress_;
};

// ---------------------------------------------------------------------------
// The basin along a ray

struct RayOptions {
  /// relative tolerance of the radius: the answer brackets the boundary as
  /// lo <= radius < hi with hi - lo <= tolerance * hi
  double tolerance = 1e-3;
  /// scales tried per refinement round, evenly inside the bracket (1: plain
  /// bisection); the rounds shrink the bracket by points + 1
  int points = 15;
  /// the largest scale tried; a direction caught up to it is unbounded
  double max_scale = 256.0;
  /// how the front calling names the direction in messages (Python: "ray")
  std::string ray_name = "--ray";
};

struct RayResult {
  State direction = State::Zero();  ///< as given, not normalised
  double radius = 0.0;              ///< the largest scale found caught (lo)
  double upper = 0.0;               ///< the smallest scale found not caught (hi)
  bool bounded = true;              ///< false: caught up to max_scale
  double tolerance = 0.0;           ///< the tolerance asked for
  int rounds = 0;
  long runs = 0;
  bool partial = false;  ///< stopped before the tolerance was reached
  /// every scale tried, in order, with its verdict
  std::vector<std::pair<double, Verdict>> tried;
};

/// The radius along `direction` from upright (base.x0 is replaced by
/// scale * direction + base.controller.x_ref): the first round tries the
/// scales 2^-k below max_scale (so that a direction is bracketed in one
/// round), each later one `points` scales inside the bracket [lo, hi], lo
/// the largest scale caught below the smallest one not caught. The caught set
/// along a ray need not be an interval; the radius is the first boundary
/// from upright at the resolution of the search.
RayResult RayRadius(const SimulationConfig& base, const State& direction, const RayOptions& options,
                    Executor& executor);

// ---------------------------------------------------------------------------
// The basin on a plane

struct PlaneSpec {
  std::array<int, 2> axes = {1, 2};            ///< state indices, e.g. th1, th2
  std::array<double, 2> first = {-0.3, 0.3};   ///< the first axis from A to B
  std::array<double, 2> second = {-0.3, 0.3};  ///< the second from C to D
  std::array<int, 2> grid = {21, 21};          ///< N values of the first, M of the second
  /// how the front calling names them in messages (Python: "plane", ...)
  std::string plane_name = "--plane", range_name = "--range", grid_name = "--grid";
  void Validate() const;
};

struct PlaneResult {
  PlaneSpec spec;
  std::vector<double> first, second;       ///< the axis values, both ends included
  std::vector<std::vector<Verdict>> cell;  ///< cell[i][j]: first[i], second[j]
  long caught = 0, ran = 0;
  double fraction_caught = 0.0;  ///< of the runs that ran
  /// caught cells with a 4-neighbour that is not (the boundary, inside)
  std::vector<std::array<double, 2>> boundary;
  bool partial = false;
};

/// A grid of runs from x_ref + a e_i + b e_j, every other state component as
/// in x_ref.
PlaneResult PlaneBasin(const SimulationConfig& base, const PlaneSpec& spec, Executor& executor);

/// "x", "th1", "th2", "xd", "th1d", "th2d"
const std::array<const char*, 6>& StateNames();
/// The index of a state name; InputError naming `what` and the names otherwise.
int StateIndex(const std::string& name, const std::string& what);

// ---------------------------------------------------------------------------
// Monte Carlo

/// One uncertain parameter: a rig file's dotted numeric key (RigSchema(),
/// e.g. "cart.mass", "link1.com", "actuator.newton_per_volt") or
/// "noise.variance" (the three measurement-noise variances together), drawn
/// uniformly within +-rel of its nominal value.
struct Uncertainty {
  std::string key;
  double rel = 0.0;
};

/// Parses "KEY=REL,KEY=REL"; InputError naming `what`, the item and the keys.
std::vector<Uncertainty> ParseUncertainties(const std::string& text, const std::string& what);

/// Throws InputError unless every key exists and is numeric, rel >= 0 and
/// finite, and both ends (1 +- rel) x nominal are valid values of the key.
/// `what` names them in messages as the front calling does.
void ValidateUncertainties(const SimulationConfig& base, const std::vector<Uncertainty>& u,
                           const std::string& what = "--uncertainty");

/// `base` with its controller pinned to what it is now: built for base's
/// rig (ControllerSettings::model_rig) and, for a model-based estimator,
/// base's measurement noise, so that changes to the plant's rig or noise
/// that follow are the plant's alone (the controller does not know them).
SimulationConfig DesignedFor(const SimulationConfig& base);

/// The configuration with each key at nominal x (1 + rel u_k), u_k in [-1, 1]
/// (the controller designed for the nominal rig: DesignedFor).
SimulationConfig Perturbed(const SimulationConfig& base, const std::vector<Uncertainty>& u,
                           const std::vector<double>& draws);

struct WilsonInterval {
  double lo = 0.0, hi = 1.0;
};
/// The Wilson score interval of `successes` in `n` trials at z (1.96: 95%).
WilsonInterval Wilson(long successes, long n, double z = 1.959963984540054);

struct Sensitivity {
  std::string key;
  double rel = 0.0;
  /// the point-biserial correlation of the draw u_k with being caught
  /// (0 when either is constant); its magnitude ranks the keys
  double correlation = 0.0;
  /// the success rate of the samples drawn below and above nominal
  double rate_below = 0.0, rate_above = 0.0;
};

struct MonteCarloOptions {
  long samples = 100;
  std::vector<Uncertainty> uncertainties;
  std::uint64_t seed = 1;
  /// how the front calling names them in messages (Python: "samples", ...)
  std::string samples_name = "--samples", uncertainty_name = "--uncertainty";
};

struct MonteCarloResult {
  long samples = 0, ran = 0, caught = 0;
  double success_rate = 0.0;  ///< caught / ran
  WilsonInterval ci95;
  std::vector<Sensitivity> sensitivity;  ///< largest |correlation| first
  /// draws[s][k]: sample s's u_k in [-1, 1]
  std::vector<std::vector<double>> draws;
  std::vector<Verdict> verdicts;
  bool partial = false;
};

/// The draws of `samples` samples for `keys` keys from `seed`: the same for
/// every process and thread count (a 64-bit splitmix stream per sample).
std::vector<std::vector<double>> MonteCarloDraws(long samples, std::size_t keys,
                                                 std::uint64_t seed);

/// Each sample's rig drawn within the uncertainties (MonteCarloDraws from
/// options.seed), judged by the executor's criterion. Every sample keeps the
/// scenario's measurement-noise realisation (base.seed), so that the rate
/// reflects the parameters alone and zero uncertainty gives exactly the
/// nominal run's verdict.
MonteCarloResult MonteCarlo(const SimulationConfig& base, const MonteCarloOptions& options,
                            Executor& executor);

// ---------------------------------------------------------------------------
// Tuning Bryson's allowed errors

/// What `tune` maximises: the mean radius along `rays`, or the Monte Carlo
/// success rate.
struct TuneObjective {
  enum class Kind { kRoa, kMonteCarlo } kind = Kind::kRoa;
  std::vector<State> rays;       ///< kRoa
  RayOptions ray;                ///< kRoa
  MonteCarloOptions montecarlo;  ///< kMonteCarlo (the same draws for every design)
};

struct TuneDesign {
  std::array<double, 6> bryson{};  ///< allowed errors (inf: no weight), SI units
  double umax_v = 10.0;            ///< R = 1 / umax^2
  Eigen::Matrix<double, 6, 1> q = Eigen::Matrix<double, 6, 1>::Zero();
  double r = 0.0;
  Gain K = Gain::Zero();
  double objective = 0.0;
};

struct TuneResult {
  TuneDesign paper;  ///< the paper's Q, R (eq 29-30) on the same model
  TuneDesign best;
  int evaluations = 0;
  std::string algorithm;  ///< the NLopt algorithm's name
  bool partial = false;
};

/// Designs K = lqr(A, B, Q, R) on the rig's upright linearisation (the
/// scenario's drive folded in when `actuator` is set) for Bryson's errors
/// and scores it; NLopt's Sbplx searches log10 of the five weighted errors
/// (x, th1, th2, th1d, th2d; xd unweighted as in the paper) within two
/// decades of the paper's, umax held at 10 V, starting from the paper's,
/// for `budget` evaluations (the paper's counts as the first).
/// `budget_name` names the budget in messages as the front calling does.
TuneResult Tune(const SimulationConfig& base, const TuneObjective& objective, int budget,
                const std::optional<ActuatorModel>& actuator, Executor& executor,
                const std::string& budget_name = "--budget");

}  // namespace cpdip
