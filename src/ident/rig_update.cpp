#include "cpdip/ident/rig_update.hpp"

#include <fmt/format.h>

#include <cmath>

#include "cpdip/core/error.hpp"
#include "cpdip/paper/paper.hpp"

namespace cpdip {

SwingExperiment ParseSwingExperiment(std::string_view text, std::string_view what) {
  if (text == "elbow-locked") return SwingExperiment::kElbowLocked;
  if (text == "bottom-locked") return SwingExperiment::kBottomLocked;
  throw InputError(
      fmt::format("{} \"{}\": expected \"elbow-locked\" (J1, b1: both links swing as one) or "
                  "\"bottom-locked\" (J2, b2: the top link swings)",
                  what, text));
}

std::string_view SwingExperimentName(SwingExperiment e) {
  return e == SwingExperiment::kElbowLocked ? "elbow-locked" : "bottom-locked";
}

SwingValues PaperSwingFit(SwingExperiment e) {
  // Section 2.3, after eq 24
  return e == SwingExperiment::kElbowLocked ? SwingValues{paper::kJ1, paper::kB1}
                                            : SwingValues{paper::kJ2, paper::kB2};
}

Rig IdentifiedRig(const Rig& base) {
  Rig rig = base;
  const double m1 = rig.link1.mass_kg, l1 = rig.link1.com_m;
  const double m2 = rig.link2.mass_kg, l2 = rig.link2.com_m;
  const double i2 = paper::kJ2 - m2 * l2 * l2;
  if (!(i2 >= 0.0)) {
    throw InputError(fmt::format(
        "the identified rig: J2 = {} kg m^2 is below m2 l2^2 = {} kg m^2 of this rig's link 2",
        paper::kJ2, m2 * l2 * l2));
  }
  const double reach2 = (paper::kJ1 - i2 - m1 * l1 * l1) / m2;  // (Lp1 + l2)^2, with I1 = 0
  const double lp1 = reach2 > 0.0 ? std::sqrt(reach2) - l2 : -1.0;
  if (!(lp1 >= l1)) {
    throw InputError(fmt::format(
        "the identified rig: J1 = {} kg m^2 needs link1.length = {:.4g} m, short of link1.com = {} "
        "m (this rig's masses are too heavy for the paper's J1)",
        paper::kJ1, lp1, l1));
  }
  rig.link1.length_m = lp1;
  rig.link1.inertia_kg_m2 = 0.0;
  rig.link2.inertia_kg_m2 = i2;
  rig.name = base.name + ", geometry from the identified J1, J2";
  return rig;
}

LockedPendulum LockedGeometry(const Rig& rig, SwingExperiment e) {
  const LinkParams &l1 = rig.link1, &l2 = rig.link2;
  if (e == SwingExperiment::kBottomLocked) {
    return {l2.mass_kg, l2.com_m, l2.mass_kg * l2.com_m * l2.com_m, 0.0};
  }
  const double reach = l1.length_m + l2.com_m;  // bottom pivot to link 2's centre of mass
  const double m = l1.mass_kg + l2.mass_kg;
  return {m, (l1.mass_kg * l1.com_m + l2.mass_kg * reach) / m,
          l1.mass_kg * l1.com_m * l1.com_m + l2.inertia_kg_m2 + l2.mass_kg * reach * reach,
          rig.friction_model == FrictionModel::kPaper ? l2.friction_n_m_s_per_rad : 0.0};
}

std::int64_t ExperimentCountsPerRev(const Rig& rig, SwingExperiment e) {
  const std::int64_t lines = e == SwingExperiment::kElbowLocked ? rig.encoders.link1_counts_per_rev
                                                                : rig.encoders.link2_counts_per_rev;
  return lines * (rig.encoders.quadrature ? 4 : 1);
}

PendulumFitOptions ExperimentFitOptions(const Rig& rig, SwingExperiment e) {
  const LockedPendulum p = LockedGeometry(rig, e);
  PendulumFitOptions o;
  o.mass_kg = p.mass_kg;
  o.com_m = p.com_m;
  o.gravity_m_per_s2 = rig.gravity_m_per_s2;
  return o;
}

SwingSynthesis PaperSwingSynthesis(const Rig& rig, SwingExperiment e, std::uint64_t seed) {
  const PendulumFitOptions o = ExperimentFitOptions(rig, e);
  SwingSynthesis s;
  s.J = PaperSwingFit(e).J;
  s.b = PaperSwingFit(e).b;
  s.mass_kg = o.mass_kg;
  s.com_m = o.com_m;
  s.gravity_m_per_s2 = o.gravity_m_per_s2;
  s.record_delay_s = 0.013;
  s.counts_per_rev = ExperimentCountsPerRev(rig, e);
  s.noise_std_rad = std::sqrt(paper::kFig7LinkNoiseVariance);
  s.seed = seed;
  return s;
}

RigUpdate ApplySwingFit(const Rig& rig, SwingExperiment e, const PendulumFit& fit) {
  const double J = fit.J, b = fit.b;
  const std::array<double, 2>& J_ci = fit.J_ci;
  if (!(J > 0.0) || !std::isfinite(J) || !(b >= 0.0) || !std::isfinite(b)) {
    throw InputError(
        fmt::format("J {} kg m^2 and b {} N m s/rad: expected J > 0 and b >= 0", J, b));
  }
  const LockedPendulum p = LockedGeometry(rig, e);
  RigUpdate u{rig, J - p.known_J_kg_m2, b - p.known_b_n_m_s_per_rad, {}};
  const bool elbow = e == SwingExperiment::kElbowLocked;
  const char* link = elbow ? "link1" : "link2";
  const auto add_note = [&u](const std::string& n) { u.note += (u.note.empty() ? "" : "; ") + n; };
  if (elbow) {
    add_note(
        fmt::format("used the rig's link2.inertia = {:.6g} kg m^2{} (update with the "
                    "bottom-locked swing first)",
                    rig.link2.inertia_kg_m2,
                    p.known_b_n_m_s_per_rad > 0.0
                        ? fmt::format(" and, for eq 5's friction, link2.friction = {:.6g}",
                                      rig.link2.friction_n_m_s_per_rad)
                        : std::string()));
  }
  if (u.friction_n_m_s_per_rad < 0.0) {
    if (fit.b_ci[1] < p.known_b_n_m_s_per_rad) {
      throw InputError(fmt::format(
          "{} swing: b = {:.6g} N m s/rad (95% interval {:.6g}..{:.6g}) is below the rig's "
          "link2.friction = {:.6g}, which eq 5's friction model (friction_model = \"paper\") "
          "adds to b1 about the bottom pivot, so link1.friction would be {:.3g} < 0",
          SwingExperimentName(e), b, fit.b_ci[0], fit.b_ci[1], p.known_b_n_m_s_per_rad,
          u.friction_n_m_s_per_rad));
    }
    add_note(
        fmt::format("{}.friction set to 0: b lies below link2.friction within its interval", link));
    u.friction_n_m_s_per_rad = 0.0;
  }
  if (u.inertia_kg_m2 < 0.0) {
    if (J_ci[1] >= p.known_J_kg_m2) {
      add_note(fmt::format(
          "{}.inertia set to 0: J = {:.6g} kg m^2 lies below the {:.6g} kg m^2 the geometry "
          "gives without it, within the fit's 95% interval",
          link, J, p.known_J_kg_m2));
      u.inertia_kg_m2 = 0.0;
    } else {
      // The swing fixes J / (m lc) = g / w_n^2 whatever the geometry; the
      // length (or centre of mass) for which this geometry gives that ratio
      // with I = 0:
      const double r = J / (p.mass_kg * p.com_m);
      std::string hint;
      if (elbow) {
        // m2 L^2 - r m2 L + (m1 l1^2 + I2 - r m1 l1) = 0, L = Lp1 + l2
        const double m1 = rig.link1.mass_kg, l1 = rig.link1.com_m, m2 = rig.link2.mass_kg;
        const double c0 = m1 * l1 * l1 + rig.link2.inertia_kg_m2 - r * m1 * l1;
        const double disc = r * r * m2 * m2 - 4.0 * m2 * c0;
        if (disc >= 0.0) {
          const double L = (r * m2 + std::sqrt(disc)) / (2.0 * m2);
          hint = fmt::format(
              " With I1 = 0 the swing's J/(m lc) = {:.4f} m fits link1.length = "
              "{:.5f} m (the rig has {:.4f} m).",
              r, L - rig.link2.com_m, rig.link1.length_m);
        }
      } else {
        hint = fmt::format(
            " With I2 = 0 the swing fits link2.com = J/(m lc) = {:.5f} m (the rig "
            "has {:.4f} m).",
            r, rig.link2.com_m);
      }
      throw InputError(fmt::format(
          "{} swing: J = {:.6g} kg m^2 (95% interval {:.6g}..{:.6g}) is below the {:.6g} kg m^2 "
          "that the rig's masses, centres of mass{} put about the pivot alone, so {}.inertia "
          "would be {:.3g} kg m^2 < 0. Check the rig's geometry or the record.{}",
          SwingExperimentName(e), J, J_ci[0], J_ci[1], p.known_J_kg_m2,
          elbow ? ", link1.length and link2.inertia" : "", link, u.inertia_kg_m2, hint));
    }
  }
  LinkParams& target = elbow ? u.rig.link1 : u.rig.link2;
  target.inertia_kg_m2 = u.inertia_kg_m2;
  target.friction_n_m_s_per_rad = u.friction_n_m_s_per_rad;
  u.rig.assumptions.push_back(fmt::format(
      "{}.inertia = {:.6g} kg m^2 and friction = {:.6g} N m s/rad from a {} swing (J = {:.6g} kg "
      "m^2, b = {:.6g} N m s/rad{})",
      link, u.inertia_kg_m2, u.friction_n_m_s_per_rad, SwingExperimentName(e), J, b,
      elbow ? ", link 2 locked straight on link 1" : ""));
  Validate(u.rig, "the updated rig");
  return u;
}

}  // namespace cpdip
