// The paper's printed numbers (paper/paper.hpp) against each other: each one
// typed once, checked against what the paper says it follows from.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "cpdip/paper/paper.hpp"

namespace cpdip {
namespace {

TEST(Paper, Table2PrintedTextIsItsValue) {
  for (const paper::Table2Element& e : paper::kTable2) {
    SCOPED_TRACE(std::string(e.element));
    // the printed text starts with the number, read back exactly
    std::size_t used = 0;
    EXPECT_EQ(std::stod(std::string(e.printed), &used), e.value);
    EXPECT_TRUE(used == e.printed.size() || e.printed[used] == ' ') << e.printed;
    EXPECT_EQ(&paper::Table2(e.element), &e);
  }
  EXPECT_THROW(paper::Table2("L4"), std::out_of_range);
  // Table 2's resistances are the friction coefficients of Section 2.3
  EXPECT_EQ(paper::Table2("R1").value, paper::kC);
  EXPECT_EQ(paper::Table2("R2").value, paper::kB1);
  EXPECT_EQ(paper::Table2("R3").value, paper::kB2);
  // C2 = 1/(m1 g l1) with m1 = 0.096 kg, l1 = 0.16 m, g = 9.80665: to the
  // printed 4 decimals (half a unit of the last printed digit)
  EXPECT_NEAR(1.0 / (0.096 * 9.80665 * 0.160), paper::Table2("C2").value, 0.5e-4);
  EXPECT_NEAR(1.0 / (0.120 * 9.80665 * 0.150), paper::Table2("C3").value, 0.5e-4);
}

TEST(Paper, WeightsAndGainsAgreeWithEachOther) {
  const Eigen::Matrix<double, 6, 6> q = paper::Q();
  for (int i = 0; i < 6; ++i) EXPECT_EQ(q(i, i), paper::kQDiagonal[static_cast<std::size_t>(i)]);
  EXPECT_EQ((q - Eigen::Matrix<double, 6, 6>(q.diagonal().asDiagonal())).norm(), 0.0);
  // eq 30 with rho = 1
  EXPECT_DOUBLE_EQ(paper::R()(0, 0), 1.0 / (paper::kUMaxVolts * paper::kUMaxVolts));
  // eq 29: Q22 and Q33 are 1/e^2 of the printed errors (Q11 is not: erratum 7);
  // 0.1 and 0.02 are not exact in binary, so 1/e^2 is off by a few ulps of
  // 100 and 2500: 1e-12 and 1e-9 are about 100 ulps of each
  EXPECT_NEAR(q(1, 1), 1.0 / std::pow(paper::kBrysonMaxErrors[1], 2), 1e-12);
  EXPECT_NEAR(q(2, 2), 1.0 / std::pow(paper::kBrysonMaxErrors[2], 2), 1e-9);
  EXPECT_GT(std::abs(q(0, 0) - 1.0 / std::pow(paper::kBrysonMaxErrors[0], 2)), 1.0);
  // a free cart integrator: K1 = sqrt(Q11 / R) in both printed gains, to the
  // printed 4 decimals
  const double k1 = std::sqrt(q(0, 0) / paper::kR);
  EXPECT_NEAR(paper::PrintedGain()(0), k1, 0.5e-4);
  EXPECT_NEAR(paper::Eq31Gain()(0), k1, 0.5e-4);
  EXPECT_NE(paper::PrintedGain(), paper::Eq31Gain());
}

}  // namespace
}  // namespace cpdip
