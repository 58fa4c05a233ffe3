#include "cpdip/numerics/spectral.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <limits>

#include "cpdip/core/error.hpp"
#include "lapack.hpp"

// LAPACK (Debian's liblapack) rather than Eigen's dense solvers: the same
// well-kept routines the Riccati solvers' Schur forms come from, and nothing
// to instantiate (Eigen's EigenSolver, SelfAdjointEigenSolver and the real and
// complex JacobiSVD took 41 s to compile here, GCC 12 at -O3; this file 2 s).

namespace cpdip {
namespace {

int Dim(Eigen::Index n, const char* what) {
  if (n > std::numeric_limits<int>::max()) {
    throw InputError(fmt::format("{}: {} rows or columns is beyond LAPACK's int", what, n));
  }
  return static_cast<int>(n);
}

void Check(int info, const char* routine) {
  if (info != 0) {
    throw NumericalError(fmt::format("{} did not converge (info {})", routine, info));
  }
}

}  // namespace

Eigen::VectorXcd Eigenvalues(const Eigen::MatrixXd& A) {
  if (A.rows() != A.cols()) {
    throw InputError(fmt::format("eigenvalues of a {}x{} matrix: it must be square", A.rows(),
                                 A.cols()));
  }
  const int n = Dim(A.rows(), "eigenvalues");
  if (n == 0) return {};
  Eigen::MatrixXd a = A;
  Eigen::VectorXd wr(n), wi(n);
  const int one = 1, lwork = 4 * n;
  Eigen::VectorXd work(lwork);
  int info = 0;
  dgeev_("N", "N", &n, a.data(), &n, wr.data(), wi.data(), nullptr, &one, nullptr, &one,
         work.data(), &lwork, &info, 1, 1);
  Check(info, "the eigenvalue solver (dgeev)");
  Eigen::VectorXcd ev(n);
  for (int k = 0; k < n; ++k) ev[k] = {wr[k], wi[k]};
  return ev;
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
  if (S.rows() != S.cols() || S.rows() == 0) {
    throw InputError(fmt::format("the smallest eigenvalue of a {}x{} matrix: it must be square "
                                 "and not empty",
                                 S.rows(), S.cols()));
  }
  const int n = Dim(S.rows(), "symmetric eigenvalues");
  Eigen::MatrixXd a = S;
  Eigen::VectorXd w(n);
  const int lwork = std::max(1, 3 * n);
  Eigen::VectorXd work(lwork);
  int info = 0;
  dsyev_("N", "L", &n, a.data(), &n, w.data(), work.data(), &lwork, &info, 1, 1);
  Check(info, "the symmetric eigenvalue solver (dsyev)");
  return w[0];  // ascending
}

Eigen::VectorXd SingularValues(const Eigen::MatrixXd& M) {
  const int m = Dim(M.rows(), "singular values"), n = Dim(M.cols(), "singular values");
  const int k = std::min(m, n);
  if (k == 0) return {};
  Eigen::MatrixXd a = M;
  Eigen::VectorXd s(k);
  const int one = 1, lwork = std::max(3 * k + std::max(m, n), 5 * k);
  Eigen::VectorXd work(lwork);
  int info = 0;
  dgesvd_("N", "N", &m, &n, a.data(), &m, s.data(), nullptr, &one, nullptr, &one, work.data(),
          &lwork, &info, 1, 1);
  Check(info, "the singular value decomposition (dgesvd)");
  return s;  // descending
}

double PbhSmallestSingularValue(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                std::complex<double> lambda) {
  if (A.rows() != A.cols() || B.rows() != A.rows() || A.rows() == 0) {
    throw InputError(fmt::format("PBH test: A is {}x{} and B {}x{}; expected n x n and n x m",
                                 A.rows(), A.cols(), B.rows(), B.cols()));
  }
  const int m = Dim(A.rows(), "PBH test"), n = Dim(A.cols() + B.cols(), "PBH test");
  Eigen::MatrixXcd pbh(m, n);
  pbh << A.cast<std::complex<double>>() - lambda * Eigen::MatrixXcd::Identity(m, m),
      B.cast<std::complex<double>>();
  Eigen::VectorXd s(m), rwork(5 * m);
  const int one = 1, lwork = 2 * m + n;
  Eigen::VectorXcd work(lwork);
  int info = 0;
  zgesvd_("N", "N", &m, &n, pbh.data(), &m, s.data(), nullptr, &one, nullptr, &one, work.data(),
          &lwork, rwork.data(), &info, 1, 1);
  Check(info, "the singular value decomposition (zgesvd)");
  return s[m - 1];  // the smallest of the m (rows <= columns)
}

}  // namespace cpdip
