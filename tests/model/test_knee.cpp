// The knee model: with the closest-point rule the quadriceps wrap over the knee at 120 degrees
// instead of passing through the femur, and a short flexion with the fat keeps muscle volumes
// and leaves no fat point inside a muscle.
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
