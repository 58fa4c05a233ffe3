#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "cpdip/control/kalman.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/core/splitmix.hpp"
#include "cpdip/reach/reach.hpp"

namespace cpdip {

namespace {

constexpr std::string_view kNoiseKey = "noise.variance";

std::string NumericKeys() {
  std::vector<std::string> keys;
  for (const SectionSpec& section : RigSchema()) {
    for (const FieldSpec& field : section.fields) {
      if (field.kind == FieldKind::kNumber) keys.push_back(QualifiedKey(section, field));
    }
  }
  keys.emplace_back(kNoiseKey);
  return fmt::format("{}", fmt::join(keys, ", "));
}

bool InRange(const FieldSpec& f, double v) {
  return std::isfinite(v) && (f.min_open ? v > f.min : v >= f.min) && v <= f.max;
}

}  // namespace

std::vector<Uncertainty> ParseUncertainties(const std::string& text, const std::string& what) {
  std::vector<Uncertainty> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw InputError(fmt::format("{} \"{}\": expected KEY=REL, e.g. cart.mass=0.1", what, item));
    }
    Uncertainty u;
    u.key = item.substr(0, eq);
    const std::string rel = item.substr(eq + 1);
    std::size_t used = 0;
    try {
      u.rel = std::stod(rel, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != rel.size() || !std::isfinite(u.rel) || u.rel < 0.0) {
      throw InputError(fmt::format("{} {}: REL \"{}\": expected a finite relative half-width >= 0",
                                   what, u.key, rel));
    }
    if (std::any_of(out.begin(), out.end(), [&](const Uncertainty& x) { return x.key == u.key; })) {
      throw InputError(fmt::format("{} {}: given twice", what, u.key));
    }
    out.push_back(u);
  }
  if (out.empty()) throw InputError(fmt::format("{}: expected KEY=REL,...", what));
  return out;
}

void ValidateUncertainties(const SimulationConfig& base, const std::vector<Uncertainty>& us,
                           const std::string& what) {
  for (const Uncertainty& u : us) {
    if (!std::isfinite(u.rel) || u.rel < 0.0) {
      throw InputError(
          fmt::format("{} {}={}: expected a finite relative half-width >= 0", what, u.key, u.rel));
    }
    if (u.key == kNoiseKey) continue;  // variances stay >= 0 for rel <= 1
    const FieldSpec* f = FindNumberField(u.key);
    if (f == nullptr) {
      throw InputError(fmt::format("{} {}: not a numeric rig key; expected one of: {}", what, u.key,
                                   NumericKeys()));
    }
    const double nominal = std::get<double>(f->get(base.rig));
    for (double end : {nominal * (1.0 - u.rel), nominal * (1.0 + u.rel)}) {
      if (!InRange(*f, end)) {
        throw InputError(
            fmt::format("{} {}={}: {} x (1 +- {}) reaches {}, outside the key's range ({})", what,
                        u.key, u.rel, nominal, u.rel, end, DescribeRange(*f)));
      }
    }
  }
  for (const Uncertainty& u : us) {
    if (u.key == kNoiseKey && u.rel > 1.0) {
      throw InputError(fmt::format(
          "{} noise.variance={}: expected at most 1 (a variance stays >= 0)", what, u.rel));
    }
  }
}

SimulationConfig DesignedFor(const SimulationConfig& base) {
  SimulationConfig c = base;
  ControllerSettings& s = c.controller;
  if (!s.model_rig) s.model_rig = base.rig;
  if (!s.measurement_noise)
    s.measurement_noise = DefaultMeasurementNoise(*s.model_rig, base.noise_variance);
  return c;
}

SimulationConfig Perturbed(const SimulationConfig& base, const std::vector<Uncertainty>& us,
                           const std::vector<double>& draws) {
  SimulationConfig c = DesignedFor(base);
  for (std::size_t k = 0; k < us.size(); ++k) {
    const double factor = 1.0 + us[k].rel * draws[k];
    if (us[k].key == kNoiseKey) {
      c.noise_variance = base.noise_variance * factor;
      continue;
    }
    const FieldSpec* f = FindNumberField(us[k].key);
    if (f == nullptr) throw InputError(fmt::format("uncertainty {}: not a rig key", us[k].key));
    f->set(c.rig, FieldValue(std::get<double>(f->get(base.rig)) * factor));
  }
  return c;
}

WilsonInterval Wilson(long k, long n, double z) {
  if (n <= 0) return {0.0, 1.0};
  const double nn = static_cast<double>(n), p = static_cast<double>(k) / nn, z2 = z * z;
  const double centre = (p + z2 / (2.0 * nn)) / (1.0 + z2 / nn);
  const double half = z / (1.0 + z2 / nn) * std::sqrt(p * (1.0 - p) / nn + z2 / (4.0 * nn * nn));
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

std::vector<std::vector<double>> MonteCarloDraws(long samples, std::size_t keys,
                                                 std::uint64_t seed) {
  std::vector<std::vector<double>> d(static_cast<std::size_t>(samples), std::vector<double>(keys));
  for (long s = 0; s < samples; ++s) {
    std::uint64_t state = seed * 0xd1b54a32d192ed03ULL + static_cast<std::uint64_t>(s);
    SplitMix64(state);
    for (std::size_t k = 0; k < keys; ++k) {
      const double u01 = static_cast<double>(SplitMix64(state) >> 11) * 0x1.0p-53;  // [0, 1)
      d[static_cast<std::size_t>(s)][k] = 2.0 * u01 - 1.0;
    }
  }
  return d;
}

MonteCarloResult MonteCarlo(const SimulationConfig& base, const MonteCarloOptions& o,
                            Executor& executor) {
  if (o.samples < 1 || o.samples > 10000000) {
    throw InputError(fmt::format("{} {}: expected 1 to 1e7", o.samples_name, o.samples));
  }
  ValidateUncertainties(base, o.uncertainties, o.uncertainty_name);
  MonteCarloResult r;
  r.samples = o.samples;
  r.draws = MonteCarloDraws(o.samples, o.uncertainties.size(), o.seed);
  std::vector<SimulationConfig> configs;
  configs.reserve(r.draws.size());
  for (const std::vector<double>& d : r.draws) {
    configs.push_back(Perturbed(base, o.uncertainties, d));
  }
  r.verdicts = executor.Run(configs);
  for (const Verdict& v : r.verdicts) {
    r.ran += v.ran ? 1 : 0;
    r.caught += v.caught ? 1 : 0;
  }
  r.partial = r.ran < r.samples;
  r.success_rate = r.ran > 0 ? static_cast<double>(r.caught) / static_cast<double>(r.ran) : 0.0;
  r.ci95 = Wilson(r.caught, r.ran);
  for (std::size_t k = 0; k < o.uncertainties.size(); ++k) {
    Sensitivity s;
    s.key = o.uncertainties[k].key;
    s.rel = o.uncertainties[k].rel;
    double su = 0, sc = 0, suu = 0, scc = 0, suc = 0, n = 0;
    long below = 0, below_caught = 0, above = 0, above_caught = 0;
    for (std::size_t i = 0; i < r.verdicts.size(); ++i) {
      if (!r.verdicts[i].ran) continue;
      const double u = r.draws[i][k], c = r.verdicts[i].caught ? 1.0 : 0.0;
      su += u;
      sc += c;
      suu += u * u;
      scc += c * c;
      suc += u * c;
      n += 1;
      (u < 0 ? below : above) += 1;
      (u < 0 ? below_caught : above_caught) += r.verdicts[i].caught ? 1 : 0;
    }
    if (n > 1) {
      const double vu = suu - su * su / n, vc = scc - sc * sc / n, cuc = suc - su * sc / n;
      s.correlation = vu > 0 && vc > 0 ? cuc / std::sqrt(vu * vc) : 0.0;
    }
    s.rate_below = below > 0 ? static_cast<double>(below_caught) / static_cast<double>(below) : 0;
    s.rate_above = above > 0 ? static_cast<double>(above_caught) / static_cast<double>(above) : 0;
    r.sensitivity.push_back(s);
  }
  // largest |correlation| first, ties in the order given (a total order, so
  // std::sort is deterministic)
  std::vector<std::size_t> order(r.sensitivity.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const double ca = std::abs(r.sensitivity[a].correlation);
    const double cb = std::abs(r.sensitivity[b].correlation);
    return ca != cb ? ca > cb : a < b;
  });
  std::vector<Sensitivity> ranked;
  ranked.reserve(order.size());
  for (std::size_t i : order) ranked.push_back(r.sensitivity[i]);
  r.sensitivity = std::move(ranked);
  return r;
}

}  // namespace cpdip
