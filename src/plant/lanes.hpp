#pragma once
// Up to kLanes plants of the Euler-Lagrange model advanced by RK4 in SIMD
// registers, one run per lane: the lockstep of SimulateBatch
// (SimulatedPlant::AdvanceLockstep). Each kernel does, lane for lane, the
// operations of EulerLagrangeModel::Rk4StepConstantForce (the one that
// carries sin and cos from step to step) in the same order
// (no fused multiply-add: the kernels are compiled with -ffp-contract=off),
// and takes sin/cos from the same SLEEF function as SinCos2, so that a run in
// a batch is bit for bit the run alone.

namespace cpdip::lanes {

inline constexpr int kLanes = 16;  // two AVX-512 registers, four AVX2, eight SSE2

/// EulerLagrangeModel's constants, in this order.
enum Coefficient {
  kMass,
  kA,
  kB,
  kC,
  kTwoC,
  kJ12,
  kJ2,
  kMassJ2,
  kK1,
  kK2,
  kD00,
  kD11,
  kD12,
  kD22,
  kCoefficients
};

/// The carried sin and cos of the angles, in this order.
enum TrigIndex { kS1, kC1, kS2, kC2 };

/// Structure of arrays: lane l's coefficient i is coef[i][l]; lanes that
/// hold no plant must hold finite copies of one that does.
struct Block {
  alignas(64) double coef[kCoefficients][kLanes];
  alignas(64) double x[6][kLanes];   ///< the states, advanced in place
  alignas(64) double force[kLanes];  ///< N, held over the steps
  /// sin and cos of the angles of x (TrigIndex), carried in and out as
  /// Rk4StepConstantForce's `trig` is
  alignas(64) double trig[4][kLanes];
  /// Evaluate's output: the derivative at x under force, lane for lane
  alignas(64) double xdot[6][kLanes];
};

/// `substeps` RK4 steps of length h for all kLanes lanes, with the kernel of
/// the process' SIMD level (numerics/sincos.hpp).
void Advance(Block& block, double h, int substeps) noexcept;

/// The derivative at x under force into xdot, lane for lane
/// EulerLagrangeModel::Derivative(x, force) (its sin and cos by the same
/// SLEEF function as SinCos2, computed here; trig is not used).
void Evaluate(Block& block) noexcept;

// the kernels, each in its own translation unit compiled for its instructions
void AdvanceSse2(Block& block, double h, int substeps) noexcept;
void AdvanceAvx2(Block& block, double h, int substeps) noexcept;
void AdvanceAvx512(Block& block, double h, int substeps) noexcept;
void EvaluateSse2(Block& block) noexcept;
void EvaluateAvx2(Block& block) noexcept;
void EvaluateAvx512(Block& block) noexcept;

}  // namespace cpdip::lanes
