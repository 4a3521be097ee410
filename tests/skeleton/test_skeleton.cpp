// Skeleton: joint torque from a point force, the pendulum period of a swinging shank, energy
// under the symplectic step, and its input checks.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>
#include <sinew/sinew.hpp>

namespace {

using S = double;
using vec3 = Eigen::Vector3d;

/// A world root and one shank on a knee with axis -x at (0, 0, -0.4).
sinew::Skeleton<S> knee_only(S m, S d, S Ixx, S angle = 0) {
  sinew::Skeleton<S> sk;
  sinew::BoneSpec<S> shank{"shank", m, vec3(0, 0, -d), Eigen::Matrix3d::Zero()};
  shank.inertia.diagonal() << Ixx, Ixx, 0.1 * Ixx;
  sinew::JointSpec<S> knee{"knee", 0, vec3(0, 0, -0.4), vec3(-1, 0, 0), angle};
  sk.add_bone(shank, knee);
  return sk;
}

template <class I>
using BoneScene = sinew::BasicScene<S, I, sinew::NoCollision, sinew::Serial>;

}  // namespace

TEST_CASE("Skeleton: the torque of a point force matches a hand computation", "[skeleton]") {
  auto sk = knee_only(3, 0.2, 0.05, 0.5);
  std::vector<sinew::Pose<S>> poses(2);
  const S th = 0.5, dth = 0;
  sk.forward(&th, &dth, poses.data());
  // the shank point 0.2 m below the knee in its frame, rotated by 0.5 rad about -x
  const vec3 p = poses[1].point(vec3(0, 0, -0.2));
  CHECK(p.y() == Approx(-0.2 * std::sin(0.5)));
  CHECK(p.z() == Approx(-0.4 - 0.2 * std::cos(0.5)));
  // tau = ((p - p_knee) x F) . a with F = (0, 10, 0), a = (-1, 0, 0): by hand
  // (r_y, r_z) = (-0.2 sin, -0.2 cos): (r x F)_x = r_y F_z - r_z F_y = 0.2 cos(0.5) * 10
  S tau = 0;
  sk.add_point_force(poses.data(), 1, p, vec3(0, 10, 0), &tau);
  CHECK(tau == Approx(-2 * std::cos(0.5)));
}

TEMPLATE_TEST_CASE("Skeleton: a swinging shank has the pendulum's small-angle period", "[skeleton]",
                   sinew::SemiImplicitEuler, sinew::VelocityVerlet, sinew::RK4) {
  // T = 2 pi sqrt(I_knee / (m g d)), I_knee = I_xx + m d^2 (parallel axes)
  const S m = 3.16, d = 0.19, Ixx = 0.039, g = 9.81, theta0 = 0.01;
  sinew::SceneOptions<S> o;
  o.dt = 1e-4;
  BoneScene<TestType> scene(knee_only(m, d, Ixx, theta0), o);
  const S expected = 2 * M_PI * std::sqrt((Ixx + m * d * d) / (m * g * d));
  std::vector<S> crossings;
  S prev = scene.joint_angle(0);
  while (crossings.size() < 5 && scene.time() < 10) {
    scene.step();
    const S a = scene.joint_angle(0);
    if (prev > 0 && a <= 0) crossings.push_back(scene.time() - o.dt * a / (a - prev));
    prev = a;
  }
  REQUIRE(crossings.size() == 5);
  // 1e-3: the amplitude correction theta0^2 / 16 is 6e-6, the step's phase error O((w dt)^2)
  CHECK((crossings.back() - crossings.front()) / 4 == Approx(expected).epsilon(1e-3));
}

TEST_CASE("Skeleton: a swinging shank keeps its energy within the symplectic bound", "[skeleton]") {
  // Symplectic Euler conserves H~ = H - (h/2) dH/dp dH/dq + O(h^2). With |dtheta| |V'| <= w E
  // (E above rest, w = sqrt(m g d / I)) the energy stays within h w E_0 of its start.
  const S m = 3.16, d = 0.19, Ixx = 0.039, g = 9.81;
  sinew::SceneOptions<S> o;
  o.dt = 2e-3;
  BoneScene<sinew::SemiImplicitEuler> scene(knee_only(m, d, Ixx, 0.3), o);
  const S w = std::sqrt(m * g * d / (Ixx + m * d * d));
  const S e_rest = m * g * (-0.4 - d);  // gravity energy -m g.c at the bottom, g = (0, 0, -9.81)
  const S e0 = scene.energy().total() - e_rest;
  S worst = 0;
  for (int n = 0; n < 100000; ++n) {
    scene.step();
    worst = std::max(worst, std::abs(scene.energy().total() - e_rest - e0));
  }
  CHECK(worst <= o.dt * w * e0);
  CHECK(worst > 0.1 * o.dt * w * e0);  // the bound is of the right order, not vacuous
}

TEST_CASE("Skeleton: bad input is rejected with a message that names it", "[skeleton][input]") {
  sinew::Skeleton<S> sk;
  sinew::JointSpec<S> j{"knee", 0, vec3(0, 0, -0.4), vec3(-1, 0, 0)};
  CHECK_THROWS_WITH(sk.add_bone(sinew::BoneSpec<S>{"shank", -1.0}, j),
                    Catch::Contains("'shank'") && Catch::Contains("mass must be >= 0"));
  j.parent = 3;
  CHECK_THROWS_WITH(sk.add_bone(sinew::BoneSpec<S>{"shank", 1.0}, j), Catch::Contains("parent bone 3 does not exist"));
  j.parent = 0;
  j.axis = vec3::Zero();
  CHECK_THROWS_WITH(sk.add_bone(sinew::BoneSpec<S>{"shank", 1.0}, j), Catch::Contains("axis"));
}
