// Test helpers for the collision rules: a static round muscle along x, a box of fat, the
// muscle's prism as an analytic inside test (independent of the rules' winding numbers), and a
// scene of the two.
#pragma once

#include <cmath>

#include <sinew/sinew.hpp>

namespace sinew::test {

constexpr int rod_sides = 16;
constexpr double rod_radius = 0.02, rod_half = 0.1;

/// One muscle along x from -rod_half to rod_half at height y, both ends on the world, with a
/// round surface of rod_sides vertices per ring.
inline SpringMuscle<double> rod(double y = 0, index segments = 8) {
  MuscleSpec<double> m;
  m.name = "rod";
  m.origin = {0, {-rod_half, y, 0}};
  m.insertion = {0, {rod_half, y, 0}};
  m.segments = segments;
  m.mass = 0.1;
  m.stiffness = 1000;
  return SpringMuscle<double>({m});
}

/// Gives every muscle of `muscle` a round surface of radius rod_radius.
inline SpringMuscle<double> with_surfaces(SpringMuscle<double> muscle) {
  SurfaceSpec<double> s;
  s.ring_vertices = rod_sides;
  s.radius_a = s.radius_b = rod_radius;
  s.reference = {0, 1, 0};
  muscle.set_surfaces(std::vector<SurfaceSpec<double>>(static_cast<std::size_t>(muscle.muscle_count()), s));
  return muscle;
}

/// A soft box lattice of n^3 points at spacing h with its corner at `lo`.
inline SkinSpec<double> box(int n, double h, const Eigen::Vector3d& lo) {
  return model::box_lattice<double>(n, n, n, h, 10.0, 0.01, 0.001, lo);
}

/// Inside the static rod's prism: |x| < rod_half and inside the K-gon inscribed in the circle
/// of radius rod_radius (its edges are at distance R cos(pi / K) from the axis).
inline bool inside_rod(const Eigen::Vector3d& p, double tolerance = 0) {
  if (std::abs(p.x()) >= rod_half) return false;
  const double phi = std::atan2(p.z(), p.y());
  const double sector = 2 * M_PI / rod_sides;
  const double mid = (std::floor(phi / sector) + 0.5) * sector;
  return p.y() * std::cos(mid) + p.z() * std::sin(mid) < rod_radius * std::cos(M_PI / rod_sides) - tolerance;
}

/// The outward normal of the rod prism's face under p.
inline Eigen::Vector3d rod_normal(const Eigen::Vector3d& p) {
  const double sector = 2 * M_PI / rod_sides, mid = (std::floor(std::atan2(p.z(), p.y()) / sector) + 0.5) * sector;
  return {0, std::cos(mid), std::sin(mid)};
}

inline SceneOptions<double> still(double dt = 1e-4) {
  SceneOptions<double> o;
  o.dt = dt;
  o.gravity.setZero();
  return o;
}

/// A bone on a locked joint with a capsule of radius r along z through the origin.
inline Skeleton<double> capsule_bone(double r) {
  Skeleton<double> sk;
  BoneSpec<double> bone{"femur", 1.0, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity() * 1e-3};
  bone.capsule_a = Eigen::Vector3d(0, 0, -0.2);
  bone.capsule_b = Eigen::Vector3d(0, 0, 0.2);
  bone.capsule_radius = r;
  JointSpec<double> fixed{"fixed", 0, Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 0, 0)};
  fixed.locked = true;
  sk.add_bone(bone, fixed);
  return sk;
}

/// A scene of a rod muscle (tissue 0) and a fat lattice (tissue 1) under collision rule Rule.
template <class Rule>
using RodScene = BasicScene<double, SemiImplicitEuler, Rule, Serial, SpringMuscle<double>, ShapeMatchingSkin<double>>;

/// Gives every point of tissue 1 (the fat) the velocity u and restarts the energy bound.
template <class Scene>
void push_fat(Scene& scene, const Eigen::Vector3d& u) {
  auto s = scene.state();
  const index off = 3 * scene.template tissue<0>().point_count(), n = scene.template tissue<1>().point_count();
  for (index i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) s.v[off + d * n + i] = u(d);
  scene.reset_energy_reference();
}

}  // namespace sinew::test
