#pragma once
/// @file
/// From the paper's two locked-joint swings to the rig's link inertias and
/// joint frictions (docs/identification.md).
///
/// - Elbow locked, link 2 straight on link 1 (th2 = 0), both swing about the
///   bottom pivot: m = m1 + m2, m lc = m1 l1 + m2 (Lp1 + l2),
///   J1 = I1 + m1 l1^2 + I2 + m2 (Lp1 + l2)^2; the friction is the model's
///   D11: b1 with the physical friction model, b1 + b2 with the paper's eq 5
///   (which then gives b1 = b - link2.friction).
/// - Bottom link locked, link 2 swings about the elbow: m = m2, lc = l2,
///   J2 = I2 + m2 l2^2, and b2 is the elbow's friction (on th2d, the relative
///   rate, as the rig's physical friction model has it).
/// So the bottom-locked swing gives I2 and b2 alone; the elbow-locked one
/// gives I1 once I2 is known (from the rig, which an earlier bottom-locked
/// update may have set).

#include <array>
#include <string>
#include <string_view>

#include "cpdip/ident/pendulum_fit.hpp"
#include "cpdip/model/rig.hpp"

namespace cpdip {

enum class SwingExperiment {
  kElbowLocked,   ///< "elbow-locked": J1, b1
  kBottomLocked,  ///< "bottom-locked": J2, b2
};

/// "elbow-locked" or "bottom-locked"; InputError naming `what` otherwise.
SwingExperiment ParseSwingExperiment(std::string_view text, std::string_view what);
std::string_view SwingExperimentName(SwingExperiment e);

/// The paper's fits (Section 2.3): elbow-locked J1 = 0.022962 kg m^2,
/// b1 = 0.000565 N m s/rad; bottom-locked J2 = 0.002972, b2 = 0.000072.
struct SwingValues {
  double J, b;
};
SwingValues PaperSwingFit(SwingExperiment e);

/// The swinging body of an experiment, from the rig's geometry.
struct LockedPendulum {
  double mass_kg;                ///< m of eq 24
  double com_m;                  ///< lc of eq 24
  double known_J_kg_m2;          ///< the part of J the rig already fixes (all but the unknown I)
  double known_b_n_m_s_per_rad;  ///< the part of b the rig already fixes (eq 5's b2, or 0)
};
LockedPendulum LockedGeometry(const Rig& rig, SwingExperiment e);

/// Decoded counts per revolution of the encoder that reads the experiment's
/// swing: the bottom joint's (link 1) with the elbow locked, the elbow's
/// (link 2) with the bottom link locked.
std::int64_t ExperimentCountsPerRev(const Rig& rig, SwingExperiment e);

/// eq 24's m, lc and g for the experiment on this rig.
PendulumFitOptions ExperimentFitOptions(const Rig& rig, SwingExperiment e);

/// The paper's experiment as this rig would record it: the paper's J and b,
/// the rig's geometry and encoder, Fig 7's link noise (variance 1e-5 rad^2),
/// released at rest from 90 deg 13 ms before the logger's first sample, 20 s
/// at 1 kHz.
SwingSynthesis PaperSwingSynthesis(const Rig& rig, SwingExperiment e, std::uint64_t seed);

/// The rig with the geometry that makes the paper's identified inertias hold
/// about their pivots (rigs/identified.toml; docs/rig-files.md): the printed
/// masses and centres of mass kept, I2 = J2 - m2 l2^2, I1 = 0 (eq 7's point
/// mass), and Lp1 from J1 = m1 l1^2 + I1 + m2 (Lp1 + l2)^2 + I2. InputError
/// when the rig's masses cannot give J1, J2 (I2 < 0, or Lp1 < l1).
Rig IdentifiedRig(const Rig& rig);

/// What an update did.
struct RigUpdate {
  Rig rig;
  double inertia_kg_m2;           ///< the link's new I about its centre of mass
  double friction_n_m_s_per_rad;  ///< the joint's new b
  std::string note;               ///< what the update assumed or clamped (see below)
};

/// The rig with the experiment's link inertia and joint friction set from
/// the fit's J, b and their 95% intervals. If J is below known_J_kg_m2 but its
/// interval reaches it, I is set to 0 with a note; if the whole interval lies
/// below, the geometry cannot produce the swing and InputError says so, with
/// the link-1 length that would (elbow-locked) or the centre of mass
/// (bottom-locked). The same for b against known_b_n_m_s_per_rad. The
/// elbow-locked update uses the rig's link2.inertia (and, for eq 5, its
/// link2.friction), so update with the bottom-locked swing first; the note
/// says which values it took.
RigUpdate ApplySwingFit(const Rig& rig, SwingExperiment e, const PendulumFit& fit);

}  // namespace cpdip
