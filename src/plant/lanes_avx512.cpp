// The lane kernel for AVX-512F: two registers of eight lanes, paired
// operation by operation (lanes_kernel.hpp's Multi).
// Compiled for these instructions alone (src/CMakeLists.txt); called only
// when the CPU has them (lanes.cpp).
#include <immintrin.h>
#include <sleef.h>

#include "lanes_kernel.hpp"

namespace cpdip::lanes {

namespace {
using B = xsimd::batch<double, xsimd::avx512f>;
struct SinCos {
  void operator()(const B& x, B& s, B& c) const {
    const auto r = Sleef_sincosd8_u10avx512f(static_cast<__m512d>(x));
    s = B(r.x);
    c = B(r.y);
  }
};
}  // namespace

void AdvanceAvx512(Block& block, double h, int substeps) noexcept {
  Kernel<Multi<B, 2>, SinCos>::Run(block, h, substeps, SinCos{});
}

void EvaluateAvx512(Block& block) noexcept {
  Kernel<Multi<B, 2>, SinCos>::Evaluate(block, SinCos{});
}

}  // namespace cpdip::lanes
