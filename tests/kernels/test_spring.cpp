// Spring kernels: tension against a hand computation, and the chain gather against per-spring
// forces summed by hand.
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
