// The rotation fit against Eigen's JacobiSVD: the closest rotation U diag(1, 1, det(U V^T)) V^T,
// for well-conditioned, near-degenerate and reflected matrices.
#include <cmath>
#include <limits>
#include <random>

#include <Eigen/SVD>
#include <catch2/catch.hpp>
#include <sinew/kernels/polar.hpp>
#include <sinew/kernels/shape_matching.hpp>

namespace {

/// The rotation that maximises tr(R^T A) over SO(3), from the SVD (Kabsch).
Eigen::Matrix3d closest_rotation(const Eigen::Matrix3d& A) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

Eigen::Matrix3d random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

/// R diag(s) Q: a matrix with chosen singular values and random rotations either side.
Eigen::Matrix3d with_singular_values(std::mt19937& rng, double s0, double s1, double s2) {
  return random_rotation(rng) * Eigen::Vector3d(s0, s1, s2).asDiagonal() * random_rotation(rng);
}

}  // namespace

TEST_CASE("extract_rotation: matches the SVD's closest rotation", "[kernels][polar]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.5, 2.0);
  struct Case {
    const char* name;
    double s0, s1, s2;
  };
  // singular values: spread, near-degenerate (flattened to a plane, or nearly a line), and
  // reflected (a negative one: det A < 0)
  const Case cases[] = {{"well conditioned", 0, 0, 0},
                        {"flattened", 1.5, 0.8, 1e-6},
                        {"nearly a line", 1.0, 1e-3, 1e-4},
                        {"reflected", 1.2, 0.9, -0.3},
                        {"reflected, nearly flat", 1.0, 0.7, -1e-5}};
  for (const Case& c : cases) {
    SECTION(c.name) {
      for (int k = 0; k < 200; ++k) {
        const Eigen::Matrix3d A =
            c.s0 == 0 ? with_singular_values(rng, u(rng), u(rng), u(rng)) : with_singular_values(rng, c.s0, c.s1, c.s2);
        const Eigen::Matrix3d expected = closest_rotation(A);
        // cold start from the identity: the hardest case, up to 100 iterations
        Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
        sinew::kernels::extract_rotation(A, q, 100, 1e-12);
        const Eigen::Matrix3d R = q.toRotationMatrix();
        // a proper rotation with the optimum's objective tr(R^T A). Where A is nearly a line
        // the turn about that line is ill-determined and moves the objective by at most
        // 2 (s1 + |s2|), so there the line itself must be mapped right, and the objective
        // come within that bound
        CHECK(R.determinant() == Approx(1).epsilon(1e-12));
        const double best = (expected.transpose() * A).trace();
        if (c.s1 < 0.01 && c.s0 != 0) {
          Eigen::JacobiSVD<Eigen::Matrix3d> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
          CHECK((R * svd.matrixV().col(0) - svd.matrixU().col(0)).norm() < 1e-6);
          CHECK((R.transpose() * A).trace() >= best - 2 * (c.s1 + std::abs(c.s2)));
        } else {
          CHECK((R.transpose() * A).trace() == Approx(best).epsilon(1e-9));
        }
        if (c.s0 == 0) CHECK((R - expected).norm() < 1e-8);
      }
    }
  }
}

TEST_CASE("extract_rotation: a warm start needs fewer iterations than a cold one", "[kernels][polar]") {
  // each iteration shrinks the angle error by about 1 - (s_j + s_k) / tr(S), linearly, so a
  // start 1e-3 rad away saves the iterations that a start from the identity spends on the
  // first radian
  std::mt19937 rng(11);
  for (int k = 0; k < 100; ++k) {
    const Eigen::Matrix3d R0 = random_rotation(rng);
    // A = R0 S with S symmetric positive definite: its rotation is R0
    const Eigen::Matrix3d A = R0 * Eigen::Vector3d(1.1, 0.95, 1.02).asDiagonal();
    Eigen::Quaterniond warm(R0 * Eigen::AngleAxisd(1e-3, Eigen::Vector3d::UnitX()).toRotationMatrix());
    Eigen::Quaterniond cold = Eigen::Quaterniond::Identity();
    const int iw = sinew::kernels::extract_rotation(A, warm, 200, 1e-11);
    const int ic = sinew::kernels::extract_rotation(A, cold, 200, 1e-11);
    CHECK((warm.toRotationMatrix() - R0).norm() < 1e-9);
    CHECK((cold.toRotationMatrix() - R0).norm() < 1e-9);
    if (Eigen::AngleAxisd(R0).angle() > 0.5) CHECK(iw < ic);
  }
}

TEST_CASE("extract_rotation: float gives the rotation to float precision", "[kernels][polar]") {
  std::mt19937 rng(3);
  for (int k = 0; k < 100; ++k) {
    const Eigen::Matrix3d A = with_singular_values(rng, 1.3, 1.0, 0.7);
    Eigen::Quaternionf q = Eigen::Quaternionf::Identity();
    sinew::kernels::extract_rotation<float>(A.cast<float>(), q, 100, 1e-6f);
    // float: about 1e-6 per entry after the last Newton step
    CHECK((q.toRotationMatrix().cast<double>() - closest_rotation(A)).norm() < 1e-5);
  }
}

TEST_CASE("rotation_step: the step of Mueller et al. (2016) turned by (1, omega / 2), formed without R",
          "[kernels][polar]") {
  // the step as the paper writes it, from R's columns: omega = sum_i r_i x a_i / (|sum_i r_i . a_i|
  // + 1e-9), then q <- (1, omega / 2) q normalised; the kernel forms the same quaternion from
  // Davenport's K (tr(R^T A) = q^T K q). Random matrices (any sign of det A) and rotations. Both
  // round n and d by a few eps |A| (sums of products of A with unit quaternion entries), so q
  // differs by at most 64 eps |A| / |(d, n / 2)| and |omega| by 64 eps |A| (1 / |n| + 1 / d)
  std::mt19937 rng(5);
  std::normal_distribution<double> n01;
  const double eps = std::numeric_limits<double>::epsilon();
  double worst_q = 0, worst_omega = 0;
  for (int k = 0; k < 2000; ++k) {
    Eigen::Matrix3d A;
    for (int e = 0; e < 9; ++e) A(e / 3, e % 3) = n01(rng);
    const Eigen::Quaterniond q0 = Eigen::Quaterniond(n01(rng), n01(rng), n01(rng), n01(rng)).normalized();
    const Eigen::Matrix3d R = q0.toRotationMatrix();
    Eigen::Vector3d num = Eigen::Vector3d::Zero();
    double dot = 0;
    for (int i = 0; i < 3; ++i) num += R.col(i).cross(A.col(i)), dot += R.col(i).dot(A.col(i));
    const double d = std::abs(dot) + 1e-9;
    const Eigen::Vector3d omega = num / d;
    const Eigen::Quaterniond expected =
        (Eigen::Quaterniond(1, omega.x() / 2, omega.y() / 2, omega.z() / 2) * q0).normalized();
    const double a[9] = {A(0, 0), A(0, 1), A(0, 2), A(1, 0), A(1, 1), A(1, 2), A(2, 0), A(2, 1), A(2, 2)};
    double w = q0.w(), x = q0.x(), y = q0.y(), z = q0.z();
    const double got = sinew::kernels::rotation_step(a, w, x, y, z);
    const double q_bound = 64 * eps * A.norm() / std::sqrt(d * d + num.squaredNorm() / 4);
    const double omega_bound = 64 * eps * A.norm() * (1 / num.norm() + 1 / d);
    const Eigen::Vector4d diff(w - expected.w(), x - expected.x(), y - expected.y(), z - expected.z());
    worst_q = std::max(worst_q, diff.cwiseAbs().maxCoeff() / q_bound);
    worst_omega = std::max(worst_omega, std::abs(got - omega.norm()) / omega.norm() / omega_bound);
    // a unit quaternion out
    CHECK(std::abs(w * w + x * x + y * y + z * z - 1) <= 8 * eps);
  }
  CHECK(worst_q <= 1);
  CHECK(worst_omega <= 1);
}

TEST_CASE("rotation_turn: rotation_step's quaternion to a positive factor, and its matrix from 1 / |q|^2",
          "[kernels][polar]") {
  // rotation_turn leaves the turned quaternion unnormalised (K q + (2d - q . K q) q, 2d > 0 times
  // the unit turn) and returns its squared norm; quaternion_matrix(q, 1 / |q|^2) is the matrix of
  // q / |q|. Normalising the one and scaling the other round each entry by a few eps, so both
  // agree with rotation_step and with the unit quaternion's matrix within 16 eps
  std::mt19937 rng(11);
  std::normal_distribution<double> n01;
  std::uniform_real_distribution<double> log_scale(-3, 3);
  const double eps = std::numeric_limits<double>::epsilon();
  for (int k = 0; k < 2000; ++k) {
    double a[9];
    for (double& e : a) e = n01(rng);
    const Eigen::Quaterniond q0 = Eigen::Quaterniond(n01(rng), n01(rng), n01(rng), n01(rng)).normalized();
    double w = q0.w(), x = q0.x(), y = q0.y(), z = q0.z();
    double sw = w, sx = x, sy = y, sz = z;
    sinew::kernels::rotation_step(a, sw, sx, sy, sz);
    const double nn = sinew::kernels::rotation_turn(a, w, x, y, z);
    CHECK(std::abs(nn - (w * w + x * x + y * y + z * z)) <= 4 * eps * nn);
    const double s = 1 / std::sqrt(nn);
    const Eigen::Vector4d unit(w * s, x * s, y * s, z * s), step(sw, sx, sy, sz);
    CHECK((unit - step).cwiseAbs().maxCoeff() <= 16 * eps);
    // the matrix of q / |q| from q's products and 1 / |q|^2, q scaled by 10^-3 to 10^3
    const double f = std::pow(10.0, log_scale(rng));
    const double qw = f * sw, qx = f * sx, qy = f * sy, qz = f * sz;
    double R[9], U[9];
    sinew::kernels::quaternion_matrix(qw, qx, qy, qz, 1 / (qw * qw + qx * qx + qy * qy + qz * qz), R);
    sinew::kernels::quaternion_matrix(sw, sx, sy, sz, U);
    const Eigen::Matrix3d expected = Eigen::Quaterniond(sw, sx, sy, sz).toRotationMatrix();
    for (int e = 0; e < 9; ++e) {
      CHECK(std::abs(R[e] - expected(e / 3, e % 3)) <= 16 * eps);
      CHECK(std::abs(U[e] - expected(e / 3, e % 3)) <= 16 * eps);
    }
  }
}

TEST_CASE("rotation_steps_unnormalised: the steps with the last left unnormalised, none for a count of 0",
          "[kernels][polar]") {
  std::mt19937 rng(12);
  std::normal_distribution<double> n01;
  const double eps = std::numeric_limits<double>::epsilon();
  double a[9];
  for (double& e : a) e = n01(rng);
  const Eigen::Quaterniond q0 = Eigen::Quaterniond(n01(rng), n01(rng), n01(rng), n01(rng)).normalized();
  for (int iterations = 0; iterations <= 3; ++iterations) {
    // the steps one at a time, normalised
    double sw = q0.w(), sx = q0.x(), sy = q0.y(), sz = q0.z();
    for (int it = 0; it < iterations; ++it) sinew::kernels::rotation_step(a, sw, sx, sy, sz);
    double w = q0.w(), x = q0.x(), y = q0.y(), z = q0.z();
    const double nn = sinew::kernels::rotation_steps_unnormalised<0>(a, w, x, y, z, iterations);
    if (iterations == 0) {
      // no step: q as it came, and its squared norm
      CHECK((w == q0.w() && x == q0.x() && y == q0.y() && z == q0.z()));
      CHECK(std::abs(nn - 1) <= 4 * eps);
    }
    const double s = 1 / std::sqrt(nn);
    CHECK(std::abs(w * s - sw) <= 64 * eps);
    CHECK(std::abs(x * s - sx) <= 64 * eps);
    CHECK(std::abs(y * s - sy) <= 64 * eps);
    CHECK(std::abs(z * s - sz) <= 64 * eps);
  }
  // the iteration count as a constant gives the same numbers
  double w = q0.w(), x = q0.x(), y = q0.y(), z = q0.z(), w2 = w, x2 = x, y2 = y, z2 = z;
  const double n2 = sinew::kernels::rotation_steps_unnormalised<2>(a, w, x, y, z, 2);
  const double n0 = sinew::kernels::rotation_steps_unnormalised<0>(a, w2, x2, y2, z2, 2);
  CHECK((n2 == n0 && w == w2 && x == x2 && y == y2 && z == z2));
}
