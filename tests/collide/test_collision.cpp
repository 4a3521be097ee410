// The collision rules: after a step no fat point is inside a muscle (checked against the
// analytic prism, not the rules' own winding numbers), inward velocities are removed, muscle axes
// and fat points keep out of bone capsules; the full rule also stops a point that would tunnel
// through a muscle in one step, keeps muscles apart, and keeps its contacts across steps.
#include <cmath>
#include <random>
#include <vector>

#include <catch2/catch.hpp>
#include <sinew/sinew.hpp>

#include "../support/rod.hpp"

namespace {

using S = double;
using vec3 = Eigen::Vector3d;
using namespace sinew::test;

template <class Rule>
using RodScene = sinew::BasicScene<S, sinew::SemiImplicitEuler, Rule, sinew::Serial, sinew::SpringMuscle<S>,
                                   sinew::ShapeMatchingSkin<S>>;

/// Gives every point of tissue 1 (the fat) the velocity u and restarts the energy bound.
template <class Scene>
void push_fat(Scene& scene, const vec3& u) {
  auto s = scene.state();
  const sinew::index off = 3 * scene.template tissue<0>().point_count(), n = scene.template tissue<1>().point_count();
  for (sinew::index i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) s.v[off + d * n + i] = u(d);
  scene.reset_energy_reference();
}

}  // namespace

TEMPLATE_TEST_CASE("Collision rules: no fat point is inside a muscle after a step", "[collide]",
                   sinew::ClosestPointProjection, sinew::FullCollision) {
  RodScene<TestType> scene(sinew::Skeleton<S>{}, still(), with_surfaces(rod()),
                           sinew::ShapeMatchingSkin<S>(box(7, 0.01, vec3(-0.03, -0.03, -0.03))));
  const auto x0 = scene.template positions<1>();
  int inside_before = 0;
  for (sinew::index i = 0; i < x0.size; ++i) inside_before += inside_rod(x0.get(i));
  REQUIRE(inside_before > 20);  // the lattice starts through the muscle
  scene.step();
  const auto x = scene.template positions<1>();
  for (sinew::index i = 0; i < x.size; ++i) CHECK_FALSE(inside_rod(x.get(i)));
}

TEMPLATE_TEST_CASE("Collision rules: a fat point moving into a muscle keeps only its tangential velocity", "[collide]",
                   sinew::ClosestPointProjection, sinew::FullCollision) {
  // points put on the surface itself (no offset), so that a touching point that moves inward
  // is inside at the end of that step, and projected
  TestType rule;
  rule.offset = 0;
  RodScene<TestType> scene(sinew::Skeleton<S>{}, still(), with_surfaces(rod()),
                           sinew::ShapeMatchingSkin<S>(box(2, 0.004, vec3(-0.002, 0.019, -0.002))), {}, rule);
  // every point moves down into the rod at 1 m/s and along it at 0.5 m/s
  push_fat(scene, vec3(0.5, -1.0, 0));
  // 10 ms at 1 m/s: the lattice starts 1 to 5 mm above the rod, so its lower points reach it
  for (int k = 0; k < 100; ++k) scene.step();
  const auto x = scene.template positions<1>();
  const auto v = scene.template velocities<1>();
  int touching = 0;
  for (sinew::index i = 0; i < x.size; ++i) {
    CHECK_FALSE(inside_rod(x.get(i), 1e-12));
    if (std::hypot(x.y[i], x.z[i]) > rod_radius + 1e-3) continue;
    ++touching;
    // on the surface: the velocity no longer points into the rod (the normal of the prism's
    // face under the point); the motion along it is kept (the skin's own forces change it by a
    // few per cent over 10 ms)
    CHECK(v.get(i).dot(rod_normal(x.get(i))) >= -1e-9);
    CHECK(v.x[i] == Approx(0.5).epsilon(0.05));
  }
  CHECK(touching >= 4);
}

TEMPLATE_TEST_CASE("Collision rules: muscles and fat points keep out of bone capsules", "[collide]",
                   sinew::ClosestPointProjection, sinew::FullCollision) {
  // a bone capsule of radius 1 cm along z through the rod's middle
  const S r = 0.01;
  RodScene<TestType> scene(capsule_bone(r), still(), with_surfaces(rod()),
                           sinew::ShapeMatchingSkin<S>(box(5, 0.01, vec3(0.03, -0.02, -0.02))));
  scene.step();
  const auto& muscle = scene.template tissue<0>();
  const auto x = scene.template positions<0>();
  if constexpr (std::is_same_v<TestType, sinew::ClosestPointProjection>) {
    // the rod's free axis points: at least capsule radius + rod radius from the capsule's axis
    for (sinew::index i = 1; i < x.size - 1; ++i) CHECK(std::hypot(x.x[i], x.y[i]) >= r + rod_radius - 1e-12);
  } else {
    // the full rule moves the rings whose vertices are inside the capsule: every vertex of a
    // free ring (not the two attached end rings) ends outside it
    const auto* surf = muscle.surface();
    const sinew::index K = surf->ring_vertices(0);
    for (sinew::index k = K; k < K * muscle.muscle(0).segments; ++k) {
      const vec3 p = surf->vertices().get(k);
      CHECK(std::hypot(p.x(), p.y()) >= r - 1e-12);
    }
  }
  // fat points: at least the capsule radius
  const auto f = scene.template positions<1>();
  for (sinew::index i = 0; i < f.size; ++i) CHECK(std::hypot(f.x[i], f.y[i]) >= r - 1e-12);
}

TEST_CASE("ClosestPointProjection on a device: a DeviceScene on host memory moves every point as Scene does",
          "[collide][device]") {
  // the two scenes above where the rule acts: the lattice through the rod, and the rod's axis and
  // the lattice through a bone capsule; every value after 20 steps equal, and the muscle surfaces'
  // vertices (the rule's re-update of a muscle whose axis it moved) too
  auto compare = [](const sinew::Skeleton<S>& bone, const vec3& corner, sinew::index n, S h) {
    RodScene<sinew::ClosestPointProjection> cpu(bone, still(), with_surfaces(rod()),
                                                sinew::ShapeMatchingSkin<S>(box(n, h, corner)));
    sinew::DeviceScene<sinew::HostDevice<>, sinew::SemiImplicitEuler, sinew::ClosestPointProjection,
                       sinew::SpringMuscle<S>, sinew::ShapeMatchingSkin<S>>
        dev(bone, still(), with_surfaces(rod()), sinew::ShapeMatchingSkin<S>(box(n, h, corner)));
    const auto start = cpu.template positions<1>();
    std::vector<S> x0v(start.x, start.x + start.size);
    x0v.insert(x0v.end(), start.y, start.y + start.size), x0v.insert(x0v.end(), start.z, start.z + start.size);
    const auto x0 = sinew::points_in_blocks<const S>(x0v.data(), start.size);
    for (int k = 0; k < 20; ++k) cpu.step(), dev.step();
    const auto& host = dev.download();
    const sinew::ConstStateView<S> a = cpu.state(), b = host.state();
    REQUIRE(a.n == b.n);
    std::size_t differ = 0;
    for (sinew::index i = 0; i < a.n; ++i) differ += (a.q[i] != b.q[i]) + (a.v[i] != b.v[i]);
    CHECK(differ == 0);
    const auto *sa = cpu.template tissue<0>().surface(), *sb = host.template tissue<0>().surface();
    std::size_t vertices_differ = 0;
    for (sinew::index k = 0; k < sa->vertex_count(); ++k)
      vertices_differ += sa->vertices().get(k) != sb->vertices().get(k);
    CHECK(vertices_differ == 0);
    // the rule moved the lattice (not a test of nothing)
    S moved = 0;
    for (sinew::index i = 0; i < start.size; ++i)
      moved = std::max(moved, (host.template positions<1>().get(i) - x0.get(i)).norm());
    CHECK(moved > 1e-3);
  };
  SECTION("fat through a muscle") { compare(sinew::Skeleton<S>{}, vec3(-0.03, -0.03, -0.03), 7, 0.01); }
  SECTION("a muscle and fat through a bone") { compare(capsule_bone(0.01), vec3(0.03, -0.02, -0.02), 5, 0.01); }
}

TEST_CASE("FullCollision: a point fast enough to cross a muscle in one step stops on its near side", "[collide]") {
  // a small lattice 3 to 5 mm above the rod moves down at 60 m/s with dt = 1 ms: 6 cm in one
  // step, more than the rod's 4 cm diameter plus the gap, so its end position is below the rod
  const vec3 corner(-0.002, rod_radius + 0.003, -0.002), u(0, -60, 0);
  auto run = [&](auto rule) {
    RodScene<decltype(rule)> scene(sinew::Skeleton<S>{}, still(1e-3), with_surfaces(rod()),
                                   sinew::ShapeMatchingSkin<S>(box(2, 0.002, corner)), {}, rule);
    push_fat(scene, u);
    scene.step();
    return scene;
  };
  SECTION("the projection alone lets it through") {
    const auto scene = run(sinew::ClosestPointProjection{});
    const auto x = scene.positions<1>();
    for (sinew::index i = 0; i < x.size; ++i) CHECK(x.y[i] < -rod_radius);
  }
  SECTION("the swept test stops it on the surface and removes its inward velocity") {
    const auto scene = run(sinew::FullCollision{});
    const auto x = scene.positions<1>();
    const auto v = scene.velocities<1>();
    for (sinew::index i = 0; i < x.size; ++i) {
      const vec3 p = x.get(i);
      CHECK(p.y() > 0);
      CHECK_FALSE(inside_rod(p));
      // on the crossed face's plane, slid along it: 1 cm (60 m/s x 1 ms x sin(11.25 deg), the
      // face's tilt) from where it crossed, and close to the rod
      CHECK(std::hypot(p.y(), p.z()) < rod_radius + 0.003);
      CHECK(v.get(i).dot(rod_normal(p)) >= -1e-9);
      // what is left of its velocity is the tangential part: |v| = 60 sin(11.25 deg)
      CHECK(v.get(i).norm() == Approx(60 * std::sin(M_PI / rod_sides)).epsilon(1e-9));
    }
    CHECK(scene.collision_state().contacts.size() == static_cast<std::size_t>(x.size));
  }
}

TEST_CASE("FullCollision: a point fast enough to cross a bone in one step stops on its near side", "[collide]") {
  // the capsule (radius 1 cm along z) and a lattice 3 to 5 mm beside it moving at -y, 4 cm/step
  sinew::BasicScene<S, sinew::SemiImplicitEuler, sinew::FullCollision, sinew::Serial, sinew::ShapeMatchingSkin<S>>
      scene(capsule_bone(0.01), still(1e-3), sinew::ShapeMatchingSkin<S>(box(2, 0.002, vec3(-0.001, 0.013, -0.001))));
  auto s = scene.state();
  const sinew::index n = scene.tissue<0>().point_count();
  for (sinew::index i = 0; i < n; ++i) s.v[n + i] = -40;
  scene.reset_energy_reference();
  scene.step();
  const auto x = scene.positions<0>();
  for (sinew::index i = 0; i < n; ++i) {
    CHECK(x.y[i] > 0);
    CHECK(std::hypot(x.x[i], x.y[i]) == Approx(0.01).margin(2e-6));
  }
}

TEST_CASE("FullCollision: contacts of a resting point persist across steps", "[collide]") {
  RodScene<sinew::FullCollision> scene(sinew::Skeleton<S>{}, still(), with_surfaces(rod()),
                                       sinew::ShapeMatchingSkin<S>(box(2, 0.004, vec3(-0.002, 0.0205, -0.002))));
  // pressed onto the rod at 0.2 m/s: the lower points reach it within 2.5 ms and stay on it
  push_fat(scene, vec3(0, -0.2, 0));
  for (int k = 0; k < 60; ++k) scene.step();
  const auto& contacts = scene.collision_state().contacts;
  REQUIRE(contacts.size() >= 4);
  for (const auto& c : contacts) CHECK(c.persistent);
  const auto x = scene.positions<1>();
  for (sinew::index i = 0; i < x.size; ++i) CHECK_FALSE(inside_rod(x.get(i)));
}

TEST_CASE("FullCollision: two overlapping muscles are pushed apart", "[collide]") {
  // two rods of radius 2 cm, 3 cm apart: they overlap by 1 cm along their whole length; the
  // rods' ends are attached, so the check covers the rings away from the ends
  const sinew::index n = 16;
  auto muscles = sinew::SpringMuscle<S>({rod(0, n).muscle(0), rod(0.03, n).muscle(0)});
  sinew::BasicScene<S, sinew::SemiImplicitEuler, sinew::FullCollision, sinew::Serial, sinew::SpringMuscle<S>> scene(
      sinew::Skeleton<S>{}, still(), with_surfaces(muscles));
  // the depth of a vertex of one rod in the other: the other's ring radius (at its nearest
  // axis point) less the vertex's distance from the other's axis polyline; the worst over the
  // rings away from the ends
  auto worst_depth = [&] {
    const auto& t = scene.tissue<0>();
    const auto* surf = t.surface();
    const auto axis = scene.positions<0>();
    const sinew::index K = surf->ring_vertices(0);
    auto depth_in = [&](const vec3& p, sinew::index m) {
      S d = 1e30, ring = 0;
      for (sinew::index j = 0; j < n; ++j) {
        const vec3 a = axis.get(t.first_point(m) + j), b = axis.get(t.first_point(m) + j + 1);
        const vec3 c = sinew::geometry::closest_on_segment<S>(p, a, b);
        if ((p - c).norm() < d) {
          d = (p - c).norm();
          const sinew::index r = (c - a).norm() < (c - b).norm() ? j : j + 1;
          ring = (surf->vertices().get(surf->first_vertex(m) + r * K) - axis.get(t.first_point(m) + r)).norm();
        }
      }
      return ring - d;
    };
    S worst = 0;
    for (sinew::index m = 0; m < 2; ++m)
      for (sinew::index r = 4; r <= n - 4; ++r)
        for (sinew::index k = 0; k < K; ++k)
          worst = std::max(worst, depth_in(surf->vertices().get(surf->first_vertex(m) + r * K + k), 1 - m));
    return worst;
  };
  REQUIRE(worst_depth() > 0.009);
  scene.step();
  CHECK(scene.collision_state().muscle_contacts > 0);
  for (int k = 0; k < 200; ++k) scene.step();
  // from 1 cm of overlap to less than 1 mm (the springs pull the axes back each step; the rule
  // pushes them out again)
  CHECK(worst_depth() < 1e-3);
}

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

TEST_CASE("SpatialHash: a query finds every box that overlaps it", "[collide]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<S> u(-1, 1), w(0, 0.1);
  std::vector<vec3> lo, hi;
  for (int b = 0; b < 2000; ++b) {
    const vec3 c(u(rng), u(rng), u(rng)), e(w(rng), w(rng), w(rng));
    lo.push_back(c - e), hi.push_back(c + e);
  }
  sinew::SpatialHash<S> hash;
  hash.build(0.1, lo, hi);
  for (int q = 0; q < 200; ++q) {
    const vec3 c(u(rng), u(rng), u(rng)), e(w(rng), w(rng), w(rng));
    std::vector<int> found(lo.size(), 0);
    hash.query(c - e, c + e, [&](sinew::index b) { ++found[static_cast<std::size_t>(b)]; });
    for (std::size_t b = 0; b < lo.size(); ++b) {
      const bool overlaps = ((c - e).array() <= hi[b].array()).all() && (lo[b].array() <= (c + e).array()).all();
      if (overlaps) CHECK(found[b] == 1);
      CHECK(found[b] <= 1);
    }
  }
  CHECK_THROWS_AS(hash.build(0.0, lo, hi), sinew::InvalidInput);
}

TEST_CASE("Slab winding numbers sum to the whole surface's", "[collide]") {
  // a bent muscle: its path arcs in the x-y plane
  sinew::MuscleSpec<S> m = rod().muscle(0);
  for (int i = 0; i <= m.segments; ++i) {
    const S t = S(i) / m.segments;
    m.path.push_back({-rod_half + 2 * rod_half * t, 0.05 * std::sin(M_PI * t), 0});
  }
  RodScene<sinew::NoCollision> scene(sinew::Skeleton<S>{}, still(), with_surfaces(sinew::SpringMuscle<S>({m})),
                                     sinew::ShapeMatchingSkin<S>(box(2, 0.01, vec3(0.5, 0.5, 0.5))));
  std::vector<sinew::detail::MeshView<S>> meshes;
  const auto& muscle = scene.tissue<0>();
  sinew::detail::append_meshes(muscle, scene.positions<0>(), scene.velocities<0>(), meshes);
  REQUIRE(meshes.size() == 1);
  const auto& mesh = meshes[0];
  std::mt19937 rng(11);
  std::uniform_real_distribution<S> u(0, 1);
  int inside = 0;
  for (int k = 0; k < 2000; ++k) {
    const vec3 p = mesh.lo.array() + (mesh.hi - mesh.lo).array() * vec3(u(rng), u(rng), u(rng)).array();
    S sum = 0;
    for (std::size_t r = 0; r < mesh.slabs.size(); ++r)
      sum += sinew::detail::slab_winding_number(mesh, sinew::index(r), p);
    const S whole = sinew::winding_number(p, mesh.vertices, mesh.triangles, mesh.first_triangle, mesh.last_triangle);
    CHECK(sum == Approx(whole).margin(1e-9));
    CHECK(sinew::detail::inside(mesh, p) == (whole >= 0.5));
    inside += whole >= 0.5;
  }
  CHECK(inside > 200);  // the sample covers the inside too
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
