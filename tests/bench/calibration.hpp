// The calibration benchmark of every benchmark binary (scripts/bench-gate.py): a fixed scalar workload
// (sorting 2^20 pseudo-random 32-bit keys, then a dependent floating-point recurrence) that no motionlab
// change touches. The gate divides each benchmark's time by this one's, measured in the same process, so
// that a slower or busier machine of the same CPU kind does not read as a regression.
#pragma once

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdint>
#include <vector>

namespace motionlab::bench {

inline void BM_Calibration(benchmark::State& state) {
  std::vector<std::uint32_t> keys(std::size_t(1) << 20);
  for (auto _ : state) {
    std::uint64_t x = 0x9E3779B97F4A7C15ull;
    for (auto& k : keys) {
      x = x * 6364136223846793005ull + 1442695040888963407ull;
      k = std::uint32_t(x >> 32);
    }
    std::sort(keys.begin(), keys.end());
    double y = 0.5;
    for (int i = 0; i < (1 << 22); ++i) y = y * 0.9999999 + 1e-7 * double(keys[std::size_t(i) & ((1u << 20) - 1)] & 1023);
    benchmark::DoNotOptimize(y);
    benchmark::DoNotOptimize(keys.data());
  }
}
BENCHMARK(BM_Calibration)->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace motionlab::bench
