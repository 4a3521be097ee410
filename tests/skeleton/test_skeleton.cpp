// Skeleton: joint torque from a point force, the pendulum period of a swinging shank, energy
// under the symplectic step, and its input checks.
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/LU>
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

TEST_CASE("Skeleton: a double pendulum has the closed-form mass matrix and accelerations", "[skeleton]") {
  // point masses m1, m2 at l1 below joint 1 and l2 below joint 2 (which sits at bone 1's mass),
  // both joints about +x, angles q1 (absolute) and q2 (relative). With p = q1 + q2:
  //   M = [[(m1 + m2) l1^2 + m2 l2^2 + 2 m2 l1 l2 cos q2, m2 l2^2 + m2 l1 l2 cos q2],
  //        [m2 l2^2 + m2 l1 l2 cos q2,                   m2 l2^2]]
  // and at rest M ddq = Q, Q = -dV/dq = -g ((m1 + m2) l1 sin q1 + m2 l2 sin p, m2 l2 sin p)
  // (V = -(m1 + m2) g l1 cos q1 - m2 g l2 cos p).
  const S m1 = 2, m2 = 1.5, l1 = 0.5, l2 = 0.4, g = 9.81, q1 = 0.4, q2 = 0.7;
  sinew::Skeleton<S> sk;
  sk.add_bone(sinew::BoneSpec<S>{"upper", m1, vec3(0, 0, -l1)},
              sinew::JointSpec<S>{"j1", 0, vec3::Zero(), vec3(1, 0, 0)});
  sk.add_bone(sinew::BoneSpec<S>{"lower", m2, vec3(0, 0, -l2)},
              sinew::JointSpec<S>{"j2", 1, vec3(0, 0, -l1), vec3(1, 0, 0)});
  const S th[2] = {q1, q2}, rate[2] = {0, 0}, tau[2] = {0, 0};
  std::vector<sinew::Pose<S>> poses(3);
  sk.forward(th, rate, poses.data());
  const S c = std::cos(q2), p = q1 + q2;
  const S M11 = (m1 + m2) * l1 * l1 + m2 * l2 * l2 + 2 * m2 * l1 * l2 * c, M12 = m2 * l2 * l2 + m2 * l1 * l2 * c,
          M22 = m2 * l2 * l2;
  const Eigen::MatrixXd M = sk.mass_matrix(poses.data(), rate);
  // each entry is a few products and sums of O(1) values: 1e-14 relative is 50 eps
  CHECK(M(0, 0) == Approx(M11).epsilon(1e-14));
  CHECK(M(0, 1) == Approx(M12).epsilon(1e-14));
  CHECK(M(1, 0) == Approx(M12).epsilon(1e-14));
  CHECK(M(1, 1) == Approx(M22).epsilon(1e-14));
  const S Q1 = -g * ((m1 + m2) * l1 * std::sin(q1) + m2 * l2 * std::sin(p)), Q2 = -g * m2 * l2 * std::sin(p);
  const S det = M11 * M22 - M12 * M12;
  S a[2];
  sk.accelerations(poses.data(), th, rate, vec3(0, 0, -g), tau, a);
  // Cramer's rule; the elimination's error is a few eps times the condition number (about 10 here)
  CHECK(a[0] == Approx((Q1 * M22 - M12 * Q2) / det).epsilon(1e-12));
  CHECK(a[1] == Approx((M11 * Q2 - M12 * Q1) / det).epsilon(1e-12));
}

TEST_CASE("Skeleton: the elimination solves a four-joint chain as a residual bound demands", "[skeleton]") {
  // with no velocity, gravity, damping or limits, ddq solves M ddq = tau; Gaussian elimination
  // with partial pivoting is backward stable: |M x - tau| <= c n eps (|M| |x| + |tau|), c = 8 taken
  sinew::Skeleton<S> sk;
  const vec3 axes[4] = {vec3(1, 0, 0), vec3(0, 1, 0), vec3(0.3, 0, 1), vec3(1, 1, 0)};
  for (int b = 0; b < 4; ++b) {
    sinew::BoneSpec<S> bone{"b" + std::to_string(b), 1.0 + b, vec3(0.05 * b, 0.02, -0.3)};
    bone.inertia.diagonal() << 0.02, 0.03 + 0.01 * b, 0.01;
    sk.add_bone(bone,
                sinew::JointSpec<S>{"j" + std::to_string(b), b, b == 0 ? vec3::Zero() : vec3(0.01, 0, -0.3), axes[b]});
  }
  REQUIRE(sk.dof_count() == 4);
  const S th[4] = {0.3, -1.1, 0.8, 2.0}, rate[4] = {0, 0, 0, 0}, tau[4] = {1.5, -0.7, 0.2, 3.0};
  std::vector<sinew::Pose<S>> poses(5);
  sk.forward(th, rate, poses.data());
  S x[4];
  sk.accelerations(poses.data(), th, rate, vec3::Zero(), tau, x);
  const Eigen::MatrixXd M = sk.mass_matrix(poses.data(), rate);
  const Eigen::Map<const Eigen::Vector4d> xv(x), tv(tau);
  const Eigen::Vector4d residual = M * xv - tv;
  const S bound = 8 * 4 * std::numeric_limits<S>::epsilon() * (M.cwiseAbs() * xv.cwiseAbs() + tv.cwiseAbs()).maxCoeff();
  CHECK(residual.cwiseAbs().maxCoeff() <= bound);
  // and it is the solution Eigen's LU gives, within the condition number's reach
  const Eigen::Vector4d ref = M.partialPivLu().solve(tv);
  const S kappa = M.norm() * M.inverse().norm();
  CHECK((xv - ref).norm() <= 64 * kappa * std::numeric_limits<S>::epsilon() * ref.norm());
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
