// Muscle-surface kernels: the ring frame carried along the axis by parallel transport, and the
// volume-preserving scale of each ring.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sinew/core/config.hpp"
#include "sinew/core/math.hpp"
#include "sinew/core/view.hpp"
#include "sinew/kernels/skeleton.hpp"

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

/// Unit tangent of a chain of n segments at its point f + i (i = 0..n): one-sided at the ends, central inside.
template <class S>
SINEW_HD inline Eigen::Matrix<S, 3, 1> axis_tangent(Points<const S> axis, index f, index n, index i) {
  const index a = i > 0 ? i - 1 : 0, b = i < n ? i + 1 : n;
  return (axis.get(f + b) - axis.get(f + a)).normalized();
}

/// The axis length that ring i (i = 0..n) of the chain of n segments at point f stands for: half
/// of each neighbouring segment (the rest value at rest, the current one in volume_scale).
template <class S>
SINEW_HD inline S ring_length(Points<const S> axis, index f, index n, index i) {
  S covered = S(0);
  if (i > 0) covered += S(0.5) * (axis.get(f + i) - axis.get(f + i - 1)).norm();
  if (i < n) covered += S(0.5) * (axis.get(f + i + 1) - axis.get(f + i)).norm();
  return covered;
}

/// Visits the frame (n, b) of each ring i = 0..n of the chain at axis point f: n starts as `nrm`
/// made normal to the first tangent and is carried along the axis by parallel transport.
SINEW_HD_TEMPLATE
template <class S, class Visit>
SINEW_HD void walk_frames(Points<const S> axis, index f, index n, Eigen::Matrix<S, 3, 1> nrm, Visit&& visit) {
  Eigen::Matrix<S, 3, 1> t = axis_tangent(axis, f, n, 0);
  nrm -= t * t.dot(nrm);
  nrm.normalize();
  for (index i = 0; i <= n; ++i) {
    if (i > 0) {
      const Eigen::Matrix<S, 3, 1> ti = axis_tangent(axis, f, n, i);
      nrm = transport(nrm, t, ti);
      t = ti;
    }
    visit(i, nrm, Eigen::Matrix<S, 3, 1>(t.cross(nrm)));
  }
}

/// Where muscle m's surface lies in a SurfaceModel's arrays: its chain (first axis point,
/// segments, origin bone or -1), vertices per ring, first vertex and first ring.
struct SurfaceChain {
  index first, segments, origin_bone, ring_vertices, first_vertex, first_ring;
};

/// The muscle surfaces of one tissue over plain arrays (MuscleSurface's, or their copies on a
/// device): `update(m, axis, poses)` places muscle m's rings, on host or device alike.
template <class S>
struct SurfaceModel {
  const SurfaceChain* chains;
  const S* sections;     ///< 2 per ring vertex, in vertex order: the rest section in the ring's (n, b) frame [m]
  const S* ring_rest;    ///< per ring: the rest axis length it covers [m]
  const S* n0_local;     ///< 3 per muscle: ring 0's normal in its origin bone's frame
  S *n0_free, *t0_free;  ///< 3 per muscle: ring 0's last normal and tangent, for a muscle with a free end
  S *x, *y, *z;          ///< the vertices
  index muscles;

  /// Places muscle m's vertices for its axis points `axis` (the tissue's points) and the bone
  /// poses: ring i is its rest section, scaled by volume_scale, in the frame walk_frames carries
  /// from ring 0 (its origin bone's rotation, or transported in time for a free end); the two cap
  /// centres are the axis ends.
  SINEW_HD void update(index m, Points<const S> axis, const Pose<S>* poses) const {
    using vec3 = Eigen::Matrix<S, 3, 1>;
    const SurfaceChain c = chains[m];
    const index f = c.first, n = c.segments, K = c.ring_vertices, v0 = c.first_vertex;
    const Points<S> out{x, y, z, 0};
    vec3 t = axis_tangent(axis, f, n, 0);
    vec3 nrm;
    if (c.origin_bone >= 0) {
      nrm = poses[c.origin_bone].R * vec3(n0_local[3 * m], n0_local[3 * m + 1], n0_local[3 * m + 2]);
    } else {
      nrm = transport(vec3(n0_free[3 * m], n0_free[3 * m + 1], n0_free[3 * m + 2]),
                      vec3(t0_free[3 * m], t0_free[3 * m + 1], t0_free[3 * m + 2]), t);
    }
    nrm -= t * t.dot(nrm);
    nrm.normalize();
    if (c.origin_bone < 0)
      for (int k = 0; k < 3; ++k) n0_free[3 * m + k] = nrm(k), t0_free[3 * m + k] = t(k);
    walk_frames(axis, f, n, nrm, [&](index i, const vec3& ni, const vec3& b) {
      const S s = volume_scale(ring_rest[c.first_ring + i], ring_length(axis, f, n, i));
      const vec3 centre = axis.get(f + i);
      for (index k = 0; k < K; ++k) {
        const index v = v0 + i * K + k;
        out.set(v, vec3(centre + s * (sections[2 * v] * ni + sections[2 * v + 1] * b)));
      }
    });
    out.set(v0 + (n + 1) * K, axis.get(f));
    out.set(v0 + (n + 1) * K + 1, axis.get(f + n));
  }
};

/// Every muscle's surface of one tissue follows its axis: one muscle per index.
template <class S>
struct UpdateSurfaces {
  SurfaceModel<S> model;
  Points<const S> axis;
  const Pose<S>* poses;
  SINEW_HD void operator()(index m) const { model.update(m, axis, poses); }
};

}  // namespace sinew::kernels
