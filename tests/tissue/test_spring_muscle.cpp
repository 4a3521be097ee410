// SpringMuscle: static equilibria and the series stiffness against their closed forms, and its
// input checks.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>
#include <sinew/sinew.hpp>

#include "../support/chain.hpp"

namespace {

template <class S>
using ChainScene =
    sinew::BasicScene<S, sinew::SemiImplicitEuler, sinew::NoCollision, sinew::Serial, sinew::SpringMuscle<S>>;

template <class S>
sinew::SceneOptions<S> options(S dt, S g) {
  sinew::SceneOptions<S> o;
  o.dt = dt;
  o.gravity = {0, 0, -g};
  return o;
}

}  // namespace

TEMPLATE_TEST_CASE("SpringMuscle: a hanging chain comes to its analytic equilibrium", "[tissue]", float, double) {
  using S = TestType;
  // n springs of k = n k_m; point masses m; the top is fixed. Spring j carries the weight of
  // the n - j points below it, so it is stretched by (n - j) m g / k.
  const sinew::index n = 5;
  const S k_m = 100, m = S(0.1), g = S(9.81), L = S(0.5);
  auto spec = sinew::test::hanging_chain<S>(n, k_m, m, m, L, L, S(10));
  ChainScene<S> scene(sinew::Skeleton<S>{}, options<S>(S(1e-4), g), sinew::SpringMuscle<S>({spec}));
  scene.advance(S(5));
  const auto x = scene.template positions<0>();
  const S k = S(n) * k_m;
  S z = 0;
  for (sinew::index i = 1; i <= n; ++i) {
    z -= L / S(n) + S(n - (i - 1)) * m * g / k;
    // float: positions of O(1) m carry about 1e-7 m of rounding per step accumulated over the
    // chain; 1e-4 m is far below the 1 cm stretch being checked
    CHECK(x.z[i] == Approx(z).margin(std::is_same_v<S, float> ? 1e-4 : 1e-7));
    CHECK(x.x[i] == Approx(0).margin(1e-6));
  }
}

TEST_CASE("SpringMuscle: n equal springs in series have the stiffness k/n", "[tissue]") {
  using S = double;
  // a heavy end mass M on n springs with light interior masses m: the lowest mode has
  // w^2 = (k/n) / M_eff, with the Rayleigh mass M_eff = M + sum_i m (i/n)^2 of the interior points
  const sinew::index n = 6;
  const S k = 120, m = 1e-3, M = 1, L = 0.6, stretch = 0.01;
  auto spec = sinew::test::hanging_chain<S>(n, k / S(n), m, M, L + stretch, L, 0.0);
  ChainScene<S> scene(sinew::Skeleton<S>{}, options<S>(2e-5, 0.0), sinew::SpringMuscle<S>({spec}));
  S m_eff = M;
  for (sinew::index i = 1; i < n; ++i) m_eff += m * S(i * i) / S(n * n);
  // measure the period from upward zero crossings of the end point's displacement
  std::vector<S> crossings;
  S prev = scene.positions<0>().z[n] + L;
  while (crossings.size() < 6 && scene.time() < 20) {
    scene.step();
    const S d = scene.positions<0>().z[n] + L;
    if (prev < 0 && d >= 0) crossings.push_back(scene.time() - scene.options().dt * d / (d - prev));
    prev = d;
  }
  REQUIRE(crossings.size() == 6);
  const S period = (crossings.back() - crossings.front()) / 5;
  const S k_eff = m_eff * std::pow(2 * M_PI / period, 2);
  // 0.2%: the Rayleigh estimate is exact to O((m/M)^2), and the time step adds O((w dt)^2)
  CHECK(k_eff == Approx(k / S(n)).epsilon(2e-3));
}

TEMPLATE_TEST_CASE("SpringMuscle: contraction under a load shortens it to the force balance", "[tissue]", float,
                   double) {
  using S = TestType;
  // spring j carries W_j, the weight below it: k (l_j - L) + a F_max = W_j, so
  // l_j = L + (W_j - a F_max) / k
  const sinew::index n = 4;
  const S k_m = 500, m = S(0.01), M = 2, g = S(9.81), L = S(0.4), F = 100, a = S(0.3);
  auto spec = sinew::test::hanging_chain<S>(n, k_m, m, M, L, L, S(40));
  spec.max_force = F;
  sinew::SpringMuscle<S> muscle({spec});
  muscle.set_activation(0, a);
  ChainScene<S> scene(sinew::Skeleton<S>{}, options<S>(S(5e-5), g), muscle);
  scene.advance(S(6));
  const S k = S(n) * k_m;
  S expected = 0;
  for (sinew::index j = 0; j < n; ++j) {
    const S below = M + S(n - 1 - j) * m;
    expected += L / S(n) + (below * g - a * F) / k;
  }
  REQUIRE(expected < L);  // the contraction wins over the load: it really shortens
  CHECK(scene.template tissue<0>().length(scene.template positions<0>(), 0) == Approx(expected).epsilon(1e-4));
}

TEST_CASE("SpringMuscle: bad input is rejected with a message that names it", "[tissue][input]") {
  using S = double;
  auto spec = sinew::test::hanging_chain<S>(3, 100, 0.1, 0.1, 0.3, 0.3, 0.0);
  SECTION("negative mass") {
    spec.point_mass[1] = -0.1;
    CHECK_THROWS_WITH(sinew::SpringMuscle<S>({spec}),
                      Catch::Contains("'chain'") && Catch::Contains("mass must be > 0"));
  }
  SECTION("negative rest length") {
    spec.rest_length = -1;
    CHECK_THROWS_WITH(sinew::SpringMuscle<S>({spec}), Catch::Contains("rest_length must be > 0"));
  }
  SECTION("zero rest length: attachments that coincide") {
    sinew::MuscleSpec<S> s2;
    s2.name = "flat";
    s2.origin = {0, {0, 0, 0}};
    s2.insertion = {0, {0, 0, 0}};
    s2.mass = 0.1;
    s2.stiffness = 10;
    CHECK_THROWS_WITH((ChainScene<S>(sinew::Skeleton<S>{}, {}, sinew::SpringMuscle<S>({s2}))),
                      Catch::Contains("'flat'") && Catch::Contains("rest length must be > 0"));
  }
  SECTION("a non-finite attachment point names itself, not the rest length") {
    sinew::MuscleSpec<S> s2;
    s2.name = "nan";
    s2.origin = {0, {0, 0, 0}};
    s2.insertion = {0, {std::nan(""), 0, 0}};
    s2.mass = 0.1;
    s2.stiffness = 10;
    CHECK_THROWS_WITH(sinew::SpringMuscle<S>({s2}),
                      Catch::Contains("'nan'") && Catch::Contains("insertion's attachment point is not finite"));
    s2.insertion = {0, {0, 0, 0.1}};
    s2.origin.local.y() = INFINITY;
    CHECK_THROWS_WITH(sinew::SpringMuscle<S>({s2}), Catch::Contains("origin's attachment point is not finite"));
    spec.path[2].z() = std::nan("");
    CHECK_THROWS_WITH(sinew::SpringMuscle<S>({spec}), Catch::Contains("path point 2 is not finite"));
  }
  SECTION("activation outside [0, 1]") {
    sinew::SpringMuscle<S> muscle({spec});
    CHECK_THROWS_WITH(muscle.set_activation(0, 1.5), Catch::Contains("activation must be in [0, 1]"));
    CHECK_THROWS_WITH(muscle.set_activation(0, -0.1), Catch::Contains("activation must be in [0, 1]"));
    CHECK_THROWS_WITH(muscle.set_activation(0, std::nan("")), Catch::Contains("activation must be in [0, 1]"));
  }
  SECTION("constrain before bind: its attached ends are not known yet") {
    const sinew::SpringMuscle<S> muscle({spec});
    std::vector<S> q(3 * 4), v(3 * 4);
    const sinew::Pose<S> world{};
    CHECK_THROWS_WITH(
        muscle.constrain(&world, sinew::points_in_blocks(q.data(), 4), sinew::points_in_blocks(v.data(), 4)),
        Catch::Contains("bind() to a skeleton before constrain()"));
  }
  SECTION("attachment on a bone that does not exist") {
    spec.insertion.bone = 4;
    CHECK_THROWS_WITH((ChainScene<S>(sinew::Skeleton<S>{}, {}, sinew::SpringMuscle<S>({spec}))),
                      Catch::Contains("attached to bone 4") && Catch::Contains("bones 0..0"));
  }
}

TEST_CASE("SpringMuscle: an end attached near its bone's capsule bounds the axis' clearance", "[tissue]") {
  using S = double;
  // a root bone with a capsule of radius 1 cm along z; a muscle of section radius 2 cm whose
  // origin lies 5 mm outside it, another whose ends are far from it
  sinew::BoneSpec<S> root{"femur"};
  root.capsule_a = {0, 0, 0};
  root.capsule_b = {0, 0, -0.4};
  root.capsule_radius = 0.01;
  sinew::Skeleton<S> sk(root);
  auto muscle = [](const char* name, S x) {
    sinew::MuscleSpec<S> m;
    m.name = name;
    m.origin = {0, {x, 0, -0.1}};
    m.segments = 2;
    m.mass = 0.1;
    m.stiffness = 1e3;
    m.path = {{x, 0, -0.1}, {x, 0, -0.2}, {x, 0, -0.3}};
    return m;
  };
  sinew::SpringMuscle<S> m({muscle("on the bone", 0.015), muscle("apart", 0.08)});
  sinew::SurfaceSpec<S> round;
  round.radius_a = round.radius_b = 0.02;
  m.set_surfaces({round, round});
  CHECK(m.rest_radius(0) == Approx(0.02));  // before bind: the section's radius
  m.bind(sk);
  CHECK(m.rest_radius(0) == Approx(0.005));  // the origin's gap to the capsule
  CHECK(m.rest_radius(1) == Approx(0.02));   // 7 cm away: the section's radius
}
