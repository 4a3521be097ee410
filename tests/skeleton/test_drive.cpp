// Joint drives: a prescribed joint follows its path, and the torque that holds it is the inverse
// dynamics of the leg, computed here by hand; an external torque balances gravity as statics says;
// a tube of the fat's material bent by a prescribed knee to 140 degrees does not invert.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>
#include <sinew/sinew.hpp>

namespace {

using S = double;
using vec3 = Eigen::Vector3d;

constexpr S mass = 3.5, reach = 0.2;  // the shank's mass [kg] and its centre of mass below the knee [m]

/// A rigid leg: the world, and a shank on a knee about x whose centre of mass hangs `reach` below it.
sinew::Skeleton<S> rigid_leg(S damping = 0) {
  sinew::Skeleton<S> sk;
  sinew::BoneSpec<S> shank{"shank", mass, vec3(0, 0, -reach), Eigen::Matrix3d::Identity() * 0.05};
  sinew::JointSpec<S> knee{"knee", 0, vec3::Zero(), vec3(1, 0, 0)};
  knee.damping = damping;
  sk.add_bone(shank, knee);
  return sk;
}

using LegScene = sinew::Scene<sinew::SemiImplicitEuler, sinew::NoCollision, sinew::Serial>;

sinew::SceneOptions<S> options(S dt) {
  sinew::SceneOptions<S> o;
  o.dt = dt;
  return o;
}

}  // namespace

TEST_CASE("JointPath: piecewise linear through its knots, held before the first and after the last", "[skeleton]") {
  const sinew::JointPath<S> p({{0.5, 0.0}, {1.5, 1.0}, {2.0, -0.5}});
  CHECK(p.angle(0.0) == 0.0);
  CHECK(p.rate(0.0) == 0.0);
  CHECK(p.angle(1.0) == Approx(0.5));
  CHECK(p.rate(1.0) == Approx(1.0));
  CHECK(p.angle(1.5) == Approx(1.0));
  CHECK(p.rate(1.5) == Approx(-3.0));  // right-continuous: the next segment's
  CHECK(p.angle(1.75) == Approx(0.25));
  CHECK(p.angle(3.0) == -0.5);
  CHECK(p.rate(3.0) == 0.0);
  CHECK(p.knot_within(1.4, 1.5));
  CHECK_FALSE(p.knot_within(1.5, 1.9));
  CHECK_THROWS_AS(sinew::JointPath<S>({}), sinew::InvalidInput);
  CHECK_THROWS_AS(sinew::JointPath<S>({{1.0, 0.0}, {1.0, 1.0}}), sinew::InvalidInput);
  CHECK_THROWS_AS(sinew::JointPath<S>({{0.0, std::nan("")}}), sinew::InvalidInput);
}

TEST_CASE("Scene::prescribe: the knee follows its path, and the drive's torque is the leg's inverse dynamics",
          "[skeleton][scene]") {
  // between the knots the path's acceleration is 0, so the torque that holds the knee balances
  // gravity and the joint's damper: the centre of mass at (0, r sin q, -r cos q) under m g along
  // -z gives gravity's torque about x, r sin q (-m g); the damper's is -c dq. The drive supplies
  //   tau = m g r sin q + c dq.
  const S c = 0.4, g = 9.81;
  LegScene scene(rigid_leg(c), options(1e-3));
  const sinew::index knee = scene.skeleton().joint_index("knee");
  const sinew::JointPath<S> path({{0.0, 0.0}, {0.4, 1.2}, {1.0, -0.6}});
  scene.prescribe(knee, path);
  REQUIRE(scene.prescribed(knee));
  S worst_angle = 0, worst_torque = 0;
  for (int k = 0; k < 1000; ++k) {
    // semi-implicit Euler evaluates the forces at the state the step starts from
    const S q = scene.joint_angle(knee), dq = scene.joint_velocity(knee);
    scene.step();
    worst_angle = std::max(worst_angle, std::abs(scene.joint_angle(knee) - path.angle(scene.time())));
    const S tau = mass * g * reach * std::sin(q) + c * dq;
    worst_torque = std::max(worst_torque, std::abs(scene.drive_torque(knee) - tau));
  }
  CHECK(worst_angle < 1e-9);
  CHECK(worst_torque < 1e-9);
  // the path moved it, and the torque was not trivially 0
  CHECK(std::abs(scene.joint_angle(knee) - path.angle(1.0)) < 1e-9);
  CHECK(std::abs(mass * g * reach * std::sin(1.2)) > 1);
  // released, it swings under gravity from where the path left it
  scene.release(knee);
  const S before = scene.joint_angle(knee);
  for (int k = 0; k < 100; ++k) scene.step();
  CHECK(scene.drive_torque(knee) == 0);
  CHECK(std::abs(scene.joint_angle(knee) - before) > 1e-3);
}

TEST_CASE("Scene::set_joint_torque: a torque that balances gravity holds the leg still", "[skeleton][scene]") {
  sinew::Skeleton<S> sk = rigid_leg();
  sinew::JointSpec<S> spec = sk.joint(0);
  const S q0 = 0.7;
  // the same leg, started at q0
  sinew::Skeleton<S> leg;
  spec.angle = q0;
  leg.add_bone(sinew::BoneSpec<S>{"shank", mass, vec3(0, 0, -reach), Eigen::Matrix3d::Identity() * 0.05}, spec);
  LegScene scene(leg, options(1e-3));
  const sinew::index knee = scene.skeleton().joint_index("knee");
  scene.set_joint_torque(knee, mass * 9.81 * reach * std::sin(q0));
  for (int k = 0; k < 500; ++k) scene.step();
  CHECK(scene.joint_angle(knee) == Approx(q0).margin(1e-9));
  // half of it: the leg falls back towards 0
  scene.set_joint_torque(knee, 0.5 * mass * 9.81 * reach * std::sin(q0));
  for (int k = 0; k < 100; ++k) scene.step();
  CHECK(scene.joint_angle(knee) < q0 - 1e-3);
  CHECK_THROWS_AS(scene.set_joint_torque(7, 1.0), sinew::InvalidInput);
  CHECK_THROWS_AS(scene.set_joint_torque(knee, std::nan("")), sinew::InvalidInput);
}

TEST_CASE("Scene::prescribe: a bent tube of the material does not invert up to 140 degrees, at two resolutions",
          "[skeleton][scene][skin]") {
  // a tube of fat, 2 to 3 cm from its axis, around a knee at the origin; its inner points ride on
  // the thigh (the world) above and on the shank below, except within the band B of the knee. Bent
  // uniformly over the band by theta, the inside of the bend at r_o keeps 1 - theta r_o / (2 B) of
  // its length (docs/model.md, "Bending at the knee"): 0.59 for B = 9 cm at 140 degrees. The knee
  // is driven to 140 degrees over 1.5 s and held; no element may invert, and none lose more than
  // 70 % of its volume, on 16 rays and 1 cm rings or on 32 rays and 5 mm rings.
  const S ri = 0.02, ro = 0.03, band = 0.09, half = 0.12, theta = 140 * M_PI / 180;
  for (const int rays : {16, 32}) {
    const S ring = rays == 16 ? 0.01 : 0.005;
    sinew::Skeleton<S> sk;
    sk.add_bone(sinew::BoneSpec<S>{"shank", mass, vec3(0, 0, -reach), Eigen::Matrix3d::Identity() * 0.05},
                sinew::JointSpec<S>{"knee", 0, vec3::Zero(), vec3(-1, 0, 0)});
    std::vector<std::vector<vec3>> inner, outer;
    std::vector<S> z;
    const int rings = int(std::lround(2 * half / ring)) + 1;
    for (int r = 0; r < rings; ++r) {
      z.push_back(half - r * ring);
      inner.emplace_back(), outer.emplace_back();
      for (int k = 0; k < rays; ++k) {
        const S t = 2 * M_PI * k / rays;
        inner.back().push_back(vec3(ri * std::cos(t), ri * std::sin(t), z.back()));
        outer.back().push_back(vec3(ro * std::cos(t), ro * std::sin(t), z.back()));
      }
    }
    sinew::SkinSpec<S> spec = sinew::model::layered_lattice<S>(inner, outer, 1);
    sinew::model::apply_material(spec, sinew::model::SkinMaterial<S>{1e4, 900, 0.3});
    for (int r = 0; r < rings; ++r)
      if (std::abs(z[std::size_t(r)]) >= band)
        for (int k = 0; k < rays; ++k) spec.attached.push_back({z[std::size_t(r)] > 0 ? 0 : 1, 2 * (r * rays + k)});
    using Scene =
        sinew::Scene<sinew::SemiImplicitEuler, sinew::NoCollision, sinew::Serial, sinew::ShapeMatchingSkin<S>>;
    sinew::SceneOptions<S> o;
    const Scene probe(sk, o, sinew::ShapeMatchingSkin<S>(spec));
    o.dt = sinew::suggest_dt(probe);
    Scene scene(sk, o, sinew::ShapeMatchingSkin<S>(spec));
    const sinew::index knee = scene.skeleton().joint_index("knee");
    scene.prescribe(knee, sinew::JointPath<S>({{0.0, 0.0}, {1.5, theta}}));
    sinew::index inverted = 0;
    S worst = 1;
    while (scene.time() < 2.0) {
      scene.step();
      if (scene.step_count() % 20 != 0) continue;
      const sinew::SkinQuality<S> q = scene.tissue<0>().quality(scene.positions<0>());
      inverted = std::max(inverted, q.inverted), worst = std::min(worst, q.worst_volume_ratio);
    }
    INFO(rays << " rays: most inverted " << inverted << ", worst volume ratio " << worst);
    CHECK(scene.joint_angle(knee) == Approx(theta).margin(1e-9));
    CHECK(inverted == 0);
    CHECK(worst >= 0.3);
  }
}
