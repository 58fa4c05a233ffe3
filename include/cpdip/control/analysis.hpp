#pragma once
/// @file
/// Analysis of a state-feedback design u = -K x: controllability, closed-loop
/// poles with damping and natural frequency, cost-to-go, and the gain and
/// phase margins of the loop broken at the plant input.
///
/// The loop transfer function at the plant input is
/// \f$L(s) = K (sI - A)^{-1} B\f$ (continuous) or \f$L(z) = K (zI - \Phi)^{-1}
/// \Gamma\f$ at \f$z = e^{j\omega T_s}\f$ (discrete); the closed loop is stable
/// when 1 + L has no zeros in the right half plane (outside the unit circle).
/// A gain margin is the factor k by which the loop gain can change before the
/// closed loop loses stability: \f$k = 1/|L(j\omega_p)|\f$ at each frequency
/// where L crosses the negative real axis; the upper margin is the smallest k
/// above 1 (none: unbounded, as LQR guarantees), the lower the largest below 1
/// (an open-loop unstable plant needs at least that much gain). The phase
/// margin is \f$180^\circ + \arg L(j\omega_c)\f$ at the gain crossovers
/// \f$|L(j\omega_c)| = 1\f$, the smallest over all of them.

#include <Eigen/Core>
#include <complex>
#include <optional>
#include <vector>

namespace cpdip {

struct ControllabilityReport {
  int rank = 0;                     ///< numerical rank of [B, AB, ..., A^{n-1} B]
  Eigen::VectorXd singular_values;  ///< of the controllability matrix, descending
  double condition = 0.0;           ///< largest / smallest singular value (inf if rank < n)
  /// smallest over the eigenvalues lambda of A of sigma_min([A - lambda I, B]):
  /// the PBH distance, scale-aware where the matrix's condition is not
  double pbh_min = 0.0;
};
ControllabilityReport Controllability(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B);

struct Pole {
  std::complex<double> value;      ///< s (continuous) or z (discrete)
  double damping = 0.0;            ///< zeta = -Re(s)/|s| (of s = ln(z)/Ts in discrete time)
  double natural_frequency = 0.0;  ///< |s|, rad/s
};
/// Eigenvalues of A - B K, sorted by real part (largest first). With
/// `period_s` > 0 the system is discrete and damping and frequency refer to
/// the equivalent s = ln(z) / Ts.
std::vector<Pole> ClosedLoopPoles(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                  const Eigen::MatrixXd& K, double period_s = 0.0);

struct Margins {
  bool closed_loop_stable = false;
  std::optional<double> gain_upper;            ///< factor > 1; empty: unbounded
  std::optional<double> gain_lower;            ///< factor < 1; empty: none (gain can drop to 0)
  std::optional<double> phase_deg;             ///< smallest phase margin; empty: no gain crossover
  std::optional<double> gain_crossover_rad_s;  ///< where the phase margin is taken
  std::vector<double> phase_crossovers_rad_s;  ///< where L crosses the negative real axis
  double min_return_difference = 0.0;          ///< min over the grid of |1 + L|; LQR: >= 1
};
/// Margins of the loop broken at the (single) plant input. Continuous when
/// `period_s` is 0, else A, B are the sampled plant (Phi, Gamma) at that period.
/// Throws InputError when B has more than one column.
Margins LoopMargins(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& K,
                    double period_s = 0.0);

/// The cost matrix of a given stabilising K: the solution of
/// (A - BK)^T P + P (A - BK) + Q + K^T R K = 0 (continuous), or of the Stein
/// equation (discrete, `period_s` > 0, A and B sampled). Empty when the closed
/// loop is not stable (the cost is infinite).
std::optional<Eigen::MatrixXd> CostMatrixOfGain(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                                const Eigen::MatrixXd& K, const Eigen::MatrixXd& Q,
                                                const Eigen::MatrixXd& R, double period_s = 0.0);

}  // namespace cpdip
