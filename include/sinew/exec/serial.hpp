// The Serial execution policy: kernels run in a plain loop on the calling thread.
#pragma once

#include "sinew/core/config.hpp"
#include "sinew/exec/reduce.hpp"

namespace sinew {

/// Runs every kernel in order on the calling thread.
struct Serial {};

namespace detail {
/// Runs k(i) for i in [begin, end) on the calling thread: Serial's loop, and each OpenMP thread's over its share.
template <class Kernel>
inline void run_range(const Kernel& k, index begin, index end) {
  SINEW_SIMD_LOOP
  for (index i = begin; i < end; ++i) k(i);
}
}  // namespace detail

/// Calls `kernel(i)` for i in [0, n), in order.
template <class Kernel>
inline void for_each(const Serial&, index n, const Kernel& kernel) {
  // a local copy keeps the kernel's pointers in registers; iterations are independent
  const Kernel k = kernel;
  detail::run_range(k, 0, n);
}

/// Sums `term(i)` over i in [0, n) in fixed blocks, so that the result does not depend on the
/// policy or the thread count.
template <class T, class Term>
inline T reduce(const Serial&, index n, T zero, const Term& term) {
  T total = zero;
  for (index b = 0; b < detail::block_count(n); ++b) total = total + detail::block_sum(b, n, zero, term);
  return total;
}

}  // namespace sinew
