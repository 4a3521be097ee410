// Shape-matching kernels: the per-element rotation fit (the paper's Eq. 3) and the per-point
// gather of goal forces (the paper's Eq. 2), without races.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sinew/core/config.hpp"
#include "sinew/kernels/polar.hpp"

namespace sinew::kernels {

/// Points per shape-matching element (a hexahedral lattice cell).
inline constexpr int element_vertices = 8;

/// Fits each element's rotation and centroid to its current points.
/// \f[ c = \tfrac18 \textstyle\sum_l x_l,\quad A = \sum_l (x_l - c)\, r_l^{T},\quad R = \mathrm{rot}(A) \f]
/// with r_l the rest offsets from the rest centroid. R maximises \f$\mathrm{tr}(R^T A)\f$, which
/// minimises \f$\sum_l |c + R r_l - x_l|^2\f$ (Mueller et al. 2005, "Meshless deformations
/// based on shape matching", Sec. 3.3); it comes from extract_rotation, warm-started from the
/// element's last rotation (Mueller et al. 2016). Also stores the element's mean velocity.
template <class S>
struct ElementFit {
  const S* x;
  const S* y;
  const S* z;
  const S* vx;
  const S* vy;
  const S* vz;
  const index* verts;  ///< 8 point indices per element
  const S* rx;         ///< rest offsets, 8 per element
  const S* ry;
  const S* rz;
  S* qw;  ///< rotation per element (warm start in, fit out)
  S* qx;
  S* qy;
  S* qz;
  S* cx;  ///< centroid per element
  S* cy;
  S* cz;
  S* mvx;  ///< mean velocity per element
  S* mvy;
  S* mvz;
  S* goal_x;  ///< goal position per slot (8 per element): c + R r
  S* goal_y;
  S* goal_z;
  int iterations;

  SINEW_HD void operator()(index e) const {
    using vec3 = Eigen::Matrix<S, 3, 1>;
    // centroid and mean velocity
    vec3 c = vec3::Zero(), mv = vec3::Zero();
    for (int l = 0; l < element_vertices; ++l) {
      const index p = verts[element_vertices * e + l];
      c += vec3(x[p], y[p], z[p]);
      mv += vec3(vx[p], vy[p], vz[p]);
    }
    c *= S(1) / S(element_vertices);
    mv *= S(1) / S(element_vertices);
    // the moment matrix A = sum (x - c) r^T and its rotation
    Eigen::Matrix<S, 3, 3> A = Eigen::Matrix<S, 3, 3>::Zero();
    for (int l = 0; l < element_vertices; ++l) {
      const index k = element_vertices * e + l, p = verts[k];
      A += (vec3(x[p], y[p], z[p]) - c) * vec3(rx[k], ry[k], rz[k]).transpose();
    }
    Eigen::Quaternion<S> q(qw[e], qx[e], qy[e], qz[e]);
    extract_rotation(A, q, iterations);
    qw[e] = q.w(), qx[e] = q.x(), qy[e] = q.y(), qz[e] = q.z();
    cx[e] = c(0), cy[e] = c(1), cz[e] = c(2);
    mvx[e] = mv(0), mvy[e] = mv(1), mvz[e] = mv(2);
    // the goal of each of its points, the paper's Eq. 3: g = c + R r
    const Eigen::Matrix<S, 3, 3> R = q.toRotationMatrix();
    for (int l = 0; l < element_vertices; ++l) {
      const index k = element_vertices * e + l;
      const vec3 g = c + R * vec3(rx[k], ry[k], rz[k]);
      goal_x[k] = g(0), goal_y[k] = g(1), goal_z[k] = g(2);
    }
  }
};

/// Accelerations of the skin's points: each point gathers the goals that ElementFit stored for it
/// (a compressed list, so no two threads write one point):
/// \f[ f_i = \frac{1}{|E_i|}\sum_{e \ni i} \left[k_e\,(c_e + R_e r_{e,i} - x_i) - d_e\,(v_i - \bar v_e)\right],
///     \qquad a_i = f_i / m_i + g \f]
/// The goal force is the paper's Eq. 2 with the stiffness k_e of each element; the damper acts
/// on the velocity relative to the element's mean, so a translating lattice is not damped.
template <class S>
struct PointGoalAccel {
  const S* x;
  const S* y;
  const S* z;
  const S* vx;
  const S* vy;
  const S* vz;
  const index* start;  ///< point i's entries are [start[i], start[i + 1])
  const index* slot;   ///< entry -> element * 8 + local vertex
  const S* goal_x;     ///< goals per slot, from ElementFit
  const S* goal_y;
  const S* goal_z;
  const S* mvx;  ///< mean velocity per element
  const S* mvy;
  const S* mvz;
  const S* k;        ///< per element [N/m]
  const S* damping;  ///< per element [N s/m]
  const S* inv_mass;
  S* ax;
  S* ay;
  S* az;
  S gx, gy, gz;  ///< gravity [m/s^2]

  SINEW_HD void operator()(index i) const {
    using vec3 = Eigen::Matrix<S, 3, 1>;
    const vec3 xi(x[i], y[i], z[i]), vi(vx[i], vy[i], vz[i]);
    vec3 f = vec3::Zero();
    const index b = start[i], n = start[i + 1] - b;
    for (index j = b; j < b + n; ++j) {
      const index s = slot[j], e = s / element_vertices;
      f += k[e] * (vec3(goal_x[s], goal_y[s], goal_z[s]) - xi) - damping[e] * (vi - vec3(mvx[e], mvy[e], mvz[e]));
    }
    const S w = n > 0 ? inv_mass[i] / S(n) : S(0);
    ax[i] = w * f(0) + gx;
    ay[i] = w * f(1) + gy;
    az[i] = w * f(2) + gz;
  }
};

}  // namespace sinew::kernels
