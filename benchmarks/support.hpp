// Benchmark helpers: per-element rate counters and data of a given size.
#pragma once

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

namespace sinew::bench {

/// Reports "ns_per_elem": wall ns per element per iteration (an inverted rate).
inline void per_element(benchmark::State& state, double elements) {
  // the rate of (elements / 1e9) per second, inverted, is ns per element
  state.counters["ns_per_elem"] =
      benchmark::Counter(elements * 1e-9, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

/// Reports "GBps": bytes moved per second, given the bytes one iteration reads and writes.
inline void bandwidth(benchmark::State& state, double bytes) {
  state.counters["GBps"] = benchmark::Counter(bytes / 1e9, benchmark::Counter::kIsIterationInvariantRate);
}

template <class S>
std::vector<S> random_vector(std::size_t n, S lo, S hi, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  std::vector<S> v(n);
  for (S& x : v) x = S(u(rng));
  return v;
}

}  // namespace sinew::bench
