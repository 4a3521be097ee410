// Small scalar helpers that work on host and device: square root, finiteness, clamping.
#pragma once

#include <cmath>

#include "sinew/core/config.hpp"

namespace sinew::detail {

template <class S>
SINEW_HD inline S sqrt_hd(S x) {
  using std::sqrt;
  return sqrt(x);
}

template <class S>
SINEW_HD inline bool is_finite_hd(S x) {
  // x - x is NaN for both NaN and +-Inf, and 0 otherwise
  return (x - x) == (x - x);
}

template <class S>
SINEW_HD inline S abs_hd(S x) {
  return x < S(0) ? -x : x;
}

/// The smaller and the larger of a and b, as std::min and std::max (a on a tie).
template <class S>
SINEW_HD inline S min_hd(S a, S b) {
  return b < a ? b : a;
}
template <class S>
SINEW_HD inline S max_hd(S a, S b) {
  return a < b ? b : a;
}

/// 1/x for x > 0 and 0 otherwise: a direction of zero length contributes no force.
template <class S>
SINEW_HD inline S safe_inverse(S x) {
  return x > S(0) ? S(1) / x : S(0);
}

}  // namespace sinew::detail
