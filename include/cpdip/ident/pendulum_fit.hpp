#pragma once
/// @file
/// Identification of a link's inertia and joint friction from a free swing
/// (the paper's eq 24): J thdd + m g lc sin th = -b thd, fitted to a recorded
/// swing by Nelder-Mead simplex search (NLopt), as the paper did in MATLAB.
///
/// Conventions: th is the swinging body's angle from hanging straight down
/// (rad, either sense), J its moment of inertia about the pivot (kg m^2), b
/// the pivot's viscous friction (N m s/rad), m the swinging mass (kg) and lc
/// the pivot-to-centre-of-mass distance (m). Only k = m g lc / J and
/// beta = b / J shape the motion, so m, g and lc must be known to give J, b.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace cpdip {

/// A recorded swing, uniformly sampled: theta[i] (rad) at t0 + i * period.
struct SwingRecord {
  double t0_s = 0.0;
  double period_s = 0.0;
  std::vector<double> theta_rad;
  std::string source;  ///< where it came from, for messages
};

inline constexpr std::size_t kMinSwingSamples = 50;
inline constexpr std::size_t kMaxSwingSamples = 1'000'000;   ///< bounds the fit's memory (~0.2 GB)
inline constexpr double kMaxSwingAngle = 6.283185307179586;  ///< |theta| from hanging, rad

/// Refuses (InputError naming the source and the sample, counted from 1)
/// records the fit cannot use: fewer than kMinSwingSamples or more than
/// kMaxSwingSamples samples, a sample period outside [1 us, 10 s], a start
/// time beyond 1e9 s, angles that are not finite or beyond kMaxSwingAngle,
/// jumps of more than pi between samples (a wrapped angle), or a swing that
/// does not pass through hanging (theta = 0) at least three times (one full
/// swing, needed for the frequency-based first guess).
void CheckSwingRecord(const SwingRecord& record);

/// What eq 24 needs besides the record.
struct PendulumFitOptions {
  double mass_kg = 0.0;  ///< m, > 0
  double com_m = 0.0;    ///< lc, > 0
  double gravity_m_per_s2 = 9.80665;
  /// Starts of the coarse stage: the frequency-based guess and this many
  /// guesses on either side, spaced by a fraction of a cycle over the record.
  int extra_starts = 1;
  long max_evaluations = 20000;  ///< per stage, a guard against a fit that never settles
};

/// The result. Intervals are 95% and approximate: linearised at the optimum,
/// from the residual variance and the sensitivity of the simulated angle to
/// each parameter (normal quantile 1.96; records have thousands of samples).
struct PendulumFit {
  double J = 0.0;                        ///< kg m^2, about the pivot
  double b = 0.0;                        ///< N m s/rad
  double theta0_rad = 0.0;               ///< the angle at the record's first sample
  double omega0_rad_s = 0.0;             ///< the rate at the record's first sample
  double offset_rad = 0.0;               ///< the record's zero error: measured = true + offset
  std::array<double, 2> J_ci{}, b_ci{};  ///< 95% intervals
  std::array<double, 2> theta0_ci{}, omega0_ci{}, offset_ci{};
  double rms_residual_rad = 0.0;         ///< RMS of measured minus simulated angle
  long iterations = 0;                   ///< objective evaluations, all stages
  bool converged = true;                 ///< false: a stage stopped at max_evaluations
  double natural_frequency_rad_s = 0.0;  ///< sqrt(m g lc / J)
  double decay_rate_per_s = 0.0;         ///< b / J
  double guess_frequency_rad_s = 0.0;    ///< the frequency-based first guess
  double guess_decay_rate_per_s = 0.0;
  std::size_t samples = 0;
  int substeps = 1;  ///< RK4 steps per sample in the fit's simulation
};

/// Fits eq 24 to the record. The simulation is RK4 on (sin th, cos th, thd),
/// in which eq 24 needs no trigonometry, with enough sub-steps per sample
/// that w h <= 0.01; the error measure is the chord between measured and
/// simulated angle, 2 |sin(e/2)|, which equals |e| to within e^2/24 relative
/// (1e-6 at e = 5 mrad) and stays bounded for a wildly wrong first guess.
/// Besides J, b and the state at the first sample, the fit estimates the
/// record's angle offset (an encoder zeroed a count or a degree away from
/// hanging, or a floor-quantising encoder's half-count bias). Left out, it
/// biases b: offsets of -0.8 and +2 mrad moved b by +1.5e-4 and -2.4e-4
/// relative on the paper's elbow-locked swing, beyond its 95% interval. A coarse stage on a
/// decimated record from several starts, then the best one polished on the whole record. Throws
/// InputError for a record or options it cannot use, NumericalError if the fit does not give a
/// finite result.
PendulumFit FitPendulum(const SwingRecord& record, const PendulumFitOptions& options);

/// theta(t) of eq 24 from (theta0, omega0) at the record's sampling, with the
/// fit's own simulation (for plots, residuals and tests).
std::vector<double> SimulateSwing(double k_per_s2, double beta_per_s, double theta0_rad,
                                  double omega0_rad_s, double period_s, std::size_t samples,
                                  int substeps);

/// The fitted model's reading at every sample of the record (simulated angle
/// plus the fitted offset), for residuals and plots.
std::vector<double> FittedSwing(const PendulumFit& fit, const SwingRecord& record,
                                const PendulumFitOptions& options);

/// A synthetic swing: eq 24 integrated by adaptive Dormand-Prince (rtol
/// 1e-12, a different integrator and form than the fit's), released at rest
/// from `release_rad` at t = -record_delay_s, sampled from t = 0 and read by
/// the simulator's sensor model (plant/sensors.hpp): if counts_per_rev > 0,
/// quantised by an encoder (whole counts: floor), then Gaussian noise (seeded,
/// repeatable) added to the reading, as the paper added it to the measured
/// signals.
struct SwingSynthesis {
  double J = 0.0, b = 0.0, mass_kg = 0.0, com_m = 0.0;
  double gravity_m_per_s2 = 9.80665;
  double release_rad = 1.5707963267948966;  ///< 90 deg, as the paper released
  double record_delay_s = 0.0;
  double duration_s = 20.0;
  double rate_hz = 1000.0;
  std::int64_t counts_per_rev = 0;  ///< 0: no quantisation
  double noise_std_rad = 0.0;
  std::uint64_t seed = 1;
};
SwingRecord SynthesizeSwing(const SwingSynthesis& s);

}  // namespace cpdip
