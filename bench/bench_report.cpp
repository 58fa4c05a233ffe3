// Figures: the min/max decimation of a 20 s, 1 kHz run's four plotted
// columns for the page (1000 buckets), against the strongest plain
// competitor: one pass with the bucket by index arithmetic and no checks.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <span>
#include <vector>

#include "cpdip/io/decimate.hpp"

namespace {

struct Series {
  std::vector<double> t;
  std::vector<std::vector<double>> c;
};

Series Make() {
  Series s;
  const std::size_t n = 20001;
  s.t.resize(n);
  s.c.assign(4, std::vector<double>(n));
  for (std::size_t i = 0; i < n; ++i) {
    const double t = 1e-3 * static_cast<double>(i);
    s.t[i] = t;
    for (std::size_t k = 0; k < 4; ++k)
      s.c[k][i] = std::sin((1.0 + k) * 3.1 * t) + 0.01 * std::cos(997.0 * t * (k + 1));
  }
  return s;
}

void BM_MinMaxDecimate20s(benchmark::State& state) {
  const Series s = Make();
  const std::vector<std::span<const double>> cols(s.c.begin(), s.c.end());
  for (auto _ : state) {
    std::vector<std::size_t> keep = cpdip::MinMaxDecimate(s.t, cols, 1000);
    benchmark::DoNotOptimize(keep.data());
  }
}
BENCHMARK(BM_MinMaxDecimate20s);

// the plain loop: bucket = i * B / n, a min and a max index per column per
// bucket, then merged in order (no validation, no time axis)
void BM_MinMaxDecimate20sBaselinePlain(benchmark::State& state) {
  const Series s = Make();
  const std::size_t n = s.t.size(), b = 1000;
  for (auto _ : state) {
    std::vector<std::size_t> keep;
    keep.reserve(8 * b + 2);
    keep.push_back(0);
    std::size_t lo[4], hi[4];
    std::size_t begin = 0;
    for (std::size_t k = 0; k < b; ++k) {
      const std::size_t end = (k + 1) * n / b;
      for (std::size_t c = 0; c < 4; ++c) {
        lo[c] = hi[c] = begin;
        const double* v = s.c[c].data();
        for (std::size_t i = begin + 1; i < end; ++i) {
          if (v[i] < v[lo[c]]) lo[c] = i;
          if (v[i] > v[hi[c]]) hi[c] = i;
        }
      }
      std::size_t bucket[8];
      for (std::size_t c = 0; c < 4; ++c) {
        bucket[2 * c] = lo[c];
        bucket[2 * c + 1] = hi[c];
      }
      std::sort(bucket, bucket + 8);
      for (std::size_t idx : bucket) {
        if (idx != keep.back()) keep.push_back(idx);
      }
      begin = end;
    }
    if (keep.back() != n - 1) keep.push_back(n - 1);
    benchmark::DoNotOptimize(keep.data());
  }
}
BENCHMARK(BM_MinMaxDecimate20sBaselinePlain);

}  // namespace
