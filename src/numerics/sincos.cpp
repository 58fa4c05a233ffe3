#include "cpdip/numerics/sincos.hpp"

#include <immintrin.h>
#include <sleef.h>

#include <cstdlib>
#include <cstring>

#include "simd_level.hpp"

namespace cpdip {

namespace simd {

namespace {
Level Detect() noexcept {
  __builtin_cpu_init();
  Level best = Level::kSse2;
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) best = Level::kAvx2;
  if (best == Level::kAvx2 && __builtin_cpu_supports("avx512f")) best = Level::kAvx512;
  if (const char* cap = std::getenv("CPDIP_SIMD")) {
    Level asked = best;
    if (std::strcmp(cap, "sse2") == 0) asked = Level::kSse2;
    if (std::strcmp(cap, "avx2") == 0) asked = Level::kAvx2;
    if (std::strcmp(cap, "avx512") == 0) asked = Level::kAvx512;
    if (static_cast<int>(asked) < static_cast<int>(best)) best = asked;
  }
  return best;
}
}  // namespace

Level CurrentLevel() noexcept {
  static const Level level = Detect();
  return level;
}

}  // namespace simd

namespace {

void SinCosAvx2(double a, double b, double* s, double* c) noexcept {
  const Sleef___m128d_2 r = Sleef_sincosd2_u10avx2128(_mm_set_pd(b, a));
  _mm_storeu_pd(s, r.x);
  _mm_storeu_pd(c, r.y);
}

void SinCosSse2(double a, double b, double* s, double* c) noexcept {
  const Sleef___m128d_2 r = Sleef_sincosd2_u10sse2(_mm_set_pd(b, a));
  _mm_storeu_pd(s, r.x);
  _mm_storeu_pd(c, r.y);
}

using SinCosFn = void (*)(double, double, double*, double*) noexcept;

SinCosFn Pick() noexcept {
  return simd::CurrentLevel() == simd::Level::kSse2 ? &SinCosSse2 : &SinCosAvx2;
}

}  // namespace

void SinCos2(double a, double b, double& sa, double& ca, double& sb, double& cb) noexcept {
  static const SinCosFn fn = Pick();
  double s[2], c[2];
  fn(a, b, s, c);
  sa = s[0];
  sb = s[1];
  ca = c[0];
  cb = c[1];
}

const char* SimdLevelName() noexcept {
  switch (simd::CurrentLevel()) {
    case simd::Level::kAvx512:
      return "avx512";
    case simd::Level::kAvx2:
      return "avx2";
    default:
      return "sse2";
  }
}

int SimdLanes() noexcept {
  switch (simd::CurrentLevel()) {
    case simd::Level::kAvx512:
      return 8;
    case simd::Level::kAvx2:
      return 4;
    default:
      return 2;
  }
}

}  // namespace cpdip
