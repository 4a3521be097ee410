// The geometry's point queries: a segment's entering crossing of a triangle, and atan2_approx
// against std::atan2.
#include <cmath>
#include <vector>

#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <sinew/geometry/closest.hpp>

namespace {

using S = double;
using vec3 = Eigen::Vector3d;

}  // namespace

TEST_CASE("Segment-triangle crossing: entering hits only, at the right parameter", "[collide]") {
  const vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);  // normal +z
  CHECK(sinew::geometry::entering_crossing<S>(vec3(0.2, 0.2, 1), vec3(0.2, 0.2, -1), a, b, c) == Approx(0.5));
  CHECK(sinew::geometry::entering_crossing<S>(vec3(0.2, 0.2, -1), vec3(0.2, 0.2, 1), a, b, c) == -1);  // leaving
  CHECK(sinew::geometry::entering_crossing<S>(vec3(0.8, 0.8, 1), vec3(0.8, 0.8, -1), a, b, c) == -1);  // misses
  CHECK(sinew::geometry::entering_crossing<S>(vec3(0.2, 0.2, 3), vec3(0.2, 0.2, 1), a, b, c) == -1);   // short
  CHECK(sinew::geometry::entering_crossing<S>(vec3(0.1, 0.6, 0.25), vec3(0.3, 0.2, -0.75), a, b, c) == Approx(0.25));
}

TEST_CASE("Segment-triangle crossing: a path through an edge two triangles share hits one of them", "[collide]") {
  // a quad (turned, away from the origin) cut along its diagonal into two triangles facing the
  // same way, (a, b, c) and (c, d, a), so that each computes the shared edge from another corner
  // (as a mesh's triangles do); paths through points of the diagonal, and within 1e-20 m of it
  // on either side, each cross the surface once and must hit at least one of the two
  std::mt19937 rng(11);
  std::uniform_real_distribution<S> u(0, 1);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, vec3(1, 2, 3).normalized()).toRotationMatrix();
  const vec3 o(0.31, -0.17, 0.23);
  auto at = [&](double x, double y, double z) { return vec3(o + R * vec3(0.013 * x, 0.011 * y, z)); };
  const vec3 a = at(0, 0, 0), b = at(1, 0, 0), c = at(1, 1, 0), d = at(0, 1, 0);  // normal +z (turned)
  int missed = 0;
  for (int k = 0; k < 20000; ++k) {
    const double s = u(rng), off = (k % 3 - 1) * 1e-20;  // on the diagonal a-c, or just beside it
    const vec3 p = at(s, s, 0) + R * vec3(off, -off, 0), dir = R * vec3(0.3 * (u(rng) - 0.5), 0.3 * (u(rng) - 0.5), -1);
    const double t1 = sinew::geometry::entering_crossing<S>(p - 0.01 * dir, p + 0.01 * dir, a, b, c),
                 t2 = sinew::geometry::entering_crossing<S>(p - 0.01 * dir, p + 0.01 * dir, c, d, a);
    if (t1 < 0 && t2 < 0) ++missed;
  }
  CHECK(missed == 0);
}

TEST_CASE("atan2_approx: within 2e-6 rad of std::atan2 over every direction and twelve decades", "[collide]") {
  double worst = 0;
  for (int i = 0; i < 720; ++i)
    for (int j = 0; j <= 240; ++j) {
      const double a = 2 * M_PI * (i + 0.37) / 720, r = std::pow(10.0, -6 + 12.0 * j / 240);
      const double y = r * std::sin(a), x = r * std::cos(a);
      double e = std::abs(sinew::geometry::atan2_approx(y, x) - std::atan2(y, x));
      worst = std::max(worst, std::min(e, std::abs(e - 2 * M_PI)));
    }
  CHECK(worst < 2e-6);
  // the axes and the octant borders
  for (const double a : {0.0, M_PI / 4, M_PI / 2, 3 * M_PI / 4, M_PI, -M_PI / 4, -M_PI / 2, -3 * M_PI / 4})
    CHECK(sinew::geometry::atan2_approx(std::sin(a), std::cos(a)) == Approx(a).margin(2e-6));
  CHECK(sinew::geometry::atan2_approx(0.0, 0.0) == 0);
}
