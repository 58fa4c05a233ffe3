// The lane kernel for AVX2 with FMA (the SLEEF variant uses it; the kernel's own arithmetic does
// not): four registers of four lanes. Compiled for these instructions alone (src/CMakeLists.txt);
// called only when the CPU has them (lanes.cpp).
#include <immintrin.h>
#include <sleef.h>

#include "lanes_kernel.hpp"

namespace cpdip::lanes {

namespace {
using B = xsimd::batch<double, xsimd::avx2>;
struct SinCos {
  void operator()(const B& x, B& s, B& c) const {
    const auto r = Sleef_sincosd4_u10avx2(static_cast<__m256d>(x));
    s = B(r.x);
    c = B(r.y);
  }
};
}  // namespace

void AdvanceAvx2(Block& block, double h, int substeps) noexcept {
  Kernel<Multi<B, 1>, SinCos>::Run(block, h, substeps, SinCos{});
}

void EvaluateAvx2(Block& block) noexcept { Kernel<Multi<B, 1>, SinCos>::Evaluate(block, SinCos{}); }

}  // namespace cpdip::lanes
