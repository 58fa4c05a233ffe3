#pragma once
/// @file
/// sin and cos of two angles at once, by SLEEF (Debian's libsleef, 1.0-ULP
/// "u10" functions) in one SIMD register: the model's hot path computes
/// sin and cos of th1 and th2 at every evaluation, and glibc's sincos took
/// most of a step's time (a SLEEF call on two lanes measured 6x faster than
/// two glibc sincos on the development machine).
///
/// The variant is chosen once per process from the CPU: AVX2 with FMA (the
/// same function, lane for lane, as the AVX2 and AVX-512 batch kernels of
/// plant/, so that a run in a batch is bit for bit the run alone), or SSE2
/// on older machines (with the SSE2 batch kernel). CPDIP_SIMD=sse2|avx2|avx512
/// in the environment caps the choice (for tests and comparisons).

namespace cpdip {

/// sa = sin a, ca = cos a, sb = sin b, cb = cos b, each within 1 ULP.
void SinCos2(double a, double b, double& sa, double& ca, double& sb, double& cb) noexcept;

/// The instruction set the process uses for sin/cos and the batch lanes:
/// "avx512", "avx2" or "sse2".
const char* SimdLevelName() noexcept;

/// 2 (SSE2), 4 (AVX2) or 8 (AVX-512): how many runs a batch advances in one
/// register.
int SimdLanes() noexcept;

}  // namespace cpdip
