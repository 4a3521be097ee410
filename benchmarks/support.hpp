// Benchmark helpers: per-element rate counters and data of a given size.
#pragma once

#include <benchmark/benchmark.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "sinew/integrate/concept.hpp"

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

/// The scratch arrays integrator I asks for (Integrator::scratch_arrays of them), for a system of
/// n values.
template <class I, class S = double>
struct Scratch {
  index n;
  std::vector<S> values;
  std::vector<S*> ptr;
  explicit Scratch(index n_ = 1) : n(n_), values(std::size_t(I::scratch_arrays + 1) * std::size_t(n_)) {
    for (int a = 0; a <= I::scratch_arrays; ++a) ptr.push_back(values.data() + std::size_t(a) * std::size_t(n));
  }
  Workspace<S> view() { return {ptr.data(), I::scratch_arrays, n}; }
};

/// The largest x for which run(x) holds, by bisection between lo (true) and hi (false) at
/// geometric midpoints to a relative width `tol`: hi doubles while run(hi) holds, and a hi at or
/// past `cap` that holds is returned as it is. 0 if run(lo) fails.
template <class F>
double largest_true(const F& run, double lo, double hi, double tol,
                    double cap = std::numeric_limits<double>::infinity()) {
  if (!run(lo)) return 0;
  while (run(hi)) {
    lo = hi;
    if (hi >= cap) return hi;
    hi *= 2;
  }
  while (hi - lo > tol * lo) {
    const double mid = std::sqrt(lo * hi);
    (run(mid) ? lo : hi) = mid;
  }
  return lo;
}

template <class S>
std::vector<S> random_vector(std::size_t n, S lo, S hi, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  std::vector<S> v(n);
  for (S& x : v) x = S(u(rng));
  return v;
}

/// A STREAM-like triad a[i] = b[i] + s c[i] over state.range(0) doubles on state.range(1)
/// OpenMP threads (McCalpin, STREAM, 1995): the memory bandwidth the kernels of the same binary
/// are measured against ("GBps" counts 3 x 8 bytes per element, no write-allocate, as the
/// kernels' own counters do).
inline void BM_StreamTriad(benchmark::State& state) {
  const auto n = static_cast<long>(state.range(0));
  const int threads = int(state.range(1));
  std::vector<double> a(std::size_t(n), 0.0), b(std::size_t(n), 1.0), c(std::size_t(n), 2.0);
  const double s = 3;
  double* pa = a.data();
  const double *pb = b.data(), *pc = c.data();
  for (auto _ : state) {
#pragma omp parallel for num_threads(threads) schedule(static)
    for (long i = 0; i < n; ++i) pa[i] = pb[i] + s * pc[i];
    benchmark::ClobberMemory();
  }
  bandwidth(state, 24.0 * double(n));
  per_element(state, double(n));
}

}  // namespace sinew::bench

/// Registers the triad in a benchmark binary: 2^22 doubles per array (96 MB in all, well past the
/// caches), on 1 and 2 threads.
#define SINEW_BENCH_STREAM_PROBE() \
  BENCHMARK(sinew::bench::BM_StreamTriad)->Args({1 << 22, 1})->Args({1 << 22, 2})->UseRealTime()
