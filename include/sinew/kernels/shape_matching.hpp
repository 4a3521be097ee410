// Shape-matching kernels: the per-element rotation fit (the paper's Eq. 3) and the per-point
// gather of goal forces (the paper's Eq. 2), without races. Element data are stored slot-major
// (slot l of element e at l * elements + e), so that consecutive elements are consecutive in
// memory and the fit vectorises across elements.
#pragma once

#include "sinew/core/config.hpp"
#include "sinew/kernels/polar.hpp"

namespace sinew::kernels {

/// Points per shape-matching element (a hexahedral lattice cell).
inline constexpr int element_vertices = 8;

/// Fits each element's rotation and centroid to its current points.
/// \f[ c = \tfrac18 \textstyle\sum_l x_l,\quad A = \sum_l (x_l - c)\, r_l^{T},\quad R = \mathrm{rot}(A) \f]
/// with r_l the rest offsets from the rest centroid. R maximises \f$\mathrm{tr}(R^T A)\f$, which
/// minimises \f$\sum_l |c + R r_l - x_l|^2\f$ (Mueller et al. 2005, "Meshless deformations
/// based on shape matching", Sec. 3.3); it comes from `iterations` rotation steps, warm-started
/// from the element's last rotation (Mueller et al. 2016). For each slot it stores the element's
/// pull on that point, \f$ P_{e,l} = k_e (c + R r_l) + d_e \bar v_e \f$ (\f$\bar v_e\f$ the
/// mean velocity), so that the gather needs one value per slot (PointGoalAccel).
/// FixedIterations > 0 makes the iteration count a constant (as `iterations` must then be), which
/// lets the compiler vectorise the loop over elements; 0 takes `iterations` at run time.
template <class S>
struct ElementFitArgs {
  const S* x;
  const S* y;
  const S* z;
  const S* vx;
  const S* vy;
  const S* vz;
  index elements;      ///< element count: the slot stride
  const index* verts;  ///< point index per slot
  const S* rx;         ///< rest offset per slot
  const S* ry;
  const S* rz;
  const S* k;        ///< stiffness per element [N/m]
  const S* damping;  ///< damping per element [N s/m]
  S* qw;             ///< rotation per element (warm start in, fit out)
  S* qx;
  S* qy;
  S* qz;
  S* cx;  ///< centroid per element
  S* cy;
  S* cz;
  S* pull_x;  ///< pull per slot: k_e (c + R r) + d_e mean velocity
  S* pull_y;
  S* pull_z;
  int iterations;
};

template <class S, int FixedIterations = 0>
struct ElementFit : ElementFitArgs<S> {
  SINEW_HD SINEW_INLINE void operator()(index e) const {
    const ElementFitArgs<S>& f = *this;
    const S *x = f.x, *y = f.y, *z = f.z, *vx = f.vx, *vy = f.vy, *vz = f.vz, *rx = f.rx, *ry = f.ry, *rz = f.rz;
    const index elements = f.elements;
    const index* verts = f.verts;
    constexpr int L = element_vertices;
    S px[L], py[L], pz[L];
    S sx = 0, sy = 0, sz = 0, ux = 0, uy = 0, uz = 0;
    SINEW_UNROLL
    for (int l = 0; l < L; ++l) {
      const index p = verts[l * elements + e];
      px[l] = x[p], py[l] = y[p], pz[l] = z[p];
      sx += px[l], sy += py[l], sz += pz[l];
      ux += vx[p], uy += vy[p], uz += vz[p];
    }
    const S inv = S(1) / S(L);
    sx *= inv, sy *= inv, sz *= inv, ux *= inv, uy *= inv, uz *= inv;
    // the moment matrix A = sum (x - c) r^T (row-major)
    S a[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    SINEW_UNROLL
    for (int l = 0; l < L; ++l) {
      const index s = l * elements + e;
      const S dx = px[l] - sx, dy = py[l] - sy, dz = pz[l] - sz, r0 = rx[s], r1 = ry[s], r2 = rz[s];
      a[0] += dx * r0, a[1] += dx * r1, a[2] += dx * r2;
      a[3] += dy * r0, a[4] += dy * r1, a[5] += dy * r2;
      a[6] += dz * r0, a[7] += dz * r1, a[8] += dz * r2;
    }
    S w = f.qw[e], qi = f.qx[e], qj = f.qy[e], qk = f.qz[e];
    if constexpr (FixedIterations > 0) {
      SINEW_UNROLL
      for (int it = 0; it < FixedIterations; ++it) rotation_step(a, w, qi, qj, qk);
    } else {
      for (int it = 0; it < f.iterations; ++it) rotation_step(a, w, qi, qj, qk);
    }
    f.qw[e] = w, f.qx[e] = qi, f.qy[e] = qj, f.qz[e] = qk;
    f.cx[e] = sx, f.cy[e] = sy, f.cz[e] = sz;
    // each point's goal, the paper's Eq. 3: g = c + R r; stored as the pull k g + d mean velocity
    S R[9];
    quaternion_matrix(w, qi, qj, qk, R);
    const S ke = f.k[e], de = f.damping[e];
    const S bx = de * ux, by = de * uy, bz = de * uz;
    SINEW_UNROLL
    for (int l = 0; l < L; ++l) {
      const index s = l * elements + e;
      const S r0 = rx[s], r1 = ry[s], r2 = rz[s];
      f.pull_x[s] = ke * (sx + R[0] * r0 + R[1] * r1 + R[2] * r2) + bx;
      f.pull_y[s] = ke * (sy + R[3] * r0 + R[4] * r1 + R[5] * r2) + by;
      f.pull_z[s] = ke * (sz + R[6] * r0 + R[7] * r1 + R[8] * r2) + bz;
    }
  }
};

/// Accelerations of the skin's points: each point gathers the pulls that ElementFit stored for
/// its slots (a padded slot-major list, so no two threads write one point):
/// \f[ f_i = \frac{1}{|E_i|}\sum_{e \ni i} \left[k_e\,(c_e + R_e r_{e,i} - x_i) - d_e\,(v_i - \bar v_e)\right]
///         = \frac{1}{|E_i|}\Big(\sum_{e \ni i} P_{e,i} - K_i x_i - D_i v_i\Big),
///     \qquad a_i = f_i / m_i + g \f]
/// with \f$K_i = \sum_{e\ni i} k_e\f$ and \f$D_i = \sum_{e\ni i} d_e\f$. The goal force is the
/// paper's Eq. 2 with the stiffness k_e of each element; the damper acts on the velocity relative
/// to the element's mean, so a translating lattice is not damped. FixedEntries > 0 makes the
/// entry count a constant (as `entries` must then be), so that the loop over points vectorises.
template <class S>
struct PointGoalAccelArgs {
  const S* x;
  const S* y;
  const S* z;
  const S* vx;
  const S* vy;
  const S* vz;
  index points;       ///< point count: the entry stride
  int entries;        ///< entries per point (the largest element count of a point)
  const index* slot;  ///< entry j of point i at j * points + i; a padding entry names the zero slot
  const S* pull_x;    ///< pulls per slot, from ElementFit (the zero slot last)
  const S* pull_y;
  const S* pull_z;
  const S* k_sum;  ///< K_i
  const S* d_sum;  ///< D_i
  const S* share;  ///< 1 / |E_i| (0 for a point in no element)
  const S* inv_mass;
  S* ax;
  S* ay;
  S* az;
  S gx, gy, gz;  ///< gravity [m/s^2]
};

template <class S, int FixedEntries = 0>
struct PointGoalAccel : PointGoalAccelArgs<S> {
  SINEW_HD SINEW_INLINE void operator()(index i) const {
    const PointGoalAccelArgs<S>& a = *this;
    S fx = 0, fy = 0, fz = 0;
    auto add = [&](int j) {
      const index s = a.slot[j * a.points + i];
      fx += a.pull_x[s], fy += a.pull_y[s], fz += a.pull_z[s];
    };
    if constexpr (FixedEntries > 0) {
      SINEW_UNROLL
      for (int j = 0; j < FixedEntries; ++j) add(j);
    } else {
      for (int j = 0; j < a.entries; ++j) add(j);
    }
    const S K = a.k_sum[i], D = a.d_sum[i];
    fx -= K * a.x[i] + D * a.vx[i];
    fy -= K * a.y[i] + D * a.vy[i];
    fz -= K * a.z[i] + D * a.vz[i];
    const S w = a.inv_mass[i] * a.share[i];
    a.ax[i] = w * fx + a.gx;
    a.ay[i] = w * fy + a.gy;
    a.az[i] = w * fz + a.gz;
  }
};

}  // namespace sinew::kernels
