// The integrators' per-value update kernels against their formulas, and RK4's stage and finish
// kernels against the closed form of one RK4 step on q'' = -q.
#include <array>
#include <cmath>

#include <catch2/catch.hpp>
#include <sinew/kernels/update.hpp>

namespace {
using S = double;
}

TEST_CASE("ExplicitEulerUpdate and SymplecticEulerUpdate: the position takes the old or the new velocity",
          "[kernels][update]") {
  // q = 1, v = 2, a = 3, h = 0.5: explicit q = 1 + 0.5 * 2, v = 2 + 0.5 * 3; symplectic v first
  S q = 1, v = 2;
  const S a = 3;
  sinew::kernels::ExplicitEulerUpdate<S>{&q, &v, &a, 0.5}(0);
  CHECK(q == 2.0);
  CHECK(v == 3.5);
  q = 1, v = 2;
  sinew::kernels::SymplecticEulerUpdate<S>{&q, &v, &a, 0.5}(0);
  CHECK(v == 3.5);
  CHECK(q == 1 + 0.5 * 3.5);
}

TEST_CASE("VerletDrift and VerletKick: the two half kicks and the drift of velocity Verlet", "[kernels][update]") {
  S q = 1, v = 2, pred = 0;
  const S a0 = 4, a1 = -2, h = 0.25;
  sinew::kernels::VerletDrift<S>{&q, &v, &a0, &pred, h}(0);
  // v_1/2 = 2 + 0.125 * 4 = 2.5; q = 1 + 0.25 * 2.5; the predictor v_1/2 + h/2 a0 = 3
  CHECK(v == 2.5);
  CHECK(q == 1.625);
  CHECK(pred == 3.0);
  sinew::kernels::VerletKick<S>{&v, &a1, h}(0);
  CHECK(v == 2.5 - 0.25);
}

TEST_CASE("Rk4Stage and Rk4Finish: one step on q'' = -q is the fourth-order Taylor step", "[kernels][update]") {
  // for q'' = -q, one classical RK4 step of h maps (q, v) to
  //   q1 = q (1 - h^2/2 + h^4/24) + v (h - h^3/6),  v1 = v (1 - h^2/2 + h^4/24) - q (h - h^3/6)
  const S h = 0.1, q0 = 0.7, v0 = -0.3;
  S q = q0, v = v0, dq = 0, dv = 0, qs = 0, vs = 0, a = 0;
  S vin = v0;
  // stages 1-3: weights 1, 2, 2 and the next stage at c = h/2, h/2, h
  const std::array<S, 3> w = {1, 2, 2}, c = {h / 2, h / 2, h};
  S q_stage = q0;
  for (int s = 0; s < 3; ++s) {
    a = -q_stage;
    sinew::kernels::Rk4Stage<S>{
        &q0, &v0, &vin, &a, &dq, &dv, &qs, &vs, w[std::size_t(s)], c[std::size_t(s)], s == 0}(0);
    q_stage = qs, vin = vs;
  }
  a = -q_stage;
  sinew::kernels::Rk4Finish<S>{&q, &v, &dq, &dv, &vin, &a, h / 6}(0);
  const S p = 1 - h * h / 2 + h * h * h * h / 24, r = h - h * h * h / 6;
  CHECK(q == Approx(q0 * p + v0 * r).epsilon(1e-14));
  CHECK(v == Approx(v0 * p - q0 * r).epsilon(1e-14));
}
