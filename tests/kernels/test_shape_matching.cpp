// The general shape-matching kernels on one element, against what the fit's definition gives:
// a rigidly moved cube is fitted by its rotation and centroid, so the gather's goal force is 0;
// a stretched cube is pulled back towards the rotation's goal by k_e per unit of distance.
#include <array>
#include <cmath>
#include <vector>

#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <sinew/kernels/grid_shape_matching.hpp>
#include <sinew/kernels/shape_matching.hpp>

namespace {

using S = double;
using vec3 = Eigen::Vector3d;

/// One unit cube element (corners in model::box_lattice's order) fitted and gathered at positions p.
struct OneElement {
  std::array<vec3, 8> rest;
  std::vector<S> x, y, z, vx, vy, vz, rx, ry, rz, k, d, qw, qx, qy, qz, cx, cy, cz, px, py, pz;
  std::vector<sinew::kernels::SlotIndex<S>> verts, slot;
  std::vector<S> k_sum, d_sum, share, inv_mass, ax, ay, az;

  OneElement() {
    for (int l = 0; l < 8; ++l)
      rest[std::size_t(l)] =
          vec3(sinew::kernels::grid_step_x(l), sinew::kernels::grid_step_y(l), sinew::kernels::grid_step_z(l));
    for (int l = 0; l < 8; ++l) {
      const vec3 r = rest[std::size_t(l)] - vec3(0.5, 0.5, 0.5);  // the offset from the rest centroid
      rx.push_back(r.x()), ry.push_back(r.y()), rz.push_back(r.z());
      verts.push_back(sinew::kernels::SlotIndex<S>(l));
      slot.push_back(sinew::kernels::SlotIndex<S>(l));  // point l's one entry is slot l
    }
    k = {200}, d = {0}, qw = {1}, qx = {0}, qy = {0}, qz = {0}, cx = cy = cz = {0};
    px.assign(9, 0), py.assign(9, 0), pz.assign(9, 0);  // 8 slots and the zero slot
    k_sum.assign(8, 200), d_sum.assign(8, 0), share.assign(8, 1), inv_mass.assign(8, 1);
  }
  /// Fits at positions p (zero velocities) with `iterations` rotation steps, gathers, returns the accelerations.
  std::vector<vec3> run(const std::array<vec3, 8>& p, int iterations) {
    x.clear(), y.clear(), z.clear();
    for (const vec3& q : p) x.push_back(q.x()), y.push_back(q.y()), z.push_back(q.z());
    vx.assign(8, 0), vy.assign(8, 0), vz.assign(8, 0), ax.assign(8, 0), ay.assign(8, 0), az.assign(8, 0);
    sinew::kernels::ElementFit<S> fit{{x.data(),  y.data(),     z.data(),  vx.data(), vy.data(), vz.data(),
                                       1,         verts.data(), rx.data(), ry.data(), rz.data(), k.data(),
                                       d.data(),  qw.data(),    qx.data(), qy.data(), qz.data(), cx.data(),
                                       cy.data(), cz.data(),    px.data(), py.data(), pz.data(), iterations}};
    fit(0);
    sinew::kernels::PointGoalAccel<S> gather{{x.data(),
                                              y.data(),
                                              z.data(),
                                              vx.data(),
                                              vy.data(),
                                              vz.data(),
                                              8,
                                              1,
                                              slot.data(),
                                              px.data(),
                                              py.data(),
                                              pz.data(),
                                              k_sum.data(),
                                              d_sum.data(),
                                              share.data(),
                                              inv_mass.data(),
                                              ax.data(),
                                              ay.data(),
                                              az.data(),
                                              0,
                                              0,
                                              0}};
    for (sinew::index i = 0; i < 8; ++i) gather(i);
    std::vector<vec3> a;
    for (std::size_t i = 0; i < 8; ++i) a.emplace_back(ax[i], ay[i], az[i]);
    return a;
  }
};

}  // namespace

TEST_CASE("ElementFit and PointGoalAccel: a rigidly moved element is fitted exactly and feels no force",
          "[kernels][shape_matching]") {
  OneElement e;
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(0.6, vec3(1, 2, 3).normalized()));
  const vec3 shift(0.3, -1.2, 2.0);
  std::array<vec3, 8> p;
  for (std::size_t l = 0; l < 8; ++l) p[l] = turn * e.rest[l] + shift;
  // 30 warm-started steps from the identity converge to the rotation (test_polar: extract_rotation)
  std::vector<vec3> a;
  for (int pass = 0; pass < 3; ++pass) a = e.run(p, 10);
  const vec3 centroid = turn * vec3(0.5, 0.5, 0.5) + shift;
  CHECK((vec3(e.cx[0], e.cy[0], e.cz[0]) - centroid).norm() < 1e-14);
  const Eigen::Quaterniond fitted(e.qw[0], e.qx[0], e.qy[0], e.qz[0]);
  CHECK(fitted.angularDistance(turn) < 1e-10);
  // the goal of each corner is its position: f = k (g - x) = 0, up to k times rounding
  for (const vec3& ai : a) CHECK(ai.norm() < 1e-9);
}

TEST_CASE("ElementFit and PointGoalAccel: a stretched element is pulled back by k_e times the distance to its goal",
          "[kernels][shape_matching]") {
  OneElement e;
  // stretched along x by 1.5 about the rest centroid: the best rotation is the identity (a
  // symmetric stretch), the goals are the rest positions about the same centroid, so corner l
  // feels k (g - x) = -200 * 0.5 * r_x in x and nothing in y and z (share 1, mass 1)
  std::array<vec3, 8> p;
  for (std::size_t l = 0; l < 8; ++l) {
    const vec3 r = e.rest[l] - vec3(0.5, 0.5, 0.5);
    p[l] = vec3(0.5 + 1.5 * r.x(), 0.5 + r.y(), 0.5 + r.z());
  }
  const std::vector<vec3> a = e.run(p, 5);
  CHECK(std::abs(e.qw[0]) == Approx(1).margin(1e-12));
  for (std::size_t l = 0; l < 8; ++l) {
    const S rx = e.rest[l].x() - 0.5;
    CHECK(a[l].x() == Approx(-200 * 0.5 * rx).margin(1e-9));
    CHECK(std::abs(a[l].y()) < 1e-9);
    CHECK(std::abs(a[l].z()) < 1e-9);
  }
}
