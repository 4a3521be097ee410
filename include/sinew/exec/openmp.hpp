// The OpenMP execution policy: one parallel loop per pass, serial below a size threshold.
#pragma once

#include <type_traits>
#include <vector>

#include "sinew/core/config.hpp"
#include "sinew/exec/reduce.hpp"
#include "sinew/exec/serial.hpp"

#if defined(_OPENMP)
#include <omp.h>
#endif

namespace sinew {

/// Runs kernels in an OpenMP `parallel for` with static scheduling. Passes shorter than
/// `serial_below` elements, and every pass when the team has one thread, run serially: a parallel region costs about 3
/// us here, more than such a pass (see docs/benchmarks.md for the measured crossover). A kernel whose index is a block
/// of elements says so with a static `block_size` (SpringChainAccelBlocked), and its pass counts n x block_size
/// elements. Without OpenMP at compile time it runs serially.
struct OpenMP {
  /// Passes with fewer elements than this run on the calling thread.
  index serial_below = 16384;
  /// Threads per parallel region; 0 takes OpenMP's default.
  int threads = 0;
};

namespace detail {
/// Elements per index of a kernel: its static `block_size` if it has one, else 1.
template <class K, class = void>
struct elements_per_index : std::integral_constant<index, 1> {};
template <class K>
struct elements_per_index<K, std::void_t<decltype(K::block_size)>> : std::integral_constant<index, K::block_size> {};

inline int thread_count(const OpenMP& p) {
#if defined(_OPENMP)
  return p.threads > 0 ? p.threads : omp_get_max_threads();
#else
  (void)p;
  return 1;
#endif
}
}  // namespace detail

/// Calls `kernel(i)` for i in [0, n); each i runs exactly once, on some thread.
template <class Kernel>
inline void for_each(const OpenMP& p, index n, const Kernel& kernel) {
  // a short pass, or a team of one, runs as Serial's: a parallel region costs more than it gives then
  const int threads = detail::thread_count(p);
  if (n * detail::elements_per_index<Kernel>::value < p.serial_below || threads == 1) {
    for_each(Serial{}, n, kernel);
    return;
  }
  // a local copy keeps the kernel's pointers in registers; iterations are independent
  const Kernel k = kernel;
#if defined(_OPENMP) && !defined(SINEW_NO_SIMD)
#pragma omp parallel for simd schedule(static) num_threads(threads)
#elif defined(_OPENMP)
#pragma omp parallel for schedule(static) num_threads(threads)
#endif
  for (index i = 0; i < n; ++i) k(i);
}

/// Sums `term(i)` over [0, n) block by block; the blocks are summed in order, so the result is
/// bitwise the same as Serial's on any thread count.
template <class T, class Term>
inline T reduce(const OpenMP& p, index n, T zero, const Term& term) {
  const index blocks = detail::block_count(n);
  const int threads = detail::thread_count(p);
  if (n < p.serial_below || blocks < 2 || threads == 1) return reduce(Serial{}, n, zero, term);
  std::vector<T> partial(static_cast<std::size_t>(blocks), zero);
#if defined(_OPENMP)
#pragma omp parallel for schedule(static) num_threads(threads)
#endif
  for (index b = 0; b < blocks; ++b) partial[static_cast<std::size_t>(b)] = detail::block_sum(b, n, zero, term);
  T total = zero;
  for (const T& s : partial) total = total + s;
  return total;
}

}  // namespace sinew
