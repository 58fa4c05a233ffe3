#include "lanes.hpp"

#include "../numerics/simd_level.hpp"

namespace cpdip::lanes {

void Advance(Block& block, double h, int substeps) noexcept {
  switch (simd::CurrentLevel()) {
    case simd::Level::kAvx512:
      AdvanceAvx512(block, h, substeps);
      return;
    case simd::Level::kAvx2:
      AdvanceAvx2(block, h, substeps);
      return;
    default:
      AdvanceSse2(block, h, substeps);
      return;
  }
}

void Evaluate(Block& block) noexcept {
  switch (simd::CurrentLevel()) {
    case simd::Level::kAvx512:
      EvaluateAvx512(block);
      return;
    case simd::Level::kAvx2:
      EvaluateAvx2(block);
      return;
    default:
      EvaluateSse2(block);
      return;
  }
}

}  // namespace cpdip::lanes
