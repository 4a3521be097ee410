// Deterministic block reduction shared by every execution policy: a sum is split into blocks of
// a fixed size, each block is summed in order, and the block sums are added in order.
#pragma once

#include "sinew/core/config.hpp"

/// Marks a for_each loop as free of dependences between iterations, so that it vectorizes
/// without alias checks. The Execution concept requires kernels to be such loops.
#if defined(SINEW_NO_SIMD)
#define SINEW_SIMD_LOOP
#elif defined(_OPENMP)
#define SINEW_SIMD_LOOP _Pragma("omp simd")
#elif defined(__clang__)
#define SINEW_SIMD_LOOP _Pragma("clang loop vectorize(assume_safety)")
#elif defined(__GNUC__)
#define SINEW_SIMD_LOOP _Pragma("GCC ivdep")
#else
#define SINEW_SIMD_LOOP
#endif

namespace sinew::detail {

/// Elements per reduction block. Fixed, so that sums are bitwise equal on any thread count.
inline constexpr index reduce_block = 4096;

inline index block_count(index n) { return (n + reduce_block - 1) / reduce_block; }

template <class T, class Term>
inline T block_sum(index b, index n, T zero, const Term& term) {
  const index end = (b + 1) * reduce_block < n ? (b + 1) * reduce_block : n;
  T s = zero;
  for (index i = b * reduce_block; i < end; ++i) s = s + term(i);
  return s;
}

}  // namespace sinew::detail
