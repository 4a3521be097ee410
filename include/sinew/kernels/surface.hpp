// Muscle-surface kernels: the ring frame carried along the axis by parallel transport, and the
// volume-preserving scale of each ring.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sinew/core/config.hpp"
#include "sinew/core/math.hpp"

namespace sinew::kernels {

/// Carries the normal n (orthogonal to tangent t0) to the tangent t1 by the smallest rotation
/// that takes t0 to t1: the discrete parallel transport of Bishop frames, which adds no twist
/// about the axis. Source: R. L. Bishop, "There is more than one way to frame a curve",
/// Amer. Math. Monthly 82 (1975); W. Wang et al., "Computation of rotation minimizing frames",
/// ACM TOG 27 (2008) (the rotation method).
template <class S>
SINEW_HD inline Eigen::Matrix<S, 3, 1> transport(const Eigen::Matrix<S, 3, 1>& n, const Eigen::Matrix<S, 3, 1>& t0,
                                                 const Eigen::Matrix<S, 3, 1>& t1) {
  const Eigen::Matrix<S, 3, 1> axis = t0.cross(t1);
  const S s = detail::sqrt_hd(axis.squaredNorm()), c = t0.dot(t1);
  Eigen::Matrix<S, 3, 1> out = n;
  if (s > S(1e-12)) {
    // Rodrigues: rotate by the angle atan2(s, c) about axis / s
    const Eigen::Matrix<S, 3, 1> k = axis / s;
    out = n * c + k.cross(n) * s + k * (k.dot(n)) * (S(1) - c);
  }
  // remove what rounding left along t1, and renormalise
  out -= t1 * t1.dot(out);
  return out * detail::safe_inverse(detail::sqrt_hd(out.squaredNorm()));
}

/// Scale of a ring's rest cross-section that keeps the volume it stands for:
/// \f$ s = \sqrt{\bar L / \bar l} \f$, with \f$\bar L, \bar l\f$ the rest and current axis
/// length that the ring covers (half of each neighbouring segment). A slab of length l and
/// area s^2 A then has the rest volume L A: thickness grows as length shrinks.
template <class S>
SINEW_HD inline S volume_scale(S rest_length, S length) {
  return detail::sqrt_hd(rest_length * detail::safe_inverse(length));
}

}  // namespace sinew::kernels
