// The muscle-surface kernels against their definitions: parallel transport is the smallest
// rotation between tangents, the volume scale keeps a slab's volume, a ring stands for half of
// each neighbouring segment, and the frames along a planar arc do not twist.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>
#include <sinew/kernels/surface.hpp>

namespace {
using S = double;
using vec3 = Eigen::Vector3d;
}  // namespace

TEST_CASE("transport: the normal turns with the tangent by the smallest rotation, and stays unit",
          "[kernels][surface]") {
  // t0 = x to t1 = y is a quarter turn about z: the normal z is on the axis and stays; the
  // normal y (orthogonal to x) turns to -x
  CHECK((sinew::kernels::transport<S>(vec3(0, 0, 1), vec3(1, 0, 0), vec3(0, 1, 0)) - vec3(0, 0, 1)).norm() < 1e-15);
  CHECK((sinew::kernels::transport<S>(vec3(0, 1, 0), vec3(1, 0, 0), vec3(0, 1, 0)) - vec3(-1, 0, 0)).norm() < 1e-15);
  // parallel tangents: the normal is unchanged
  CHECK((sinew::kernels::transport<S>(vec3(0, 1, 0), vec3(1, 0, 0), vec3(1, 0, 0)) - vec3(0, 1, 0)).norm() < 1e-15);
  // a general turn: the result is unit and normal to t1
  const vec3 t0 = vec3(1, 2, 2) / 3, t1 = vec3(2, -1, 2) / 3;
  const vec3 n0 = t0.cross(vec3(0, 0, 1)).normalized();
  const vec3 n1 = sinew::kernels::transport<S>(n0, t0, t1);
  CHECK(n1.norm() == Approx(1).epsilon(1e-15));
  CHECK(std::abs(n1.dot(t1)) < 1e-15);
  // the rotation's axis t0 x t1 is fixed by it: its component along n is kept
  const vec3 k = t0.cross(t1).normalized();
  CHECK(n1.dot(k) == Approx(n0.dot(k)).margin(1e-15));
}

TEST_CASE("volume_scale and ring_length: a shortened slab keeps its rest volume", "[kernels][surface]") {
  // a slab of rest length L and section A, shortened to l, with its section scaled by s^2:
  // l s^2 A = L A
  for (const S l : {0.5, 0.8, 1.0, 1.3}) {
    const S s = sinew::kernels::volume_scale<S>(1.0, l);
    CHECK(l * s * s == Approx(1.0).epsilon(1e-15));
  }
  // a chain of 3 segments of lengths 1, 2, 4 along x: rings stand for 0.5, 1.5, 3 and 2
  std::vector<S> x = {0, 1, 3, 7}, yz(4, 0);
  const sinew::Points<const S> axis{x.data(), yz.data(), yz.data(), 4};
  CHECK(sinew::kernels::ring_length<S>(axis, 0, 3, 0) == 0.5);
  CHECK(sinew::kernels::ring_length<S>(axis, 0, 3, 1) == 1.5);
  CHECK(sinew::kernels::ring_length<S>(axis, 0, 3, 2) == 3.0);
  CHECK(sinew::kernels::ring_length<S>(axis, 0, 3, 3) == 2.0);
}

TEST_CASE("walk_frames: along a planar arc the frame does not twist out of the plane", "[kernels][surface]") {
  // 12 segments of a quarter circle in the x-y plane: a rotation-minimising frame of a planar
  // curve turns with it about the plane's normal z (Bishop 1975), so a first normal z stays z, and
  // a tilted one keeps its angle to the plane (its z component) while it turns
  const int n = 12;
  std::vector<S> x, y, z;
  for (int i = 0; i <= n; ++i) {
    const double a = 0.5 * M_PI * i / n;
    x.push_back(std::cos(a)), y.push_back(std::sin(a)), z.push_back(0);
  }
  const sinew::Points<const S> axis{x.data(), y.data(), z.data(), n + 1};
  int visited = 0;
  sinew::kernels::walk_frames<S>(axis, 0, n, vec3(0, 0, 1), [&](sinew::index, const vec3& nrm, const vec3& b) {
    CHECK((nrm - vec3(0, 0, 1)).norm() < 1e-12);
    CHECK(std::abs(b.z()) < 1e-12);
    ++visited;
  });
  CHECK(visited == n + 1);
  S z0 = -1;
  sinew::kernels::walk_frames<S>(axis, 0, n, vec3(0.1, 0.2, 1.0), [&](sinew::index i, const vec3& nrm, const vec3&) {
    if (i == 0) z0 = nrm.z();
    CHECK(nrm.z() == Approx(z0).margin(1e-12));
    CHECK(nrm.norm() == Approx(1).epsilon(1e-14));
  });
  CHECK(z0 > 0.9);
}
