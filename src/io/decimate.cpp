#include "cpdip/io/decimate.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "cpdip/core/error.hpp"

namespace cpdip {

std::vector<std::size_t> MinMaxDecimate(std::span<const double> t,
                                        std::span<const std::span<const double>> columns,
                                        std::size_t buckets) {
  const std::size_t n = t.size();
  if (buckets == 0) throw InputError("decimation: expected at least 1 bucket, got 0");
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (columns[c].size() != n) {
      throw InputError(fmt::format("decimation: column {} has {} samples, the time axis {}", c,
                                   columns[c].size(), n));
    }
  }
  // a branch-free pass per column (it vectorises); the message's search
  // only when one fails
  const auto all_finite = [](std::span<const double> v) {
    bool ok = true;
    // x - x is 0 for a finite x and NaN for inf or NaN: a comparison the
    // compiler vectorises, where std::isfinite's is a branch per sample
    for (double x : v) ok &= (x - x) == 0.0;
    return ok;
  };
  bool ordered = true;
  for (std::size_t i = 1; i < n; ++i) ordered &= t[i] >= t[i - 1];
  if (!ordered || !all_finite(t)) {
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(t[i]) || (i > 0 && t[i] < t[i - 1])) {
        throw InputError(fmt::format(
            "decimation: the time axis must be finite and non-decreasing; sample {} is {}", i + 1,
            t[i]));
      }
    }
  }
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (all_finite(columns[c])) continue;
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(columns[c][i])) {
        throw InputError(
            fmt::format("decimation: column {} sample {} is {}", c, i + 1, columns[c][i]));
      }
    }
  }
  std::vector<std::size_t> keep;
  if (n <= 2 * buckets) {
    keep.resize(n);
    for (std::size_t i = 0; i < n; ++i) keep[i] = i;
    return keep;
  }
  const double t0 = t.front(), span = t.back() - t.front();
  const auto bucket_of = [&](std::size_t i) {
    if (!(span > 0.0)) return std::size_t{0};
    const auto b = static_cast<std::size_t>((t[i] - t0) / span * static_cast<double>(buckets));
    return std::min(b, buckets - 1);
  };
  keep.reserve(2 * buckets * std::max<std::size_t>(columns.size(), 1) + 2);
  keep.push_back(0);
  std::vector<std::size_t> local(2 * columns.size());
  // samples per bucket on a uniform axis: the guess of where a bucket ends,
  // corrected by walking (the bucket is monotone in the index)
  const std::size_t stride = std::max<std::size_t>(1, n / buckets);
  std::size_t begin = 0;
  while (begin < n) {
    const std::size_t b = bucket_of(begin);
    std::size_t end = std::min(n, begin + stride);
    while (end < n && bucket_of(end) == b) ++end;
    while (end > begin + 1 && bucket_of(end - 1) != b) --end;
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const double* v = columns[c].data();
      std::size_t lo = begin, hi = begin;
      for (std::size_t i = begin + 1; i < end; ++i) {
        if (v[i] < v[lo]) lo = i;
        if (v[i] > v[hi]) hi = i;
      }
      local[2 * c] = lo;
      local[2 * c + 1] = hi;
    }
    // this bucket's rows in order after the last bucket's (all earlier)
    std::sort(local.begin(), local.end());
    for (std::size_t i : local) {
      if (i != keep.back()) keep.push_back(i);
    }
    begin = end;
  }
  if (keep.back() != n - 1) keep.push_back(n - 1);
  return keep;
}

}  // namespace cpdip
