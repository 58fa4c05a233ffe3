#pragma once
/// @file
/// The numbers Yaren & Kizir print, in one place, each with the equation,
/// table, figure or section it comes from (the paper's numbering; see
/// docs/paper.md for the errata). They are data to compare with
/// and to start from, not the rig: the built-in rig (model/rig.hpp) and the
/// simulator's presets take what they need from here and say where they
/// depart from it.
///
/// Units as printed unless stated; SI and radians, except where a name says
/// mm or deg (the paper's figures).
///
/// Depends only on Eigen and the standard library, so any folder may use it.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string_view>

namespace cpdip::paper {

// ---- Table 2: the equivalent circuit's elements ----

/// One row of Table 2 ("Elements description of the electrical circuit model
/// of the CPDIP") as printed: the element, its symbolic expression, the
/// printed physical value as text (ASCII: "Ohm" for the ohm sign, "1e9" for
/// 10^9) and as a number (SI: H, F, Ohm; the mutual inductances m_ij in H,
/// printed without a unit).
struct Table2Element {
  std::string_view element;     ///< "L1", "C2", "m12", ...
  std::string_view expression;  ///< the paper's symbolic expression, in ASCII
  std::string_view printed;     ///< the printed value with its unit
  double value;                 ///< the printed value
};

/// Table 2, in the paper's row order.
inline constexpr std::array<Table2Element, 12> kTable2 = {{
    {"L1", "m0", "1.095 H", 1.095},
    {"L2", "m1 l1^2", "0.0025 H", 0.0025},
    {"L3", "m2 l2^2", "0.0027 H", 0.0027},
    {"C1", "~inf", "1e9 F", 1e9},
    {"C2", "1/(m1 g l1)", "6.6388 F", 6.6388},
    {"C3", "1/(m2 g l2)", "5.6651 F", 5.6651},
    {"R1", "c", "0.001 Ohm", 0.001},
    {"R2", "b1", "0.000565 Ohm", 0.000565},
    {"R3", "b2", "0.000072 Ohm", 0.000072},
    {"m12", "k12 sqrt(L1 L2)", "0.0514", 0.0514},
    {"m13", "k13 sqrt(L1 L3)", "0", 0.0},
    {"m23", "k23 sqrt(L2 L3)", "0.0026", 0.0026},
}};

/// The Table 2 row of `element` ("L2", "m12", ...). An unknown name throws
/// std::out_of_range (a programming error, as Circuit::element), and does not
/// compile in a constant expression.
constexpr const Table2Element& Table2(std::string_view element) {
  for (const Table2Element& e : kTable2) {
    if (e.element == element) return e;
  }
  throw std::out_of_range("not an element of Table 2");
}

// ---- Section 2.3: identification from free swings (eq 24) ----

inline constexpr double kJ1 = 0.022962;  ///< J1, kg m^2: elbow locked, both links swing as one
inline constexpr double kB1 = 0.000565;  ///< b1, N m s/rad: the same swing's friction
inline constexpr double kJ2 = 0.002972;  ///< J2, kg m^2: bottom locked, link 2 about the elbow
inline constexpr double kB2 = 0.000072;  ///< b2, N m s/rad: the same swing's friction
inline constexpr double kC = 0.001;      ///< c, N s/m: cart friction, assumed by the authors

// ---- Section 3: the LQR design (eqs 25-31) ----

/// Bryson's rule, eq 29: the largest acceptable errors of the three charges
/// q_c1, q_c2, q_c3 (C; the cart and the two links), Q_ii = 1/e_i^2.
inline constexpr std::array<double, 3> kBrysonMaxErrors = {0.3, 0.1, 0.02};
/// u_max of eq 30, V: the largest voltage the motor may be given, R = rho/u_max^2.
inline constexpr double kUMaxVolts = 10.0;

/// The diagonal of Q as the paper uses it (after eq 29): diag(10, 100, 2500, 0,
/// 0.1, 0.1), on [x, th1, th2, xd, th1d, th2d] (the charges and currents).
/// Q11 = 10 is not 1/0.3^2 (docs/paper.md erratum 7).
inline constexpr std::array<double, 6> kQDiagonal = {10.0, 100.0, 2500.0, 0.0, 0.1, 0.1};
/// R of eq 30 with rho = 1: 1/u_max^2 = 0.01, which K1 = sqrt(Q11/R) = 31.6228 confirms.
inline constexpr double kR = 0.01;

/// Q = diag(kQDiagonal), 6 x 6 (Section 3, eq 29).
inline Eigen::Matrix<double, 6, 6> Q() {
  return Eigen::Matrix<double, 6, 1>(kQDiagonal.data()).asDiagonal();
}
/// R = [kR], 1 x 1 (eq 30).
inline Eigen::Matrix<double, 1, 1> R() { return Eigen::Matrix<double, 1, 1>::Constant(kR); }

/// The gain "computed" from Q and R, printed before eq 31, on [x, th1, th2,
/// xd, th1d, th2d]; u = -K x. It does not follow from the printed model
/// (docs/paper.md erratum 9).
inline Eigen::Matrix<double, 1, 6> PrintedGain() {
  return (Eigen::Matrix<double, 1, 6>() << 31.6228, -154.0841, -364.6620, 51.1444, -35.3161,
          -40.3124)
      .finished();
}
/// Eq 31: the gain tuned on the rig, on [x, th1, th2, xd, th1d, th2d]; u = -K x.
inline Eigen::Matrix<double, 1, 6> Eq31Gain() {
  return (Eigen::Matrix<double, 1, 6>() << 31.6228, -152.2980, -363.5368, 28.6113, -40.1372,
          -25.3043)
      .finished();
}

/// Fig 3 and Section 3's tuning test: the state the controller is switched on
/// at, [x, th1, th2, xd, th1d, th2d] = [0, -0.3, 0.5, 0, 0, 0] (m, rad, m/s,
/// rad/s); the cart and th1 should first move positive, th2 negative.
inline Eigen::Matrix<double, 6, 1> Fig3InitialState() {
  return (Eigen::Matrix<double, 6, 1>() << 0.0, -0.3, 0.5, 0.0, 0.0, 0.0).finished();
}

// ---- eq 32: the derivative filters H(s) = Wc^2 s / (s^2 + 2 zeta Wc s + Wc^2) ----

inline constexpr double kEq32LinkCutoffHz = 10.0;  ///< f_c of the two links, Hz (Wc = 2 pi 10)
inline constexpr double kEq32CartCutoffHz = 50.0;  ///< f_c of the cart, Hz (Wc = 2 pi 50)
inline constexpr double kEq32Damping = 0.9;        ///< zeta, both filters

// ---- Section 4: the rig ----

inline constexpr std::int64_t kCartEncoderLines = 1024;   ///< P/R, the cart's encoder
inline constexpr std::int64_t kLink1EncoderLines = 1000;  ///< P/R, link 1's encoder
inline constexpr std::int64_t kLink2EncoderLines = 3000;  ///< P/R, link 2's encoder
inline constexpr double kTs = 1e-3;                       ///< T_s, s: the DS1103's sample period

/// A measured range [min, max] read off a figure.
struct Range {
  double min, max;
};
/// Fig 6 (the rig, nominal): the cart oscillates between -88 and -55 mm.
inline constexpr Range kFig6CartMm = {-88.0, -55.0};
/// Fig 6: th1 between -2 and 2.5 deg.
inline constexpr Range kFig6Th1Deg = {-2.0, 2.5};
/// Fig 6: th2 between -1.7 and 0.97 deg.
inline constexpr Range kFig6Th2Deg = {-1.7, 0.97};

/// Fig 7: the variance of the white noise added to the cart position, as
/// printed (10^-4; read as m^2 it is a 10 mm standard deviation, docs/paper.md
/// erratum 11).
inline constexpr double kFig7CartNoiseVariance = 1e-4;
/// Fig 7's cart variance as the presets read it, m^2: the decision of
/// docs/paper.md erratum 11 (a 1 mm standard deviation),
/// not a printed number.
inline constexpr double kFig7CartNoiseVarianceRead = 1e-6;
/// Fig 7: the variance of the white noise added to each link angle, rad^2.
inline constexpr double kFig7LinkNoiseVariance = 1e-5;

/// Fig 8: the impulse added to the control signal, V (its width is not printed).
inline constexpr double kFig8ImpulseV = 1.0;
/// Fig 8: the impulses' period, s.
inline constexpr double kFig8ImpulsePeriodS = 4.0;

}  // namespace cpdip::paper
