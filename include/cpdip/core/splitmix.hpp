#pragma once
/// @file
/// SplitMix64 (Steele, Lea and Flood 2014): one 64-bit step of a stream, for
/// seeds derived from seeds and for draws that must be the same on every
/// thread and process count.

#include <cstdint>

namespace cpdip {

/// Advances `state` and returns the next value of its stream.
inline std::uint64_t SplitMix64(std::uint64_t& state) noexcept {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace cpdip
