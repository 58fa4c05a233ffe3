// The lane kernel for SSE2: eight registers of two lanes (every x86-64 CPU).
// Compiled for these instructions alone (src/CMakeLists.txt); called only
// when the CPU has them (lanes.cpp).
#include <immintrin.h>
#include <sleef.h>

#include "lanes_kernel.hpp"

namespace cpdip::lanes {

namespace {
using B = xsimd::batch<double, xsimd::sse2>;
struct SinCos {
  void operator()(const B& x, B& s, B& c) const {
    const auto r = Sleef_sincosd2_u10sse2(static_cast<__m128d>(x));
    s = B(r.x);
    c = B(r.y);
  }
};
}  // namespace

void AdvanceSse2(Block& block, double h, int substeps) noexcept {
  Kernel<Multi<B, 1>, SinCos>::Run(block, h, substeps, SinCos{});
}

void EvaluateSse2(Block& block) noexcept { Kernel<Multi<B, 1>, SinCos>::Evaluate(block, SinCos{}); }

}  // namespace cpdip::lanes
