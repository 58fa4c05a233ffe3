#pragma once
// The SIMD level of the process (numerics/sincos.hpp), for the kernels.

namespace cpdip::simd {

enum class Level { kSse2 = 0, kAvx2 = 1, kAvx512 = 2 };

/// The CPU's best level, capped by CPDIP_SIMD; chosen once, thread-safe.
Level CurrentLevel() noexcept;

}  // namespace cpdip::simd
