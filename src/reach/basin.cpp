#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

#include "cpdip/core/error.hpp"
#include "cpdip/core/units.hpp"
#include "cpdip/reach/reach.hpp"

namespace cpdip {

namespace {
constexpr double kNoRail = 1e9;  // the ideal loop's "rail": none within reach

bool FinitePositive(double v) { return v > 0.0 && std::isfinite(v); }
}  // namespace

void Criterion::Validate() const {
  if (!FinitePositive(horizon_s) || horizon_s > 1e5) {
    throw InputError(
        fmt::format("criterion horizon {} s: expected > 0 and at most 1e5 s", horizon_s));
  }
  if (!FinitePositive(fall_angle_rad) || fall_angle_rad > std::numbers::pi) {
    throw InputError(fmt::format("criterion fall angle {} deg: expected > 0 and at most 180 deg",
                                 fall_angle_rad / kRadPerDeg));
  }
  if (!FinitePositive(settle_angle_rad) || !(settle_angle_rad < fall_angle_rad)) {
    throw InputError(
        fmt::format("criterion settle angle {} deg: expected > 0 and below the fall angle {} deg",
                    settle_angle_rad / kRadPerDeg, fall_angle_rad / kRadPerDeg));
  }
  if (!FinitePositive(settle_cart_m)) {
    throw InputError(fmt::format("criterion cart tolerance {} m: expected a finite distance > 0",
                                 settle_cart_m));
  }
}

std::string Criterion::Describe() const {
  return fmt::format(
      "caught = no link ever beyond {:g} deg from upright (absolute angles |th1|, |th1 + th2|), "
      "and at T = {:g} s both links within {:g} deg of upright and the cart within {:g} cm",
      fall_angle_rad / kRadPerDeg, horizon_s, settle_angle_rad / kRadPerDeg, settle_cart_m * 100.0);
}

SimulationConfig JudgedConfig(const SimulationConfig& base, const Criterion& criterion) {
  SimulationConfig c = base;
  c.duration_s = criterion.horizon_s;
  c.angle_limit_rad = criterion.fall_angle_rad;
  c.record = false;
  if (c.ideal) c.rail_limit_m = kNoRail;
  return c;
}

Verdict Judge(const SimulationResult& r, const SimulationConfig& config,
              const Criterion& criterion) {
  Verdict v;
  if (r.skipped) return v;
  v.ran = true;
  if (r.fell) {
    v.fell_at_s = r.fell_at_s.value_or(0.0);
    return v;
  }
  const State e = r.final_state - config.controller.x_ref;
  v.caught = std::abs(e[1]) <= criterion.settle_angle_rad &&
             std::abs(e[1] + e[2]) <= criterion.settle_angle_rad &&
             std::abs(e[0]) <= criterion.settle_cart_m;
  return v;
}

LocalExecutor::LocalExecutor(Criterion criterion, int threads, const std::atomic<bool>* stop,
                             std::function<void(std::size_t)> progress)
    : criterion_(criterion), threads_(threads), stop_(stop), progress_(std::move(progress)) {
  criterion_.Validate();
}

std::vector<Verdict> LocalExecutor::Run(const std::vector<SimulationConfig>& configs) {
  BatchControl control;
  control.stop = stop_;
  control.progress = progress_;
  const std::vector<SimulationResult> results = SimulateBatch(configs, threads_, control);
  std::vector<Verdict> out(results.size());
  for (std::size_t i = 0; i < results.size(); ++i)
    out[i] = Judge(results[i], configs[i], criterion_);
  return out;
}

bool LocalExecutor::stopped() const { return stop_ != nullptr && stop_->load(); }

const std::array<const char*, 6>& StateNames() {
  static const std::array<const char*, 6> names = {"x", "th1", "th2", "xd", "th1d", "th2d"};
  return names;
}

int StateIndex(const std::string& name, const std::string& what) {
  for (int i = 0; i < 6; ++i) {
    if (name == StateNames()[static_cast<std::size_t>(i)]) return i;
  }
  throw InputError(
      fmt::format("{} \"{}\": expected a state name: x, th1, th2, xd, th1d, th2d", what, name));
}

RayResult RayRadius(const SimulationConfig& base, const State& direction, const RayOptions& o,
                    Executor& executor) {
  if (!direction.allFinite() || direction.isZero(0.0)) {
    throw InputError(
        fmt::format("{}: expected a finite direction that is not all zeros", o.ray_name));
  }
  if (!(o.tolerance > 0.0) || !(o.tolerance < 1.0)) {
    throw InputError(
        fmt::format("ray tolerance {}: expected more than 0 and less than 1", o.tolerance));
  }
  if (o.points < 1 || o.points > 1024) {
    throw InputError(fmt::format("ray points {}: expected 1 to 1024 scales per round", o.points));
  }
  if (!FinitePositive(o.max_scale) || o.max_scale > 1e6) {
    throw InputError(fmt::format("ray max scale {}: expected > 0 and at most 1e6", o.max_scale));
  }
  RayResult r;
  r.direction = direction;
  r.tolerance = o.tolerance;
  // one round: the scales given; returns the index of the first not caught
  // (scales.size() when all were caught), or nullopt when stopped
  const auto round = [&](const std::vector<double>& scales) -> std::optional<std::size_t> {
    std::vector<SimulationConfig> configs;
    configs.reserve(scales.size());
    for (double a : scales) {
      SimulationConfig c = base;
      c.x0 = base.controller.x_ref + a * direction;
      configs.push_back(std::move(c));
    }
    const std::vector<Verdict> v = executor.Run(configs);
    ++r.rounds;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (v[i].ran) {
        ++r.runs;
        r.tried.emplace_back(scales[i], v[i]);
      }
    }
    if (executor.stopped() ||
        std::any_of(v.begin(), v.end(), [](const Verdict& x) { return !x.ran; })) {
      return std::nullopt;
    }
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!v[i].caught) return i;
    }
    return scales.size();
  };
  // round 1: powers of two up to max_scale, to bracket the boundary at once
  std::vector<double> scales;
  for (int k = 15; k >= 0; --k) scales.push_back(std::ldexp(o.max_scale, -k));
  const std::optional<std::size_t> first = round(scales);
  if (!first) {
    r.partial = true;
    return r;
  }
  if (*first == scales.size()) {
    r.radius = r.upper = o.max_scale;
    r.bounded = false;
    return r;
  }
  double lo = *first == 0 ? 0.0 : scales[*first - 1], hi = scales[*first];
  for (int rounds = 0; hi - lo > o.tolerance * hi && rounds < 200; ++rounds) {
    scales.clear();
    for (int j = 1; j <= o.points; ++j) scales.push_back(lo + (hi - lo) * j / (o.points + 1));
    const std::optional<std::size_t> i = round(scales);
    if (!i) {
      r.partial = true;
      break;
    }
    if (*i < scales.size()) hi = scales[*i];
    if (*i > 0) lo = scales[*i - 1];
  }
  r.radius = lo;
  r.upper = hi;
  return r;
}

void PlaneSpec::Validate() const {
  if (axes[0] == axes[1]) {
    throw InputError(fmt::format("{}: expected two different state names", plane_name));
  }
  for (int a : axes) {
    if (a < 0 || a > 5) {
      throw InputError(fmt::format("{}: axis {} is not a state index", plane_name, a));
    }
  }
  for (const auto& range : {first, second}) {
    if (!std::isfinite(range[0]) || !std::isfinite(range[1]) || !(range[0] <= range[1])) {
      throw InputError(fmt::format("{} {}:{}: expected finite A <= B (from A to B)", range_name,
                                   range[0], range[1]));
    }
  }
  for (int n : grid) {
    if (n < 1 || n > 2001) {
      throw InputError(fmt::format("{} {}: expected 1 to 2001 values per axis", grid_name, n));
    }
  }
  if (static_cast<long>(grid[0]) * grid[1] > 1000000) {
    throw InputError(
        fmt::format("{} {},{}: expected at most 1e6 runs", grid_name, grid[0], grid[1]));
  }
}

namespace {
std::vector<double> Linspace(const std::array<double, 2>& range, int n) {
  std::vector<double> v(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    v[static_cast<std::size_t>(i)] =
        n == 1 ? range[0] : range[0] + (range[1] - range[0]) * i / (n - 1);
  }
  if (n > 1) v.back() = range[1];  // both ends exactly as given
  return v;
}
}  // namespace

PlaneResult PlaneBasin(const SimulationConfig& base, const PlaneSpec& spec, Executor& executor) {
  spec.Validate();
  PlaneResult p;
  p.spec = spec;
  p.first = Linspace(spec.first, spec.grid[0]);
  p.second = Linspace(spec.second, spec.grid[1]);
  std::vector<SimulationConfig> configs;
  configs.reserve(p.first.size() * p.second.size());
  for (double a : p.first) {
    for (double b : p.second) {
      SimulationConfig c = base;
      c.x0 = base.controller.x_ref;
      c.x0[spec.axes[0]] += a;
      c.x0[spec.axes[1]] += b;
      configs.push_back(std::move(c));
    }
  }
  const std::vector<Verdict> v = executor.Run(configs);
  const std::size_t n = p.first.size(), m = p.second.size();
  p.cell.assign(n, std::vector<Verdict>(m));
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < m; ++j) {
      const Verdict& x = v[i * m + j];
      p.cell[i][j] = x;
      p.ran += x.ran ? 1 : 0;
      p.caught += x.caught ? 1 : 0;
    }
  }
  p.partial = p.ran < static_cast<long>(n * m);
  p.fraction_caught = p.ran > 0 ? static_cast<double>(p.caught) / static_cast<double>(p.ran) : 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < m; ++j) {
      if (!p.cell[i][j].caught) continue;
      const auto out = [&](std::size_t a, std::size_t b) {
        return p.cell[a][b].ran && !p.cell[a][b].caught;
      };
      if ((i > 0 && out(i - 1, j)) || (i + 1 < n && out(i + 1, j)) || (j > 0 && out(i, j - 1)) ||
          (j + 1 < m && out(i, j + 1))) {
        p.boundary.push_back({p.first[i], p.second[j]});
      }
    }
  }
  return p;
}

}  // namespace cpdip
