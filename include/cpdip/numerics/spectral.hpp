#pragma once
/// @file
/// The dense spectral computations the analysis, the Riccati solvers and the
/// program share: eigenvalues of a general matrix, the smallest eigenvalue of
/// a symmetric one, singular values, and the PBH rank test's smallest
/// singular value. By LAPACK (dgeev, dsyev, dgesvd, zgesvd), as the Riccati
/// solvers' Schur forms: each user of Eigen's dense solvers in its own file
/// had cost half a minute of compiling.

#include <Eigen/Core>
#include <complex>
#include <vector>

namespace cpdip {

/// The eigenvalues of the square matrix A, in the solver's order.
/// NumericalError when the solver does not converge.
Eigen::VectorXcd Eigenvalues(const Eigen::MatrixXd& A);

/// The same, largest real part first (then the larger imaginary part), as the
/// program's tables and JSON list them.
std::vector<std::complex<double>> SortedEigenvalues(const Eigen::MatrixXd& A);

/// The smallest eigenvalue of the symmetric matrix S (its lower triangle is
/// read). NumericalError when the solver does not converge.
double SmallestSymmetricEigenvalue(const Eigen::MatrixXd& S);

/// The singular values of M, largest first.
Eigen::VectorXd SingularValues(const Eigen::MatrixXd& M);

/// The PBH test's measure for the mode lambda of A: the smallest singular
/// value of [A - lambda I, B] (zero when B cannot reach the mode).
double PbhSmallestSingularValue(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                std::complex<double> lambda);

}  // namespace cpdip
