#pragma once
// Keeping values opaque to the optimiser.
//
// Google Benchmark 1.7.1 (Debian 12) implements DoNotOptimize(T&) for small
// trivially copyable T with the asm constraint "+m,r"; GCC may take the
// register alternative for a double and hand back garbage (measured here: 0.3
// came back as 0, a fitted J as 5e-324). Escaping the address instead keeps
// the value, and DoNotOptimize's "memory" clobber still forces a re-read every
// iteration.
#include <benchmark/benchmark.h>

namespace cpdip_bench {

template <class T>
inline void Opaque(T& value) {
  benchmark::DoNotOptimize(&value);
}

}  // namespace cpdip_bench
