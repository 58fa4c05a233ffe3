#include "cpdip/numerics/riccati.hpp"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <vector>

#include "cpdip/numerics/spectral.hpp"
#include "lapack.hpp"

namespace cpdip {
namespace {

using Eigen::MatrixXd;
constexpr double kEps = std::numeric_limits<double>::epsilon();
// the Newton step pays only where the Schur solution left more than round-off
constexpr double kRefineAbove = 100 * kEps;

int StableContinuous(const double* wr, const double* /*wi*/) { return *wr < 0.0 ? 1 : 0; }
int InsideUnitCircle(const double* ar, const double* ai, const double* beta) {
  return std::hypot(*ar, *ai) < std::abs(*beta) ? 1 : 0;
}

std::string Complex(std::complex<double> z) {
  if (z.imag() == 0.0) return fmt::format("{:.6g}", z.real());
  return fmt::format("{:.6g} {} {:.6g}i", z.real(), z.imag() < 0 ? '-' : '+', std::abs(z.imag()));
}

// sizes, finiteness, symmetry and definiteness; returns Q and R symmetrised
void CheckProblem(const MatrixXd& A, const MatrixXd& B, MatrixXd& Q, MatrixXd& R,
                  std::string_view what) {
  const auto n = A.rows(), m = B.cols();
  if (A.cols() != n || B.rows() != n || Q.rows() != n || Q.cols() != n || R.rows() != m ||
      R.cols() != m || n == 0 || m == 0) {
    throw RiccatiError(fmt::format(
        "{}: mismatched sizes: A is {}x{}, B {}x{}, Q {}x{}, R {}x{}; expected A n x n, B n x m, "
        "Q n x n, R m x m with n, m >= 1",
        what, A.rows(), A.cols(), B.rows(), B.cols(), Q.rows(), Q.cols(), R.rows(), R.cols()));
  }
  if (!A.allFinite() || !B.allFinite() || !Q.allFinite() || !R.allFinite()) {
    throw RiccatiError(fmt::format("{}: A, B, Q and R must have finite entries", what));
  }
  const auto symmetric = [&](MatrixXd& s, const char* name) {
    const double asym = (s - s.transpose()).cwiseAbs().maxCoeff();
    if (asym > 1e-12 * std::max(1.0, s.cwiseAbs().maxCoeff())) {
      throw RiccatiError(fmt::format("{}: {} is not symmetric (largest |{}_ij - {}_ji| = {:.3g})",
                                     what, name, name, name, asym));
    }
    s = 0.5 * (s + s.transpose());
  };
  symmetric(Q, "Q");
  symmetric(R, "R");
  const double r_min = SmallestSymmetricEigenvalue(R);
  if (!(r_min > 0.0) || R.llt().info() != Eigen::Success) {
    throw RiccatiError(fmt::format(
        "{}: R is not positive definite (smallest eigenvalue {:.6g}); every input needs a "
        "positive weight",
        what, r_min));
  }
  const double q_min = SmallestSymmetricEigenvalue(Q);
  if (q_min < -1e-12 * std::max(1.0, Q.cwiseAbs().maxCoeff())) {
    throw RiccatiError(fmt::format(
        "{}: Q is not positive semi-definite (smallest eigenvalue {:.6g}); state weights must be "
        ">= 0",
        what, q_min));
  }
}

// PBH test on the modes that need moving: Re(lambda) >= 0 (continuous) or
// |lambda| >= 1 (discrete); B must reach each of them
void CheckStabilisable(const MatrixXd& A, const MatrixXd& B, bool discrete, std::string_view what) {
  const auto n = A.rows();
  const Eigen::VectorXcd eig = Eigenvalues(A);
  const double scale = std::max(1.0, std::max(A.norm(), B.norm()));
  for (Eigen::Index k = 0; k < n; ++k) {
    const std::complex<double> lambda = eig[k];
    const bool needs_moving =
        discrete ? std::abs(lambda) >= 1.0 - 1e-10 : lambda.real() >= -1e-10 * scale;
    if (!needs_moving) continue;
    const double smin = PbhSmallestSingularValue(A, B, lambda);
    if (smin <= 1e-10 * scale) {
      throw RiccatiError(fmt::format(
          "{}: (A, B) is not stabilisable: the mode lambda = {} of A ({}) cannot be moved by the "
          "input (PBH: smallest singular value of [A - lambda I, B] is {:.3g})",
          what, Complex(lambda), discrete ? "|lambda| >= 1" : "Re >= 0", smin));
    }
  }
}

// P = X21 X11^-1 from the 2n x 2n basis whose first n columns span the stable
// subspace; a singular X11 means a mode that must be stabilised is out of B's
// reach (named by the PBH test) or a problem too ill-conditioned to solve
MatrixXd SubspaceToSolution(const MatrixXd& basis, const MatrixXd& A, const MatrixXd& B,
                            bool discrete) {
  const auto n = A.rows();
  const MatrixXd x11 = basis.topLeftCorner(n, n), x21 = basis.bottomLeftCorner(n, n);
  const Eigen::PartialPivLU<MatrixXd> lu(x11.transpose());
  const char* what = discrete ? "DARE" : "CARE";
  if (!(lu.rcond() > 1e3 * kEps)) {
    CheckStabilisable(A, B, discrete, what);
    throw RiccatiError(fmt::format(
        "{}: the stable {} subspace is not a graph (rcond({}11) = {:.3g}): no stabilising "
        "solution, or too ill-conditioned to compute",
        what, discrete ? "deflating" : "invariant", discrete ? "Z" : "U", lu.rcond()));
  }
  const MatrixXd p = lu.solve(x21.transpose()).transpose();
  return 0.5 * (p + p.transpose());
}

}  // namespace

double CareRelativeResidual(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q,
                            const MatrixXd& R, const MatrixXd& P, MatrixXd* residual) {
  const MatrixXd atp = A.transpose() * P;
  const MatrixXd pb = P * B;
  const MatrixXd pgp = pb * R.llt().solve(pb.transpose());
  const MatrixXd res = atp + atp.transpose() - pgp + Q;
  if (residual) *residual = res;
  const double terms = 2.0 * atp.norm() + pgp.norm() + Q.norm();
  return terms > 0.0 ? res.norm() / terms : res.norm();
}

double DareRelativeResidual(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q,
                            const MatrixXd& R, const MatrixXd& P, MatrixXd* residual) {
  const MatrixXd atpa = A.transpose() * P * A;
  const MatrixXd btpa = B.transpose() * P * A;
  const MatrixXd s = R + B.transpose() * P * B;
  const MatrixXd corr = btpa.transpose() * s.llt().solve(btpa);
  const MatrixXd res = atpa - P - corr + Q;
  if (residual) *residual = res;
  const double terms = atpa.norm() + P.norm() + corr.norm() + Q.norm();
  return terms > 0.0 ? res.norm() / terms : res.norm();
}

MatrixXd SolveStein(const MatrixXd& ac, const MatrixXd& c) {
  const auto n = ac.rows();
  const MatrixXd act = ac.transpose();
  MatrixXd kron(n * n, n * n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) kron.block(i * n, j * n, n, n) = act(i, j) * act;
  }
  kron -= MatrixXd::Identity(n * n, n * n);
  const Eigen::VectorXd x =
      kron.partialPivLu().solve(-Eigen::Map<const Eigen::VectorXd>(c.data(), n * n));
  MatrixXd out = Eigen::Map<const MatrixXd>(x.data(), n, n);
  return 0.5 * (out + out.transpose());
}

MatrixXd SolveLyapunov(const MatrixXd& A, const MatrixXd& C) {
  const int n = static_cast<int>(A.rows());
  MatrixXd t = A;
  MatrixXd u(n, n);
  std::vector<double> wr(n), wi(n), work(std::max(1, 8 * n));
  const int lwork = static_cast<int>(work.size());
  int sdim = 0, info = 0;
  dgees_("V", "N", nullptr, &n, t.data(), &n, &sdim, wr.data(), wi.data(), u.data(), &n,
         work.data(), &lwork, nullptr, &info, 1, 1);
  if (info != 0)
    throw RiccatiError(fmt::format("Lyapunov: the Schur form failed (dgees info {})", info));
  // A = U T U^T: T^T Y + Y T = -U^T C U with X = U Y U^T
  MatrixXd y = -(u.transpose() * C * u);
  double scale = 1.0;
  const int isgn = 1;
  dtrsyl_("T", "N", &isgn, &n, &n, t.data(), &n, t.data(), &n, y.data(), &n, &scale, &info, 1, 1);
  if (info < 0 || !y.allFinite()) {
    throw RiccatiError("Lyapunov: A and -A share an eigenvalue; the solution is not unique");
  }
  MatrixXd x = u * (y / scale) * u.transpose();
  return 0.5 * (x + x.transpose());
}

namespace {

// The solution from the Schur step's P: its relative residual
// (`residual(P, &R(P))`), one Newton step `P + newton(P, R(P))` when `refine`
// and the residual is above round-off (kept only if it lowers the residual),
// and a refusal of a non-finite P (`not_finite` says which block was singular).
template <typename Residual, typename Newton>
RiccatiSolution Refined(MatrixXd p, bool refine, const Residual& residual, const Newton& newton,
                        const char* not_finite) {
  RiccatiSolution sol;
  MatrixXd res;
  sol.schur_relative_residual = residual(p, &res);
  sol.relative_residual = sol.schur_relative_residual;
  if (refine && p.allFinite() && sol.schur_relative_residual > kRefineAbove) {
    const MatrixXd p1 = p + newton(p, res);
    MatrixXd res1;
    const double rel1 = residual(p1, &res1);
    if (p1.allFinite() && rel1 <= sol.schur_relative_residual) {
      p = p1;
      res = res1;
      sol.relative_residual = rel1;
    }
  }
  if (!p.allFinite()) {
    throw RiccatiError(fmt::format("{}: the problem is too ill-conditioned to solve", not_finite));
  }
  sol.P = p;
  sol.residual = res.norm();
  return sol;
}

}  // namespace

RiccatiSolution SolveCare(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q_in,
                          const MatrixXd& R_in, const RiccatiOptions& options) {
  MatrixXd Q = Q_in, R = R_in;
  CheckProblem(A, B, Q, R, "CARE");
  const int n = static_cast<int>(A.rows()), n2 = 2 * n;

  // the Hamiltonian H = [A, -G; -Q, -A^T]
  const MatrixXd g = B * R.llt().solve(B.transpose());
  MatrixXd h(n2, n2);
  h << A, -g, -Q, -A.transpose();
  const double h_norm = h.cwiseAbs().maxCoeff();

  // balance: H_b = D^-1 H D (scaling only, no permutation)
  std::vector<double> d(n2, 1.0);
  int info = 0;
  if (options.balance) {
    int ilo = 0, ihi = 0;
    dgebal_("S", &n2, h.data(), &n2, &ilo, &ihi, d.data(), &info, 1);
    if (info != 0) throw RiccatiError(fmt::format("CARE: balancing failed (dgebal info {})", info));
  }

  // ordered real Schur form, stable eigenvalues first
  MatrixXd u(n2, n2);
  std::vector<double> wr(n2), wi(n2), work(16 * n2);
  std::vector<int> bwork(n2);
  const int lwork = static_cast<int>(work.size());
  int sdim = 0;
  dgees_("V", "S", &StableContinuous, &n2, h.data(), &n2, &sdim, wr.data(), wi.data(), u.data(),
         &n2, work.data(), &lwork, bwork.data(), &info, 1, 1);
  if (info != 0 && info != n2 + 2) {
    throw RiccatiError(fmt::format("CARE: the Schur form failed (dgees info {})", info));
  }
  double closest = std::numeric_limits<double>::infinity();
  std::complex<double> on_axis;
  for (int k = 0; k < n2; ++k) {
    if (std::abs(wr[k]) < closest) {
      closest = std::abs(wr[k]);
      on_axis = {wr[k], wi[k]};
    }
  }
  if (sdim != n || closest <= 1e3 * kEps * std::max(1.0, h_norm)) {
    CheckStabilisable(A, B, false, "CARE");  // the more specific cause, if it is the one
    throw RiccatiError(fmt::format(
        "CARE: the Hamiltonian has eigenvalues on the imaginary axis (lambda = {}): some mode "
        "of A on the imaginary axis is not seen by Q (the pair (Q, A) is not detectable), so no "
        "stabilising solution exists",
        Complex(on_axis)));
  }

  // undo the balancing on the stable subspace's basis, then P = U21 U11^-1
  for (int i = 0; i < n2; ++i) u.row(i) *= d[i];
  const MatrixXd p = SubspaceToSolution(u, A, B, false);
  return Refined(
      p, options.refine,
      [&](const MatrixXd& x, MatrixXd* res) { return CareRelativeResidual(A, B, Q, R, x, res); },
      // Newton: (A - G P)^T D + D (A - G P) = -R(P)
      [&](const MatrixXd& x, const MatrixXd& res) { return SolveLyapunov(A - g * x, res); },
      "CARE: the solution is not finite (U11 singular)");
}

namespace {

RiccatiSolution SolveDareUnscaled(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q_in,
                                  const MatrixXd& R_in, const RiccatiOptions& options);

}  // namespace

RiccatiSolution SolveDare(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q_in,
                          const MatrixXd& R_in, const RiccatiOptions& options) {
  MatrixXd Q = Q_in, R = R_in;
  CheckProblem(A, B, Q, R, "DARE");
  // The pencil holds Q beside G = B R^-1 B^T. When the two differ in size by
  // more than 2^20 (a Kalman filter's dual problem: W of 1e-13 beside V^-1
  // of 1e6), the generalised Schur form loses the small one, so Q and R are
  // scaled together by the power of two s that brings them level: exact, and
  // P(s Q, s R) = s P(Q, R). Problems within the range (every LQR design
  // here) are solved as given.
  const double q = Q.norm(), g = (B * R.llt().solve(B.transpose())).norm();
  if (q > 0.0 && g > 0.0 && std::isfinite(q) && std::isfinite(g)) {
    const int e = static_cast<int>(std::lround(0.5 * std::log2(g / q)));
    if (std::abs(e) > 10) {
      const double scale = std::ldexp(1.0, e);
      RiccatiSolution sol = SolveDareUnscaled(A, B, scale * Q, scale * R, options);
      sol.P /= scale;
      sol.residual /= scale;
      return sol;
    }
  }
  return SolveDareUnscaled(A, B, Q, R, options);
}

namespace {

RiccatiSolution SolveDareUnscaled(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q_in,
                                  const MatrixXd& R_in, const RiccatiOptions& options) {
  MatrixXd Q = Q_in, R = R_in;
  const int n = static_cast<int>(A.rows()), n2 = 2 * n;
  const MatrixXd g = B * R.llt().solve(B.transpose());
  // the symplectic pencil L - lambda M
  MatrixXd l = MatrixXd::Zero(n2, n2), m = MatrixXd::Zero(n2, n2);
  l << A, MatrixXd::Zero(n, n), -Q, MatrixXd::Identity(n, n);
  m << MatrixXd::Identity(n, n), g, MatrixXd::Zero(n, n), A.transpose();
  MatrixXd vsl(n2, n2), vsr(n2, n2);
  std::vector<double> ar(n2), ai(n2), beta(n2), work(16 * n2 + 16);
  std::vector<int> bwork(n2);
  const int lwork = static_cast<int>(work.size());
  int sdim = 0, info = 0;
  dgges_("N", "V", "S", &InsideUnitCircle, &n2, l.data(), &n2, m.data(), &n2, &sdim, ar.data(),
         ai.data(), beta.data(), vsl.data(), &n2, vsr.data(), &n2, work.data(), &lwork,
         bwork.data(), &info, 1, 1, 1);
  if (info != 0 && info != n2 + 2) {
    throw RiccatiError(
        fmt::format("DARE: the generalised Schur form failed (dgges info {})", info));
  }
  double closest = std::numeric_limits<double>::infinity();
  std::complex<double> on_circle;
  for (int k = 0; k < n2; ++k) {
    if (beta[k] == 0.0) continue;  // an infinite eigenvalue (A singular) is fine
    const std::complex<double> z(ar[k] / beta[k], ai[k] / beta[k]);
    if (std::abs(std::abs(z) - 1.0) < closest) {
      closest = std::abs(std::abs(z) - 1.0);
      on_circle = z;
    }
  }
  if (sdim != n || closest <= 1e3 * kEps) {
    CheckStabilisable(A, B, true, "DARE");
    throw RiccatiError(fmt::format(
        "DARE: the symplectic pencil has eigenvalues on the unit circle (z = {}): some mode of A "
        "on the unit circle is not seen by Q (the pair (Q, A) is not detectable), so no "
        "stabilising solution exists",
        Complex(on_circle)));
  }
  const MatrixXd p = SubspaceToSolution(vsr, A, B, true);
  return Refined(
      p, options.refine && n <= 20,
      [&](const MatrixXd& x, MatrixXd* res) { return DareRelativeResidual(A, B, Q, R, x, res); },
      // Newton: Ac^T D Ac - D + R(P) = 0 with Ac = A - B (R + B^T P B)^-1 B^T P A
      [&](const MatrixXd& x, const MatrixXd& res) {
        const MatrixXd k = (R + B.transpose() * x * B).llt().solve(B.transpose() * x * A);
        return SolveStein(A - B * k, res);
      },
      "DARE: the solution is not finite (Z11 singular)");
}

}  // namespace

}  // namespace cpdip
