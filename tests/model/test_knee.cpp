// The knee model: with the closest-point rule the quadriceps wrap over the knee at 120 degrees
// instead of passing through the femur, a short flexion with the fat keeps muscle volumes and
// leaves no fat point inside a muscle, and the fat's inner surface rises no steeper than its limit.
#include <cmath>

#include <catch2/catch.hpp>
#include <sinew/sinew.hpp>

namespace {
using S = double;
}

TEST_CASE("knee model: at 120 degrees the quadriceps stay outside the femur", "[model]") {
  auto model = sinew::model::knee_model<S>();
  sinew::SceneOptions<S> o;
  o.dt = 2e-4;
  sinew::Scene<sinew::SemiImplicitEuler, sinew::ClosestPointProjection, sinew::Serial, sinew::SpringMuscle<S>> scene(
      model.skeleton, o, model.muscles);
  auto& m = scene.tissue<0>();
  m.set_activation(0, 0.85);
  m.set_activation(1, 0.85);
  const sinew::index knee = scene.skeleton().joint_index("knee");
  while (scene.joint_angle(knee) < 120 * M_PI / 180 && scene.time() < 3) scene.step();
  REQUIRE(scene.joint_angle(knee) >= 120 * M_PI / 180);
  // every free axis point of each quadriceps head keeps the femur capsule's radius plus its
  // own rest radius from the capsule's axis (the rule's offset is 1e-6 m)
  const auto& femur = scene.skeleton().bone(scene.skeleton().bone_index("thigh"));
  const auto pose = scene.current_poses()[scene.skeleton().bone_index("thigh")];
  const Eigen::Vector3d a = pose.point(femur.capsule_a), b = pose.point(femur.capsule_b);
  const auto x = scene.positions<0>();
  for (const char* name : {"rectus_femoris", "vastus_lateralis", "vastus_medialis", "vastus_intermedius"}) {
    const sinew::index q = m.muscle_index(name);
    for (sinew::index i = m.first_point(q) + 1; i < m.first_point(q) + m.muscle(q).segments; ++i) {
      const Eigen::Vector3d p = x.get(i);
      const S d = (p - sinew::geometry::closest_on_segment<S>(p, a, b)).norm();
      CHECK(d >= femur.capsule_radius + m.rest_radius(q) - 1e-9);
    }
  }
}

TEST_CASE("knee model: a short flexion with the fat keeps muscle volumes and the fat out of the muscles", "[model]") {
  auto model = sinew::model::knee_model<S>();
  sinew::SceneOptions<S> o;
  o.dt = 2e-4;
  o.check_interval = 10;
  sinew::Scene<sinew::SemiImplicitEuler, sinew::ClosestPointProjection, sinew::OpenMP, sinew::SpringMuscle<S>,
               sinew::ShapeMatchingSkin<S>>
      scene(model.skeleton, o, model.muscles, model.fat);
  auto& m = scene.tissue<0>();
  m.set_activation(0, 0.7);
  m.set_activation(1, 0.7);
  scene.advance(0.4);
  const sinew::index knee = scene.skeleton().joint_index("knee");
  CHECK(scene.joint_angle(knee) > 30 * M_PI / 180);
  const auto d = sinew::diagnose(scene);
  // volume: within 1 % of rest (DESIGN.md section 5)
  for (S r : d.muscle_volume_ratio) CHECK(r == Approx(1).margin(0.01));
  // after the rule no fat point is inside a muscle (diagnose's own winding-number test)
  CHECK(d.max_penetration == 0);
}

TEST_CASE("limit_inner_slope: the least outward lift that bounds the inner surface's rise", "[model]") {
  // one ring of 8 rays around the origin at radius 2 cm, one ray at 5 cm (a muscle's edge), and a
  // second ring 1 cm below at 2 cm: with slope 0.3, each point ends at the largest of its
  // neighbours' radii less 0.3 times their distance, and only rises
  using vec3 = Eigen::Vector3d;
  const int K = 8;
  std::vector<std::vector<vec3>> inner(2), outer(2);
  const std::vector<vec3> centres = {vec3(0, 0, 0), vec3(0, 0, -0.01)};
  for (int r = 0; r < 2; ++r)
    for (int k = 0; k < K; ++k) {
      const double t = 2 * M_PI * k / K, ri = (r == 0 && k == 0) ? 0.05 : 0.02;
      inner[r].push_back(centres[r] + ri * vec3(std::cos(t), std::sin(t), 0));
      outer[r].push_back(centres[r] + 0.06 * vec3(std::cos(t), std::sin(t), 0));
    }
  const auto before = inner;
  sinew::model::limit_inner_slope<double>(inner, outer, centres, 0.3, 0.01);
  auto radius = [&](int r, int k) { return (inner[r][k] - centres[r]).norm(); };
  // the muscle's point stays; its neighbours in the ring rise to 5 cm less 0.3 times their distance
  CHECK(radius(0, 0) == Approx(0.05));
  const double d01 = (before[0][0] - before[0][1]).norm();
  CHECK(radius(0, 1) == Approx(std::max(0.02, 0.05 - 0.3 * d01)));
  CHECK(radius(0, 7) == Approx(radius(0, 1)));
  // the ring below: 5 cm less 0.3 times the distance from the muscle's point to its own (at 2 cm)
  CHECK(radius(1, 0) == Approx(0.05 - 0.3 * (before[0][0] - before[1][0]).norm()));
  for (int r = 0; r < 2; ++r)
    for (int k = 0; k < K; ++k) {
      // no point moved inwards, every rise within the slope, the fat at least 1 cm thick
      CHECK(radius(r, k) >= (before[r][k] - centres[r]).norm() - 1e-15);
      CHECK(inner[r][k].z() == centres[r].z());
      CHECK((outer[r][k] - inner[r][k]).norm() >= 0.01 - 1e-12);
      const int k2 = (k + 1) % K;
      CHECK(std::abs(radius(r, k) - radius(r, k2)) <= 0.3 * (before[r][k] - before[r][k2]).norm() + 1e-12);
    }
  // slope 0 leaves the rings as they were
  auto again = before;
  auto outer2 = outer;
  sinew::model::limit_inner_slope<double>(again, outer2, centres, 0, 0.01);
  for (int r = 0; r < 2; ++r)
    for (int k = 0; k < K; ++k) CHECK(again[r][k] == before[r][k]);
}
