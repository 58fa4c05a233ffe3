#include "cpdip/numerics/spectral.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>

#include "cpdip/core/error.hpp"

namespace cpdip {

Eigen::VectorXcd Eigenvalues(const Eigen::MatrixXd& A) {
  const Eigen::EigenSolver<Eigen::MatrixXd> solver(A, false);
  if (solver.info() != Eigen::Success) {
    throw NumericalError("the eigenvalue solver did not converge");
  }
  return solver.eigenvalues();
}

std::vector<std::complex<double>> SortedEigenvalues(const Eigen::MatrixXd& A) {
  const Eigen::VectorXcd ev = Eigenvalues(A);
  std::vector<std::complex<double>> eig(ev.begin(), ev.end());
  std::sort(eig.begin(), eig.end(), [](const auto& x, const auto& y) {
    if (x.real() != y.real()) return x.real() > y.real();
    return x.imag() > y.imag();
  });
  return eig;
}

double SmallestSymmetricEigenvalue(const Eigen::MatrixXd& S) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(S, Eigen::EigenvaluesOnly);
  if (solver.info() != Eigen::Success) {
    throw NumericalError("the symmetric eigenvalue solver did not converge");
  }
  return solver.eigenvalues().minCoeff();
}

Eigen::VectorXd SingularValues(const Eigen::MatrixXd& M) {
  return Eigen::JacobiSVD<Eigen::MatrixXd>(M).singularValues();
}

double PbhSmallestSingularValue(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                std::complex<double> lambda) {
  const Eigen::Index n = A.rows();
  Eigen::MatrixXcd pbh(n, n + B.cols());
  pbh << A.cast<std::complex<double>>() - lambda * Eigen::MatrixXcd::Identity(n, n),
      B.cast<std::complex<double>>();
  return Eigen::JacobiSVD<Eigen::MatrixXcd>(pbh).singularValues()[n - 1];
}

}  // namespace cpdip
