// Integrators: observed convergence order on closed-form oscillators, and the energy behaviour
// of the two Euler steps on the undamped spring.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>
#include <sinew/sinew.hpp>

#include "../support/oscillator.hpp"

namespace {

/// Integrates the oscillator to time T in N steps and returns max(|q - q*|, |v - v*|).
template <class I>
double final_error(double zeta, int N) {
  const double T = 2.0;
  sinew::test::Oscillator<double> osc(1.0, zeta, 1.0, 0.0);
  std::vector<double> scratch(static_cast<std::size_t>(I::scratch_arrays) + 1);
  std::vector<double*> ptr;
  for (auto& s : scratch) ptr.push_back(&s);
  const I integrator{};
  const double h = T / N;
  for (int n = 0; n < N; ++n)
    integrator.step(osc, sinew::Serial{}, n * h, h, sinew::Workspace<double>{ptr.data(), I::scratch_arrays, 1});
  const auto s = osc.state();
  return std::max(std::abs(s.q[0] - osc.exact_q(T)), std::abs(s.v[0] - osc.exact_v(T)));
}

/// Least-squares slope of log(error) against log(1/h) over N = 100, 200, 400, 800.
template <class I>
double observed_order(double zeta) {
  std::vector<double> x, y;
  for (int N = 100; N <= 800; N *= 2) {
    x.push_back(std::log(double(N)));
    y.push_back(-std::log(final_error<I>(zeta, N)));
  }
  const double mx = (x[0] + x[1] + x[2] + x[3]) / 4, my = (y[0] + y[1] + y[2] + y[3]) / 4;
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < x.size(); ++i) sxy += (x[i] - mx) * (y[i] - my), sxx += (x[i] - mx) * (x[i] - mx);
  return sxy / sxx;
}

template <class I>
struct Workspace1 {
  std::vector<double> data = std::vector<double>(I::scratch_arrays);
  std::vector<double*> ptr;
  Workspace1() {
    for (auto& d : data) ptr.push_back(&d);
  }
  sinew::Workspace<double> view() { return {ptr.data(), I::scratch_arrays, 1}; }
};

}  // namespace

TEMPLATE_TEST_CASE("integrator: observed order on the undamped and the damped oscillator", "[integrate]",
                   sinew::ExplicitEuler, sinew::SemiImplicitEuler, sinew::VelocityVerlet, sinew::RK4) {
  // the nominal order of each method; the issue allows +-0.15 around it
  const double p = TestType::order;
  CHECK(observed_order<TestType>(0.0) == Approx(p).margin(0.15));
  CHECK(observed_order<TestType>(0.1) == Approx(p).margin(0.15));
}

TEST_CASE("ExplicitEuler: energy of the undamped spring grows every step", "[integrate]") {
  // E_{n+1} = (1 + h^2 w^2) E_n exactly for q' = q + h v, v' = v - h w^2 q
  const double w = 1.0, h = 0.01;
  sinew::test::Oscillator<double> osc(w, 0.0, 1.0, 0.0);
  Workspace1<sinew::ExplicitEuler> ws;
  double e = osc.energy();
  const double e0 = e;
  bool grew_every_step = true;
  for (int n = 0; n < 100000; ++n) {
    sinew::ExplicitEuler{}.step(osc, sinew::Serial{}, n * h, h, ws.view());
    grew_every_step = grew_every_step && osc.energy() > e;
    e = osc.energy();
  }
  CHECK(grew_every_step);
  CHECK(e / e0 == Approx(std::pow(1 + h * h * w * w, 100000)).epsilon(1e-9));
}

TEST_CASE("SemiImplicitEuler: energy of the undamped spring stays within the derived bound", "[integrate]") {
  // The map v' = v - h w^2 q, q' = q + h v' conserves E~ = E - h w^2 q v / 2 exactly. Since
  // w |q||v| <= E, (1 - hw/2) E <= E~ <= (1 + hw/2) E, so over any number of steps
  // E_n / E_0 lies in [(1 - hw/2)/(1 + hw/2), (1 + hw/2)/(1 - hw/2)].
  const double w = 3.0, h = 0.05, c = h * w / 2;
  sinew::test::Oscillator<double> osc(w, 0.0, 1.0, 0.0);
  Workspace1<sinew::SemiImplicitEuler> ws;
  const double e0 = osc.energy();
  double lo = 1, hi = 1;
  for (int n = 0; n < 100000; ++n) {
    sinew::SemiImplicitEuler{}.step(osc, sinew::Serial{}, n * h, h, ws.view());
    lo = std::min(lo, osc.energy() / e0);
    hi = std::max(hi, osc.energy() / e0);
  }
  CHECK(hi <= (1 + c) / (1 - c));
  CHECK(lo >= (1 - c) / (1 + c));
  // the oscillation is of the predicted size, not zero: the bound is tight to first order
  CHECK(hi - lo > c);
}
