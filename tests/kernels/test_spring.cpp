// Spring kernels: tension against a hand computation, and the chain gather against per-spring
// forces summed by hand.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>
#include <sinew/kernels/spring.hpp>

TEMPLATE_TEST_CASE("spring_tension: Hooke term, damper on the length rate, contraction in the rest length", "[kernels]",
                   float, double) {
  using S = TestType;
  // a = origin, b = (3, 4, 0): l = 5; relative velocity (1, 0, 0) gives dl/dt = 3/5
  const auto s = sinew::kernels::spring_terms<S>(3, 4, 0, 1, 0, 0);
  CHECK(s.length == Approx(5));
  CHECK(s.rate == Approx(0.6));
  // k = 10, L = 4, D = 2, a F_max = 6 folded as L_eff = L - 6/10 = 3.4: T = 10 * 1.6 + 2 * 0.6
  CHECK(sinew::kernels::spring_tension<S>(s, 10, S(3.4), 2) == Approx(10 * 1.6 + 1.2));
  // zero length: no direction, no NaN
  const auto z = sinew::kernels::spring_terms<S>(0, 0, 0, 1, 1, 1);
  CHECK(z.ux == 0);
  CHECK(z.rate == 0);
}

TEMPLATE_TEST_CASE("SpringChainAccel: each point sums its two springs", "[kernels]", float, double) {
  using S = TestType;
  // three points on x at 0, 1.5, 2.5 with rest 1: spring 0 stretched 0.5, spring 1 at rest
  std::vector<S> x{0, S(1.5), S(2.5)}, zero(3, 0), k{2, 3}, rest{1, 1}, d{0, 0}, inv_m{1, S(0.5), S(0.25)};
  std::vector<S> ax(3), ay(3), az(3);
  sinew::kernels::SpringChainAccel<S> kern{
      x.data(), zero.data(),  zero.data(), zero.data(), zero.data(), zero.data(), k.data(), rest.data(),
      d.data(), inv_m.data(), ax.data(),   ay.data(),   az.data(),   0,           0,        S(-1),
      3};
  kern(0);  // interior point 1
  kern.boundary(0);
  kern.boundary(2);
  // tension of spring 0 is 2 * 0.5 = 1: point 0 pulled +x, point 1 pulled -x
  CHECK(ax[0] == Approx(1 * 1));
  CHECK(ax[1] == Approx(-1 * 0.5));
  CHECK(ax[2] == Approx(0).margin(1e-6));
  // gravity is added to every point
  CHECK(az[0] == Approx(-1));
  CHECK(az[2] == Approx(-1));
}

TEMPLATE_TEST_CASE("SpringChainAccelBlocked: the same accelerations as the per-point kernel", "[kernels]", float,
                   double) {
  using S = TestType;
  // 1000 points: several blocks of 256 and a partial last block; each spring's force is the
  // same expression in both kernels, so the results are bitwise equal
  const sinew::index n = 1000;
  std::vector<S> x(n), y(n), z(n), vx(n), vy(n), vz(n), k(n - 1), rest(n - 1), d(n - 1), inv_m(n);
  for (sinew::index i = 0; i < n; ++i) {
    x[i] = S(0.01) * S(i) + S(0.003) * std::sin(S(i));
    y[i] = S(0.002) * std::cos(S(3 * i));
    z[i] = -S(0.001) * S(i % 7);
    vx[i] = std::sin(S(5 * i)), vy[i] = std::cos(S(2 * i)), vz[i] = S(0.1);
    inv_m[i] = i % 97 == 0 ? S(0) : S(1) + S(i % 5);
    if (i + 1 < n) k[i] = i % 100 == 99 ? S(0) : S(500), rest[i] = S(0.009), d[i] = S(0.5);
  }
  std::vector<S> a1(3 * n), a2(3 * n);
  auto make = [&](std::vector<S>& a) {
    return sinew::kernels::SpringChainAccel<S>{
        x.data(),         y.data(),    z.data(), vx.data(),    vy.data(), vz.data(),
        k.data(),         rest.data(), d.data(), inv_m.data(), a.data(),  a.data() + n,
        a.data() + 2 * n, 0,           0,        S(-9.81),     n};
  };
  const auto per_point = make(a1);
  for (sinew::index i = 0; i < n - 2; ++i) per_point(i);
  const sinew::kernels::SpringChainAccelBlocked<S> blocked{make(a2)};
  CHECK(blocked.blocks() == 4);
  for (sinew::index b = 0; b < blocked.blocks(); ++b) blocked(b);
  for (sinew::index i = 1; i < n - 1; ++i) {
    REQUIRE(a1[i] == a2[i]);
    REQUIRE(a1[n + i] == a2[n + i]);
    REQUIRE(a1[2 * n + i] == a2[2 * n + i]);
  }
}
