// The OpenMP execution policy: one parallel loop per pass, serial below a size threshold.
#pragma once

#include <type_traits>
#include <vector>

#include "sinew/core/config.hpp"
#include "sinew/exec/concept.hpp"
#include "sinew/exec/reduce.hpp"
#include "sinew/exec/serial.hpp"

#if defined(_OPENMP)
#include <omp.h>
#endif

namespace sinew {

/// Runs kernels in an OpenMP parallel region, each thread on one contiguous share of the indices. Passes
/// shorter than `serial_below` elements, and every pass when the team has one thread, run serially: a parallel region
/// costs microseconds, more than such a pass (docs/performance.md). A kernel whose index is a block of elements says
/// so with a static `block_size` (SpringChainAccelBlocked), and its pass counts n x block_size elements. Without
/// OpenMP at compile time it runs serially.
///
/// Thread t of T takes [n t / T, n (t + 1) / T) of a pass of n indices (a kernel of uneven cost: every T-th chunk,
/// detail::interleave_of). A pass of exactly `runs.size` indices is
/// split run by run instead (RunSplit): thread t takes the same share of each run as a pass over that run alone
/// gives it. A Scene sets the runs for its integrator's passes over its flat state (each tissue's x, y and z
/// blocks), so that the values a thread writes in one pass are those it reads in the next, in its own cache.
///
/// A Scene decides once for all its passes (step_policy below): passes over the same arrays that switch
/// between one thread and two move the arrays between the cores' caches every step.
struct OpenMP {
  /// Passes with fewer elements than this run on the calling thread.
  index serial_below = 16384;
  /// Threads per parallel region; 0 takes OpenMP's default.
  int threads = 0;
  /// A Scene with fewer points than this (its tissues' points together) runs every pass of its step on the calling
  /// thread; a larger one runs every pass in parallel. 0 makes every scene parallel. A plain default: where the
  /// crossover lies depends on the tissues and the machine, and docs/performance.md says how to find it.
  index scene_serial_below_points = 10000;
  /// How a pass of exactly `runs.size` indices splits (set by a Scene for its integrator's passes).
  RunSplit runs = {};
};

namespace detail {
/// Elements per index of a kernel, as a pass's length counts against serial_below: its static `block_size` (an index
/// is a block of elements) if it has one, else 1.
template <class K, class = void>
struct elements_per_index : std::integral_constant<index, 1> {};
template <class K>
struct elements_per_index<K, std::void_t<decltype(K::block_size)>> : std::integral_constant<index, K::block_size> {};

/// A kernel whose indices cost unevenly, the costly ones together in index order (fat points near the muscles, all in
/// the thigh's rings), says so with a static `interleave`: its pass goes to the threads in turn, `interleave` indices
/// at a time, so that each thread gets about as many costly indices; 0 (no such member): one share a thread.
template <class K, class = void>
struct interleave_of : std::integral_constant<index, 0> {};
template <class K>
struct interleave_of<K, std::void_t<decltype(K::interleave)>> : std::integral_constant<index, K::interleave> {};

inline int thread_count(const OpenMP& p) {
#if defined(_OPENMP)
  return p.threads > 0 ? p.threads : omp_get_max_threads();
#else
  (void)p;
  return 1;
#endif
}

/// Thread t's share [begin, end) of n indices split over T threads.
inline index share_begin(index n, int t, int T) { return n * index(t) / index(T); }

/// Thread t's part of a pass split by `r`: its share of each run, then its share of the rest.
template <class Kernel>
inline void run_split_share(const Kernel& k, const RunSplit& r, int t, int T) {
  index start = 0;
  for (index j = 0; j < r.count; ++j) {
    const index m = r.lengths[j];
    run_range(k, start + share_begin(m, t, T), start + share_begin(m, t + 1, T));
    start += m;
  }
  const index rest = r.size - start;
  run_range(k, start + share_begin(rest, t, T), start + share_begin(rest, t + 1, T));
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
  const bool by_runs = p.runs.size > 0 && p.runs.size == n;
#if defined(_OPENMP)
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num(), team = omp_get_num_threads();
#else
  {
    const int t = 0, team = 1;
#endif
    constexpr index chunk = detail::interleave_of<Kernel>::value;
    if (by_runs)
      detail::run_split_share(k, p.runs, t, team);
    else if constexpr (chunk > 0)
      for (index b = index(t) * chunk; b < n; b += index(team) * chunk)
        detail::run_range(k, b, b + chunk < n ? b + chunk : n);
    else
      detail::run_range(k, detail::share_begin(n, t, team), detail::share_begin(n, t + 1, team));
  }
}

/// The policy a Scene of `points` points steps with: below `scene_serial_below_points` a team of one (every pass on
/// the calling thread); otherwise every pass of 1024 elements or more in parallel (or the policy's own lower
/// `serial_below`), so that each thread keeps the same part of the arrays from pass to pass. Shorter passes (a few
/// muscles' attached ends) touch too few cache lines to matter.
inline OpenMP step_policy(const OpenMP& p, index points) {
  OpenMP s = p;
  if (points < p.scene_serial_below_points)
    s.threads = 1;
  else
    s.serial_below = p.serial_below < 1024 ? p.serial_below : 1024;
  return s;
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
