// ClosestPointProjection: after a step no fat point is inside a muscle (checked against the
// analytic prism, not the rule's own winding number), inward velocities are removed, and muscle
// axes and fat points keep out of bone capsules.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>
#include <sinew/sinew.hpp>

namespace {

using S = double;
using vec3 = Eigen::Vector3d;
constexpr int K = 16;
constexpr S R = 0.02, HALF = 0.1;

/// One static muscle along x from -HALF to HALF, both ends on the world, with a round surface.
sinew::SpringMuscle<S> rod() {
  sinew::MuscleSpec<S> m;
  m.name = "rod";
  m.origin = {0, {-HALF, 0, 0}};
  m.insertion = {0, {HALF, 0, 0}};
  m.segments = 8;
  m.mass = 0.1;
  m.stiffness = 1000;
  sinew::SpringMuscle<S> muscle({m});
  sinew::SurfaceSpec<S> s;
  s.ring_vertices = K;
  s.radius_a = s.radius_b = R;
  s.reference = {0, 1, 0};
  muscle.set_surfaces({s});
  return muscle;
}

/// A soft box lattice of n^3 points at spacing h with its corner at `lo`.
sinew::SkinSpec<S> box(int n, S h, const vec3& lo) {
  return sinew::model::box_lattice<S>(n, n, n, h, 10.0, 0.01, 0.001, lo);
}

/// Inside the rod's prism: |x| < HALF and inside the K-gon inscribed in the circle of radius R
/// (its edges are at distance R cos(pi / K) from the axis).
bool inside_rod(const vec3& p, S tolerance = 0) {
  if (std::abs(p.x()) >= HALF) return false;
  const S phi = std::atan2(p.z(), p.y());
  const S sector = 2 * M_PI / K;
  const S mid = (std::floor(phi / sector) + 0.5) * sector;
  return p.y() * std::cos(mid) + p.z() * std::sin(mid) < R * std::cos(M_PI / K) - tolerance;
}

using RodScene = sinew::BasicScene<S, sinew::SemiImplicitEuler, sinew::ClosestPointProjection, sinew::Serial,
                                   sinew::SpringMuscle<S>, sinew::ShapeMatchingSkin<S>>;

sinew::SceneOptions<S> still() {
  sinew::SceneOptions<S> o;
  o.dt = 1e-4;
  o.gravity.setZero();
  return o;
}

}  // namespace

TEST_CASE("ClosestPointProjection: no fat point is inside a muscle after a step", "[collide]") {
  RodScene scene(sinew::Skeleton<S>{}, still(), rod(),
                 sinew::ShapeMatchingSkin<S>(box(7, 0.01, vec3(-0.03, -0.03, -0.03))));
  const auto x0 = scene.positions<1>();
  int inside_before = 0;
  for (sinew::index i = 0; i < x0.size; ++i) inside_before += inside_rod(x0.get(i));
  REQUIRE(inside_before > 20);  // the lattice starts through the muscle
  scene.step();
  const auto x = scene.positions<1>();
  for (sinew::index i = 0; i < x.size; ++i) CHECK_FALSE(inside_rod(x.get(i)));
}

TEST_CASE("ClosestPointProjection: a fat point moving into a muscle keeps only its tangential velocity", "[collide]") {
  // points projected onto the surface itself (no offset), so that a touching point that moves
  // inward is inside at the end of that step, and projected
  auto spec = box(2, 0.004, vec3(-0.002, 0.019, -0.002));
  RodScene scene(sinew::Skeleton<S>{}, still(), rod(), sinew::ShapeMatchingSkin<S>(spec), {},
                 sinew::ClosestPointProjection{0.0});
  // every point moves down into the rod at 1 m/s and along it at 0.5 m/s
  auto s = scene.state();
  const sinew::index off = 3 * scene.tissue<0>().point_count(), n = scene.tissue<1>().point_count();
  for (sinew::index i = 0; i < n; ++i) s.v[off + i] = 0.5, s.v[off + n + i] = -1.0;
  scene.reset_energy_reference();
  // 10 ms at 1 m/s: the lattice starts 1 to 5 mm above the rod, so its lower points reach it
  for (int k = 0; k < 100; ++k) scene.step();
  const auto x = scene.positions<1>();
  const auto v = scene.velocities<1>();
  int touching = 0;
  for (sinew::index i = 0; i < n; ++i) {
    CHECK_FALSE(inside_rod(x.get(i), 1e-12));
    const S r = std::hypot(x.y[i], x.z[i]);
    if (r > R + 1e-3) continue;
    ++touching;
    // on the surface: the radial velocity no longer points into the rod; the motion along it
    // is kept (the skin's own forces change it by a few per cent over 10 ms)
    // the normal of the prism's face under the point (the K-gon's edge normal)
    const S sector = 2 * M_PI / K, mid = (std::floor(std::atan2(x.z[i], x.y[i]) / sector) + 0.5) * sector;
    CHECK(v.get(i).dot(vec3(0, std::cos(mid), std::sin(mid))) >= -1e-9);
    CHECK(v.x[i] == Approx(0.5).epsilon(0.05));
  }
  CHECK(touching >= 4);
}

TEST_CASE("ClosestPointProjection: muscle axes and fat points keep out of bone capsules", "[collide]") {
  // a bone capsule of radius 1 cm along z through the rod's middle
  sinew::Skeleton<S> sk;
  sinew::BoneSpec<S> bone{"femur", 1.0, vec3::Zero(), Eigen::Matrix3d::Identity() * 1e-3};
  bone.capsule_a = vec3(0, 0, -0.2);
  bone.capsule_b = vec3(0, 0, 0.2);
  bone.capsule_radius = 0.01;
  sinew::JointSpec<S> fixed{"fixed", 0, vec3::Zero(), vec3(1, 0, 0)};
  fixed.locked = true;
  sk.add_bone(bone, fixed);
  RodScene scene(sk, still(), rod(), sinew::ShapeMatchingSkin<S>(box(5, 0.01, vec3(0.03, -0.02, -0.02))));
  scene.step();
  // the rod's free axis points: at least capsule radius + rod radius from the capsule's axis
  const auto x = scene.positions<0>();
  for (sinew::index i = 1; i < x.size - 1; ++i) CHECK(std::hypot(x.x[i], x.y[i]) >= 0.01 + R - 1e-12);
  // fat points: at least the capsule radius
  const auto f = scene.positions<1>();
  for (sinew::index i = 0; i < f.size; ++i) CHECK(std::hypot(f.x[i], f.y[i]) >= 0.01 - 1e-12);
}
