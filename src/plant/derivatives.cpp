#include "cpdip/plant/derivatives.hpp"

#include <algorithm>
#include <memory>
#include <thread>
#include <vector>

#include "lanes.hpp"

namespace cpdip {
namespace {

// (finite: whether every x and force read was finite, as AllFinite sums)
void Rows(const std::array<double, 14>& coef, const double* x, const double* force,
          std::size_t stride, double* out, std::size_t begin, std::size_t end, bool* finite) {
  double check = 0.0;
  lanes::Block blk;
  for (int c = 0; c < lanes::kCoefficients; ++c) {
    std::fill(std::begin(blk.coef[c]), std::end(blk.coef[c]), coef[static_cast<std::size_t>(c)]);
  }
  for (std::size_t first = begin; first < end; first += lanes::kLanes) {
    const std::size_t count = std::min<std::size_t>(lanes::kLanes, end - first);
    for (std::size_t l = 0; l < lanes::kLanes; ++l) {
      // lanes past the end hold copies of the last row (finite, unused)
      const std::size_t row = first + std::min(l, count - 1);
      for (int i = 0; i < 6; ++i) {
        const double v = x[6 * row + static_cast<std::size_t>(i)];
        blk.x[i][l] = v;
        check += v - v;  // NaN from here on once a value is not finite
      }
      blk.force[l] = force[row * stride];
      check += blk.force[l] - blk.force[l];
    }
    lanes::Evaluate(blk);
    for (std::size_t l = 0; l < count; ++l) {
      for (int i = 0; i < 6; ++i)
        out[6 * (first + l) + static_cast<std::size_t>(i)] = blk.xdot[i][l];
    }
  }
  *finite = check == 0.0;
}

}  // namespace

bool Derivatives(const EulerLagrangeModel& model, const double* x, const double* force,
                 std::size_t force_stride, double* out, std::size_t n, int threads) {
  const std::array<double, 14> coef = model.Coefficients();
  std::size_t t = threads > 0 ? static_cast<std::size_t>(threads)
                              : std::max(1u, std::thread::hardware_concurrency());
  // a thread is worth its start only for thousands of rows
  t = std::min(t, std::max<std::size_t>(1, n / 8192));
  if (t <= 1) {
    bool finite = true;
    Rows(coef, x, force, force_stride, out, 0, n, &finite);
    return finite;
  }
  // whole kernel calls per thread
  const std::size_t blocks = (n + lanes::kLanes - 1) / lanes::kLanes;
  std::vector<std::thread> pool;
  std::unique_ptr<bool[]> finite(new bool[t]);
  for (std::size_t k = 1; k < t; ++k) {
    const std::size_t b = std::min(n, blocks * k / t * lanes::kLanes);
    const std::size_t e = std::min(n, blocks * (k + 1) / t * lanes::kLanes);
    pool.emplace_back(Rows, coef, x, force, force_stride, out, b, e, &finite[k]);
  }
  Rows(coef, x, force, force_stride, out, 0, std::min(n, blocks / t * lanes::kLanes), &finite[0]);
  for (auto& th : pool) th.join();
  return std::all_of(finite.get(), finite.get() + t, [](bool f) { return f; });
}

}  // namespace cpdip
