// MuscleSurface: closed and outward, the rest volume of a polygonal prism, volume kept within
// 1 % while the axis shortens by 30 % and bends, and a twist-free frame.
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>
#include <sinew/sinew.hpp>

namespace {

using S = double;
using vec3 = Eigen::Vector3d;

/// One straight muscle along -z from the origin, n segments, total length L.
struct Straight {
  sinew::index n = 10;
  S L = 0.3;
  sinew::Skeleton<S> sk;
  sinew::SpringMuscle<S> muscle;
  std::vector<S> q, v;
  sinew::Pose<S> root{};

  Straight() : muscle({spec(10, 0.3)}), q(3 * 11), v(3 * 11) {
    muscle.bind(sk);
    muscle.initial_state(&root, axis(), sinew::points_in_blocks(v.data(), n + 1));
  }
  static sinew::MuscleSpec<S> spec(sinew::index n, S L) {
    sinew::MuscleSpec<S> m;
    m.name = "m";
    m.origin = {0, {0, 0, 0}};
    m.segments = n;
    m.mass = 0.1;
    m.stiffness = 100;
    for (sinew::index i = 0; i <= n; ++i) m.path.push_back({0, 0, -L * S(i) / S(n)});
    return m;
  }
  sinew::Points<S> axis() { return sinew::points_in_blocks(q.data(), n + 1); }
};

sinew::SurfaceSpec<S> ellipse(sinew::index K, S a, S b) {
  sinew::SurfaceSpec<S> s;
  s.ring_vertices = K;
  s.radius_a = a;
  s.radius_b = b;
  return s;
}

}  // namespace

TEST_CASE("MuscleSurface: the surface is closed and every triangle faces outward", "[tissue][surface]") {
  Straight m;
  sinew::MuscleSurface<S> surf(m.muscle.layout(), {ellipse(12, 0.02, 0.015)}, m.axis(), &m.root);
  // closed and consistently oriented: each directed edge once, and its reverse once
  std::map<std::pair<sinew::index, sinew::index>, int> edges;
  for (const auto& t : surf.triangles())
    for (int e = 0; e < 3; ++e) ++edges[{t[e], t[(e + 1) % 3]}];
  for (const auto& [e, count] : edges) {
    REQUIRE(count == 1);
    REQUIRE(edges.count({e.second, e.first}) == 1);
  }
  // counts: K (n + 1) ring vertices + 2 caps; 2 K n side + 2 K cap triangles
  CHECK(surf.vertex_count() == 12 * 11 + 2);
  CHECK(surf.triangles().size() == std::size_t(2 * 12 * 10 + 2 * 12));
  // outward: the enclosed volume is positive
  CHECK(surf.volume(0) > 0);
}

TEST_CASE("MuscleSurface: the rest volume is the polygonal prism's", "[tissue][surface]") {
  Straight m;
  const sinew::index K = 16;
  const S a = 0.02, b = 0.012;
  sinew::MuscleSurface<S> surf(m.muscle.layout(), {ellipse(K, a, b)}, m.axis(), &m.root);
  // a K-gon inscribed in the ellipse has area (K/2) a b sin(2 pi / K); the caps are flat
  const S area = 0.5 * S(K) * a * b * std::sin(2 * M_PI / S(K));
  CHECK(surf.volume(0) == Approx(area * m.L).epsilon(1e-12));
}

TEST_CASE("MuscleSurface: volume within 1 % while the axis shortens by 30 % unevenly", "[tissue][surface]") {
  Straight m;
  sinew::MuscleSurface<S> surf(m.muscle.layout(), {ellipse(12, 0.02, 0.015)}, m.axis(), &m.root);
  // segment j keeps f_j of its length, f_j = 0.7 + 0.25 sin(pi (j + 0.5) / n - pi / 2)
  // rescaled so that the whole axis is 0.7 L: the belly shortens more than the ends
  std::vector<S> f(static_cast<std::size_t>(m.n));
  S mean = 0;
  for (sinew::index j = 0; j < m.n; ++j) mean += f[j] = 0.7 + 0.25 * std::sin(M_PI * (j + 0.5) / m.n - M_PI / 2);
  mean /= S(m.n);
  auto x = m.axis();
  S z = 0;
  for (sinew::index j = 0; j < m.n; ++j) {
    z -= m.L / S(m.n) * f[j] * 0.7 / mean;
    x.z[j + 1] = z;
  }
  REQUIRE(-z == Approx(0.7 * m.L));
  surf.update(x, &m.root);
  CHECK(surf.volume(0) / surf.rest_volume(0) == Approx(1).margin(0.01));
}

TEST_CASE("MuscleSurface: volume within 1 % while the axis bends by 90 degrees and shortens", "[tissue][surface]") {
  Straight m;
  sinew::MuscleSurface<S> surf(m.muscle.layout(), {ellipse(12, 0.02, 0.015)}, m.axis(), &m.root);
  for (S shorten : {1.0, 0.7}) {
    // the axis points on a quarter circle in the x-z plane, chords of the rest length
    const S total = m.L * shorten, R = total / (M_PI / 2);
    auto x = m.axis();
    for (sinew::index i = 0; i <= m.n; ++i) {
      const S phi = (M_PI / 2) * S(i) / S(m.n);
      x.x[i] = R * (1 - std::cos(phi));
      x.y[i] = 0;
      x.z[i] = -R * std::sin(phi);
    }
    surf.update(x, &m.root);
    CHECK(surf.volume(0) / surf.rest_volume(0) == Approx(1).margin(0.01));
  }
}

TEST_CASE("MuscleSurface: the ring frame follows the axis without twist", "[tissue][surface]") {
  Straight m;
  auto spec = ellipse(8, 0.02, 0.01);
  spec.reference = vec3(0, 1, 0);  // normal to the bending plane x-z
  sinew::MuscleSurface<S> surf(m.muscle.layout(), {spec}, m.axis(), &m.root);
  // bend in the x-z plane: a twist-free frame keeps its first axis along y on every ring
  auto x = m.axis();
  const S R = m.L / (M_PI / 2);
  for (sinew::index i = 0; i <= m.n; ++i) {
    const S phi = (M_PI / 2) * S(i) / S(m.n);
    x.x[i] = R * (1 - std::cos(phi));
    x.z[i] = -R * std::sin(phi);
  }
  surf.update(x, &m.root);
  const auto p = surf.vertices();
  for (sinew::index i = 0; i <= m.n; ++i) {
    const vec3 d = (p.get(i * 8) - x.get(i)).normalized();
    CHECK(d.y() == Approx(1).margin(1e-9));
  }
}

TEST_CASE("MuscleSurface: bad specs are rejected", "[tissue][surface][input]") {
  Straight m;
  CHECK_THROWS_WITH((sinew::MuscleSurface<S>(m.muscle.layout(), {}, m.axis(), &m.root)),
                    Catch::Contains("one SurfaceSpec per muscle"));
  CHECK_THROWS_WITH((sinew::MuscleSurface<S>(m.muscle.layout(), {ellipse(2, 0.02, 0.01)}, m.axis(), &m.root)),
                    Catch::Contains("at least 3 vertices"));
  CHECK_THROWS_WITH((sinew::MuscleSurface<S>(m.muscle.layout(), {ellipse(8, -0.02, 0.01)}, m.axis(), &m.root)),
                    Catch::Contains("radii must be > 0"));
  auto along = ellipse(8, 0.02, 0.01);
  along.reference = vec3(0, 0, 1);
  CHECK_THROWS_WITH((sinew::MuscleSurface<S>(m.muscle.layout(), {along}, m.axis(), &m.root)),
                    Catch::Contains("parallel to the axis"));
}
