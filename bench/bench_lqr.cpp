// BM_Care: the 6x6 CPDIP CARE plus K, against SLICOT's SB02OD called
// directly on the same problem in the same run (issue 4: at least 2x faster,
// with a relative residual of at most 1e-12).
#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>
#include <vector>

#include "cpdip/control/lqr.hpp"
#include "cpdip/model/euler_lagrange.hpp"

extern "C" void sb02od_(const char* dico, const char* jobb, const char* fact, const char* uplo,
                        const char* jobl, const char* sort, const int* n, const int* m,
                        const int* p, const double* a, const int* lda, const double* b,
                        const int* ldb, const double* q, const int* ldq, const double* r,
                        const int* ldr, const double* l, const int* ldl, double* rcond, double* x,
                        const int* ldx, double* alfar, double* alfai, double* beta, double* s,
                        const int* lds, double* t, const int* ldt, double* u, const int* ldu,
                        const double* tol, int* iwork, double* dwork, const int* ldwork, int* bwork,
                        int* info, std::size_t, std::size_t, std::size_t, std::size_t, std::size_t,
                        std::size_t);

namespace {

struct Problem {
  Eigen::MatrixXd A, B, Q, R;
};

Problem CpdipProblem() {
  const cpdip::EulerLagrangeModel model(cpdip::DefaultRig());
  const cpdip::Linearization lin = model.Linearize(cpdip::Equilibrium::kUpright);
  Problem p;
  p.A = lin.A;
  p.B = lin.B;
  Eigen::VectorXd q(6);
  q << 10, 100, 2500, 0, 0.1, 0.1;  // the paper's weights
  p.Q = q.asDiagonal();
  p.R = Eigen::MatrixXd::Constant(1, 1, 0.01);
  return p;
}

void BM_Care(benchmark::State& st) {
  const Problem p = CpdipProblem();
  double residual = 0.0;
  for (auto _ : st) {
    const cpdip::LqrResult r = cpdip::Lqr(p.A, p.B, p.Q, p.R);
    benchmark::DoNotOptimize(r.K.data());
    residual = r.relative_residual;
  }
  st.counters["rel_residual"] = residual;
}
BENCHMARK(BM_Care)->Unit(benchmark::kMicrosecond);

// SLICOT SB02OD (what MATLAB, Octave and python-control build on), no
// balancing, then K = R^-1 B^T X: the baseline for BM_Care
void BM_CareSlicotSb02od(benchmark::State& st) {
  const Problem p = CpdipProblem();
  const int n = 6, m = 1, pp = 6, ldl = 6;
  const Eigen::MatrixXd l = Eigen::MatrixXd::Zero(n, m);
  Eigen::MatrixXd x(n, n), s(2 * n + m, 2 * n + m), t(2 * n + m, 2 * n), u(2 * n, 2 * n);
  std::vector<double> alfar(2 * n), alfai(2 * n), beta(2 * n), dwork(2000);
  std::vector<int> iwork(2 * n + m), bwork(2 * n);
  const int lds = 2 * n + m, ldt = 2 * n + m, ldu = 2 * n, ldwork = 2000;
  const double tol = 0.0;
  double rcond = 0.0, residual = 0.0;
  int info = 0;
  for (auto _ : st) {
    sb02od_("C", "B", "N", "U", "Z", "S", &n, &m, &pp, p.A.data(), &n, p.B.data(), &n, p.Q.data(),
            &n, p.R.data(), &m, l.data(), &ldl, &rcond, x.data(), &n, alfar.data(), alfai.data(),
            beta.data(), s.data(), &lds, t.data(), &ldt, u.data(), &ldu, &tol, iwork.data(),
            dwork.data(), &ldwork, bwork.data(), &info, 1, 1, 1, 1, 1, 1);
    const Eigen::MatrixXd k = p.R.llt().solve(p.B.transpose() * x);
    benchmark::DoNotOptimize(k.data());
  }
  if (info != 0) st.SkipWithError("SB02OD failed");
  residual = cpdip::CareRelativeResidual(p.A, p.B, p.Q, p.R, 0.5 * (x + x.transpose()));
  st.counters["rel_residual"] = residual;
}
BENCHMARK(BM_CareSlicotSb02od)->Unit(benchmark::kMicrosecond);

// the Schur solution alone (no balancing, no Newton step), to show what each costs
void BM_CareSchurOnly(benchmark::State& st) {
  const Problem p = CpdipProblem();
  cpdip::RiccatiOptions o;
  o.balance = false;
  o.refine = false;
  double residual = 0.0;
  for (auto _ : st) {
    const cpdip::RiccatiSolution s = cpdip::SolveCare(p.A, p.B, p.Q, p.R, o);
    benchmark::DoNotOptimize(s.P.data());
    residual = s.relative_residual;
  }
  st.counters["rel_residual"] = residual;
}
BENCHMARK(BM_CareSchurOnly)->Unit(benchmark::kMicrosecond);

}  // namespace
