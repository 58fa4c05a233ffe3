#pragma once
/// @file
/// The Euler-Lagrange model's derivative on many states at once, on the
/// batch's SIMD lanes (src/plant/lanes.hpp): lane for lane
/// EulerLagrangeModel::Derivative(x, F), bit for bit, 16 states per kernel
/// call, over `threads` threads (the Python module's vectorised derivative).

#include <cstddef>

#include "cpdip/model/euler_lagrange.hpp"

namespace cpdip {

/// out[i] = f(x[i], force[i * force_stride]) for i < n: x and out are n rows
/// of [x, th1, th2, xd, th1d, th2d] (row-major, 6 doubles each), force in N
/// (force_stride 0: one force for all). threads: how many threads share the
/// rows (1: the calling thread alone; 0: the machine's cores). Returns
/// whether every x and force was finite (checked as they are read; out is
/// then to be discarded by a caller that needs finite numbers).
bool Derivatives(const EulerLagrangeModel& model, const double* x, const double* force,
                 std::size_t force_stride, double* out, std::size_t n, int threads = 1);

}  // namespace cpdip
