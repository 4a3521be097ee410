// FullCollision: a point that would tunnel through a muscle or a bone in one step stops on its near
// side, contacts of a resting point persist across steps, and overlapping muscles are pushed apart.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>
#include <sinew/sinew.hpp>

#include "../support/rod.hpp"

namespace {

using S = double;
using vec3 = Eigen::Vector3d;
using namespace sinew::test;

}  // namespace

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
