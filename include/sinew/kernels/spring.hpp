// Spring-chain kernels: the tension of a damped spring with a contraction force, and the
// per-point gather that turns the tensions of a chain into accelerations without races.
#pragma once

#include "sinew/core/config.hpp"
#include "sinew/core/math.hpp"
#include "sinew/core/view.hpp"
#include "sinew/kernels/skeleton.hpp"

namespace sinew::kernels {

/// Tension of one spring (positive pulls its ends together), the paper's Eq. 1 in our form:
/// \f[ T = k\,(l - L) + D\,\dot l + a\,F_{\max}, \qquad \dot l = \hat u\cdot(v_b - v_a) \f]
/// with the contraction term folded into the rest length, \f$ L_{\text{eff}} = L - aF_{\max}/k \f$,
/// so that \f$ T = k\,(l - L_{\text{eff}}) + D\,\dot l \f$ (docs/model.md, "Spring muscle").
/// Source: Nedel & Thalmann 1998 (muscles as mass-spring chains); Provot 1995 (damped springs).
template <class S>
struct SpringTerms {
  S ux, uy, uz;  ///< unit vector from a to b (zero for a spring of zero length)
  S length;      ///< l [m]
  S rate;        ///< dl/dt [m/s]
};

/// Direction, length and length rate of the spring from a to b.
template <class S>
SINEW_HD inline SpringTerms<S> spring_terms(S dx, S dy, S dz, S dvx, S dvy, S dvz) {
  const S l = detail::sqrt_hd(dx * dx + dy * dy + dz * dz);
  const S inv = detail::safe_inverse(l);
  const S ux = dx * inv, uy = dy * inv, uz = dz * inv;
  return {ux, uy, uz, l, ux * dvx + uy * dvy + uz * dvz};
}

/// \f$ T = k (l - L_{\text{eff}}) + D \dot l \f$ [N].
template <class S>
SINEW_HD inline S spring_tension(const SpringTerms<S>& s, S k, S rest_eff, S damping) {
  return k * (s.length - rest_eff) + damping * s.rate;
}

/// Accelerations of the points of spring chains laid out one after another.
///
/// Spring j joins point j and point j+1 (a lattice-ordered layout). A spring between two
/// chains has k = D = 0 and pulls nothing. Each point gathers its two springs, so no two
/// threads write the same point:
/// \f[ a_i = m_i^{-1}\left(T_i \hat u_i - T_{i-1}\hat u_{i-1}\right) + g \f]
/// `operator()(i)` handles the interior point i+1, for i in [0, n-2); `boundary(p)` handles the
/// first and the last point.
template <class S>
struct SpringChainAccel {
  const S* SINEW_RESTRICT x;
  const S* SINEW_RESTRICT y;
  const S* SINEW_RESTRICT z;
  const S* SINEW_RESTRICT vx;
  const S* SINEW_RESTRICT vy;
  const S* SINEW_RESTRICT vz;
  const S* SINEW_RESTRICT k;         ///< per spring [N/m]
  const S* SINEW_RESTRICT rest_eff;  ///< per spring, L - a F_max / k [m]
  const S* SINEW_RESTRICT damping;   ///< per spring [N s/m]
  const S* SINEW_RESTRICT inv_mass;  ///< per point [1/kg]; 0 for attached points
  S* SINEW_RESTRICT ax;
  S* SINEW_RESTRICT ay;
  S* SINEW_RESTRICT az;
  S gx, gy, gz;  ///< gravity [m/s^2]
  index n;       ///< points

  /// Tension times direction of spring j, the force it puts on its first point.
  SINEW_HD void pull(index j, S& fx, S& fy, S& fz) const {
    const SpringTerms<S> s = spring_terms(x[j + 1] - x[j], y[j + 1] - y[j], z[j + 1] - z[j], vx[j + 1] - vx[j],
                                          vy[j + 1] - vy[j], vz[j + 1] - vz[j]);
    const S t = spring_tension(s, k[j], rest_eff[j], damping[j]);
    fx = t * s.ux;
    fy = t * s.uy;
    fz = t * s.uz;
  }

  SINEW_HD void write(index p, S fx, S fy, S fz) const {
    const S w = inv_mass[p];
    ax[p] = w * fx + gx;
    ay[p] = w * fy + gy;
    az[p] = w * fz + gz;
  }

  SINEW_HD void operator()(index i) const {
    const index p = i + 1;
    S rx, ry, rz, lx, ly, lz;
    pull(p, rx, ry, rz);
    pull(p - 1, lx, ly, lz);
    write(p, rx - lx, ry - ly, rz - lz);
  }

  SINEW_HD void boundary(index p) const {
    S fx = 0, fy = 0, fz = 0, sx, sy, sz;
    if (p + 1 < n) {
      pull(p, sx, sy, sz);
      fx += sx, fy += sy, fz += sz;
    }
    if (p > 0) {
      pull(p - 1, sx, sy, sz);
      fx -= sx, fy -= sy, fz -= sz;
    }
    write(p, fx, fy, fz);
  }
};

/// The first (i = 0) and the last point (i = 1) of the chains, SpringChainAccel::boundary, as a pass of two.
template <class S>
struct SpringChainEnds {
  SpringChainAccel<S> chain;
  SINEW_HD void operator()(index i) const { chain.boundary(i == 0 ? 0 : chain.n - 1); }
};

/// An attached chain end that pulls on a moving bone: the force of spring `spring` on its point
/// `point` (sign +1 at the spring's first point, -1 at its second), \f$ F = \pm T\,\hat u \f$.
struct ChainEnd {
  index point, spring, bone;
  int sign;
};

/// The force an attached end exerts on its bone, from the spring that ends there (Eq. 1's tension).
template <class S>
SINEW_HD inline void chain_end_force(const ChainEnd& e, const S* x, const S* y, const S* z, const S* vx, const S* vy,
                                     const S* vz, const S* k, const S* rest_eff, const S* damping, S f[3]) {
  const index j = e.spring;
  const S d[3] = {x[j + 1] - x[j], y[j + 1] - y[j], z[j + 1] - z[j]};
  const SpringTerms<S> s = spring_terms(d[0], d[1], d[2], vx[j + 1] - vx[j], vy[j + 1] - vy[j], vz[j + 1] - vz[j]);
  const S t = spring_tension(s, k[j], rest_eff[j], damping[j]);
  const S inv = detail::safe_inverse(s.length);
  for (int c = 0; c < 3; ++c) {
    const S fc = t * d[c] * inv;
    f[c] = e.sign > 0 ? fc : -fc;
  }
}

/// The joint torques of the attached ends, added to tau in the ends' order (the order a host
/// sum takes): \f$ \tau \mathrel{+}= J^T F \f$ of each end's force (SkeletonModel::add_point_force).
/// A pass of one index: one thread sums every end.
template <class S>
struct ChainEndTorques {
  const ChainEnd* ends;
  index count;
  const S *x, *y, *z, *vx, *vy, *vz, *k, *rest_eff, *damping;
  SkeletonModel<S> skeleton;
  const Pose<S>* poses;
  S* tau;
  SINEW_HD void operator()(index) const {
    for (index i = 0; i < count; ++i) {
      S f[3];
      chain_end_force(ends[i], x, y, z, vx, vy, vz, k, rest_eff, damping, f);
      const index p = ends[i].point;
      skeleton.add_point_force(poses, ends[i].bone, Eigen::Matrix<S, 3, 1>(x[p], y[p], z[p]),
                               Eigen::Matrix<S, 3, 1>(f[0], f[1], f[2]), tau);
    }
  }
};

/// Point i's kinetic and gravitational energy and, for the spring from i to i + 1, its elastic
/// energy \f$ \tfrac12 k (l - L)^2 \f$, the active power \f$ -t \dot l \f$ and the active potential
/// \f$ t_c l \f$ of the tension t_c of the step under way (a reduction's term).
template <class S, class Energy>
struct SpringChainEnergy {
  Points<const S> x, v;
  const S *mass, *k, *rest, *active, *damping;
  const S* committed;  ///< the tensions of the step under way (the potential's)
  S gx, gy, gz;
  index n;
  SINEW_HD Energy operator()(index i) const {
    Energy e;
    const S vx = v.x[i], vy = v.y[i], vz = v.z[i];
    e.kinetic = S(0.5) * mass[i] * (vx * vx + vy * vy + vz * vz);
    e.gravity = -mass[i] * (gx * x.x[i] + gy * x.y[i] + gz * x.z[i]);
    if (i + 1 < n && (k[i] > 0 || damping[i] > 0)) {
      const SpringTerms<S> s = spring_terms(x.x[i + 1] - x.x[i], x.y[i + 1] - x.y[i], x.z[i + 1] - x.z[i],
                                            v.x[i + 1] - vx, v.y[i + 1] - vy, v.z[i + 1] - vz);
      e.elastic = S(0.5) * k[i] * (s.length - rest[i]) * (s.length - rest[i]);
      e.active_power = -active[i] * s.rate;
      e.active_potential = committed[i] * s.length;
    }
    return e;
  }
};

/// The work of a change of tension at fixed lengths, \f$ (t - t_c) l \f$ for the spring from i to
/// i + 1, from the tension of the step before (t_c) to the one now (t): what the active potential
/// jumps by (a reduction's term).
template <class S>
struct SpringTensionWork {
  Points<const S> x;
  const S *active, *committed;
  index n;
  SINEW_HD S operator()(index i) const {
    if (i + 1 >= n || active[i] == committed[i]) return S(0);
    const S dx = x.x[i + 1] - x.x[i], dy = x.y[i + 1] - x.y[i], dz = x.z[i + 1] - x.z[i];
    using std::sqrt;
    return (active[i] - committed[i]) * sqrt(dx * dx + dy * dy + dz * dz);
  }
};

/// Copies n values (one thread each).
template <class S>
struct CopyValues {
  const S* from;
  S* to;
  SINEW_HD void operator()(index i) const { to[i] = from[i]; }
};

/// The same accelerations as SpringChainAccel, a block of `block_size` interior points per
/// call, so that each spring is computed once (for the block's points and the one before)
/// instead of once from each end. `operator()(b)` handles the interior points
/// [1 + b B, min(1 + (b + 1) B, n - 1)); the boundary points stay with `chain.boundary`.
/// For CPU loops; a GPU launch takes SpringChainAccel, one thread per point.
template <class S, int B = 256>
struct SpringChainAccelBlocked {
  static constexpr int block_size = B;
  SpringChainAccel<S> chain;

  /// Number of blocks for the interior points of the chain.
  SINEW_HD index blocks() const { return chain.n > 2 ? (chain.n - 2 + B - 1) / B : 0; }

  SINEW_HD void operator()(index b) const {
    const index first = 1 + b * B;
    const index last = first + B < chain.n - 1 ? first + B : chain.n - 1;
    const index m = last - first;
    // the force of springs first-1 .. last-1 on their first point
    S fx[B + 1], fy[B + 1], fz[B + 1];
    for (index j = 0; j <= m; ++j) chain.pull(first - 1 + j, fx[j], fy[j], fz[j]);
    // each point: its right spring minus its left spring
    for (index i = 0; i < m; ++i) chain.write(first + i, fx[i + 1] - fx[i], fy[i + 1] - fy[i], fz[i + 1] - fz[i]);
  }
};

}  // namespace sinew::kernels
