#pragma once
/// @file
/// Decimation of long series for a figure, keeping their peaks.
///
/// A plot `B` pixel columns wide shows, in each column, the range the curve
/// spans there. Min/max decimation keeps exactly the samples that draw those
/// ranges: split the time axis [t_first, t_last] into `B` equal buckets, and in
/// each keep the samples where any of the given columns takes its minimum or
/// its maximum over the bucket (the first such sample on a tie), plus the
/// first and the last sample of the series. The kept samples are whole rows
/// (every column of a kept row is kept), in time order, so that several curves
/// share one time axis. A series of at most 2 B samples is kept whole. Plain
/// subsampling, by contrast, misses any peak narrower than its stride.

#include <cstddef>
#include <span>
#include <vector>

namespace cpdip {

/// The indices of the rows to keep, ascending. `t` must be non-decreasing and
/// finite; every column as long as `t`, finite; `buckets` >= 1. Throws
/// InputError otherwise.
std::vector<std::size_t> MinMaxDecimate(std::span<const double> t,
                                        std::span<const std::span<const double>> columns,
                                        std::size_t buckets);

}  // namespace cpdip
