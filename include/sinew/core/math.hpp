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

/// 1/x for x > 0 and 0 otherwise: a direction of zero length contributes no force.
template <class S>
SINEW_HD inline S safe_inverse(S x) {
  return x > S(0) ? S(1) / x : S(0);
}

}  // namespace sinew::detail
