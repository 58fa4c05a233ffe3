#pragma once
/// @file
/// Algebraic Riccati equations, continuous (CARE) and discrete (DARE).
///
/// CARE: \f$A^T P + P A - P B R^{-1} B^T P + Q = 0\f$ (the equation eq 27 of
/// the paper means; docs/paper.md erratum 6).
/// DARE: \f$A^T P A - P - A^T P B (R + B^T P B)^{-1} B^T P A + Q = 0\f$.
/// Both return the stabilising solution P = P^T >= 0.
///
/// Method (LAPACK, Debian's liblapack): the CARE's Hamiltonian
/// \f$H = \begin{bmatrix} A & -G \\ -Q & -A^T\end{bmatrix}\f$, G = B R^-1 B^T,
/// is balanced by a diagonal similarity (dgebal), reduced to ordered real
/// Schur form with the stable eigenvalues first (dgees), and \f$P = U_{21}
/// U_{11}^{-1}\f$ from the stable invariant subspace; the DARE's symplectic
/// pencil \f$\begin{bmatrix} A & 0 \\ -Q & I\end{bmatrix} - \lambda
/// \begin{bmatrix} I & G \\ 0 & A^T\end{bmatrix}\f$ goes through the ordered
/// generalised Schur form (dgges) instead, which needs no inverse of A. When
/// the Schur solution's relative residual exceeds 100 eps, one Newton step
/// corrects P: \f$A_c^T \Delta + \Delta A_c = -\mathcal R(P)\f$
/// (Bartels-Stewart, dtrsyl) for the CARE, the Stein equation \f$A_c^T \Delta
/// A_c - \Delta = -\mathcal R(P)\f$ for the DARE, with \f$A_c\f$ the closed loop.
///
/// The relative residual reported is \f$\|\mathcal R(P)\|_F\f$ divided by the
/// sum of the Frobenius norms of the equation's terms.
///
/// The PBH stabilisability test runs only when the Schur solution breaks down
/// (too few stable eigenvalues, or a singular U11), to name the cause.
///
/// Refusals (RiccatiError, an InputError, with the cause named): mismatched
/// sizes, non-finite entries, Q or R not symmetric, R not positive definite, Q
/// not positive semi-definite, (A, B) not stabilisable (a mode with Re >= 0,
/// resp. |z| >= 1, that B cannot reach), a Hamiltonian (pencil) with
/// eigenvalues on the imaginary axis (unit circle).

#include <Eigen/Core>

#include "cpdip/core/error.hpp"

namespace cpdip {

/// A Riccati problem the solvers refuse, with the reason.
class RiccatiError : public InputError {
 public:
  using InputError::InputError;
};

struct RiccatiOptions {
  bool balance = true;  ///< CARE: diagonal balancing of H before the Schur form
  bool refine = true;   ///< allow one Newton step (taken when the residual > 100 eps)
};

struct RiccatiSolution {
  Eigen::MatrixXd P;                     ///< the stabilising solution, symmetric
  double residual = 0.0;                 ///< ||R(P)||_F
  double relative_residual = 0.0;        ///< ||R(P)||_F / sum of the terms' norms
  double schur_relative_residual = 0.0;  ///< the same before the Newton step
};

RiccatiSolution SolveCare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                          const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                          const RiccatiOptions& options = {});

RiccatiSolution SolveDare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                          const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                          const RiccatiOptions& options = {});

/// The CARE residual A^T P + P A - P B R^-1 B^T P + Q and its relative size.
double CareRelativeResidual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                            const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                            const Eigen::MatrixXd& P, Eigen::MatrixXd* residual = nullptr);
/// The DARE residual and its relative size.
double DareRelativeResidual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                            const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                            const Eigen::MatrixXd& P, Eigen::MatrixXd* residual = nullptr);

/// Solves the continuous Lyapunov equation A^T X + X A + C = 0 (C symmetric)
/// by Bartels-Stewart (dgees, dtrsyl). Throws RiccatiError when A and -A
/// share an eigenvalue (no unique solution).
Eigen::MatrixXd SolveLyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C);

/// Solves the Stein (discrete Lyapunov) equation A^T X A - X + C = 0 by the
/// Kronecker product, an n^2 x n^2 LU: meant for the small n of this project.
Eigen::MatrixXd SolveStein(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C);

}  // namespace cpdip
