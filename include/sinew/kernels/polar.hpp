// The rotation fit of shape matching: the rotation closest to a 3x3 matrix, by the iterative,
// warm-started method of Mueller et al. (2016), with no SVD.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sinew/core/config.hpp"
#include "sinew/core/math.hpp"

namespace sinew::kernels {

/// The rotation matrix of the unit quaternion (w, x, y, z), row-major, in scalar code (so that it
/// vectorises across elements and runs in a GPU thread).
template <class S>
SINEW_HD SINEW_INLINE void quaternion_matrix(S w, S x, S y, S z, S (&r)[9]) {
  const S xx = x * x, yy = y * y, zz = z * z, xy = x * y, xz = x * z, yz = y * z, wx = w * x, wy = w * y, wz = w * z;
  r[0] = 1 - 2 * (yy + zz), r[1] = 2 * (xy - wz), r[2] = 2 * (xz + wy);
  r[3] = 2 * (xy + wz), r[4] = 1 - 2 * (xx + zz), r[5] = 2 * (yz - wx);
  r[6] = 2 * (xz - wy), r[7] = 2 * (yz + wx), r[8] = 1 - 2 * (xx + yy);
}

/// One iteration of the rotation fit on the unit quaternion (w, x, y, z) for the 3x3 matrix a
/// (row-major): with R the quaternion's matrix and r_i, a_i the columns of R and A,
/// \f[ \omega = \frac{\sum_i r_i \times a_i}{\left|\sum_i r_i \cdot a_i\right| + \epsilon}, \f]
/// a Newton step on the rotation's angle (Mueller et al. 2016, Algorithm 1). The turn by omega
/// is applied as the quaternion (1, omega / 2), normalised: the same axis, by the angle
/// 2 atan(|omega| / 2) = |omega| (1 - |omega|^2 / 12 + ...) in place of |omega|, so that the
/// step has no branch and no sin or cos and vectorises across elements; it has the same fixed
/// point. Returns |omega| (before the turn). Branch-free, for CPU loops and GPU threads alike.
template <class S>
SINEW_HD SINEW_INLINE S rotation_step(const S (&a)[9], S& w, S& x, S& y, S& z) {
  S R[9];
  quaternion_matrix(w, x, y, z, R);
  const S r00 = R[0], r01 = R[1], r02 = R[2], r10 = R[3], r11 = R[4], r12 = R[5], r20 = R[6], r21 = R[7], r22 = R[8];
  // sum over columns j of R.col(j) x A.col(j), and of R.col(j) . A.col(j)
  const S nx = (r10 * a[6] - r20 * a[3]) + (r11 * a[7] - r21 * a[4]) + (r12 * a[8] - r22 * a[5]);
  const S ny = (r20 * a[0] - r00 * a[6]) + (r21 * a[1] - r01 * a[7]) + (r22 * a[2] - r02 * a[8]);
  const S nz = (r00 * a[3] - r10 * a[0]) + (r01 * a[4] - r11 * a[1]) + (r02 * a[5] - r12 * a[2]);
  const S dot = (r00 * a[0] + r10 * a[3] + r20 * a[6]) + (r01 * a[1] + r11 * a[4] + r21 * a[7]) +
                (r02 * a[2] + r12 * a[5] + r22 * a[8]);
  const S d = (dot < 0 ? -dot : dot) + S(1e-9);
  // q <- (1, omega / 2) q, normalised, with omega = n / d: the quaternion is formed as
  // (d, n / 2) q, the same one times d > 0, which the normalisation takes out, so that the step
  // divides once (the normalisation's), not twice
  const S hx = S(0.5) * nx, hy = S(0.5) * ny, hz = S(0.5) * nz;
  const S nw = d * w - (hx * x + hy * y + hz * z);
  const S qx = d * x + w * hx + (hy * z - hz * y);
  const S qy = d * y + w * hy + (hz * x - hx * z);
  const S qz = d * z + w * hz + (hx * y - hy * x);
  const S s = S(1) / detail::sqrt_hd(nw * nw + qx * qx + qy * qy + qz * qz);
  w = nw * s, x = qx * s, y = qy * s, z = qz * s;
  return detail::sqrt_hd(nx * nx + ny * ny + nz * nz) / d;
}

/// Rotates the unit quaternion q towards the rotation R that maximises tr(R^T A), starting
/// from q (the last step's rotation), by rotation_step until |omega| < tol (default: 16 machine
/// epsilons) or max_iter iterations; returns the iterations taken. The result is always a proper
/// rotation, also for a reflected A (det A < 0), where it converges to the closest rotation.
/// Source: M. Mueller, J. Bender, N. Chentanez, M. Macklin, "A robust method to extract the
/// rotational part of deformations", Motion in Games 2016, Algorithm 1.
template <class S>
SINEW_HD inline int extract_rotation(const Eigen::Matrix<S, 3, 3>& A, Eigen::Quaternion<S>& q, int max_iter = 20,
                                     S tol = S(16) * Eigen::NumTraits<S>::epsilon()) {
  const S a[9] = {A(0, 0), A(0, 1), A(0, 2), A(1, 0), A(1, 1), A(1, 2), A(2, 0), A(2, 1), A(2, 2)};
  S w = q.w(), x = q.x(), y = q.y(), z = q.z();
  int it = 0;
  while (it < max_iter) {
    ++it;
    if (rotation_step(a, w, x, y, z) < tol) break;
  }
  q = Eigen::Quaternion<S>(w, x, y, z);
  return it;
}

}  // namespace sinew::kernels
