// A test problem with a closed-form solution, for checking an integrator's order and energy
// behaviour (the tests and the benchmarks): the undamped and the damped harmonic oscillator.
#pragma once

#include <cmath>
#include <vector>

#include <sinew/core/error.hpp>
#include <sinew/integrate/concept.hpp>

namespace sinew::test {

/// n identical oscillators \f$ \ddot q = -\omega_0^2 q - 2\zeta\omega_0 \dot q \f$, a System in
/// the sense of the Integrator concept. Underdamped (\f$ 0 \le \zeta < 1 \f$), so that
/// \f[ q(t) = e^{-\zeta\omega_0 t}\left(q_0\cos\omega_d t + \frac{v_0 + \zeta\omega_0 q_0}{\omega_d}
///     \sin\omega_d t\right),\quad \omega_d = \omega_0\sqrt{1-\zeta^2}. \f]
template <class S>
class Oscillator {
 public:
  using scalar = S;

  /// `omega0` natural angular frequency [rad/s]; `zeta` damping ratio in [0, 1);
  /// `q0`, `v0` initial position [m] and velocity [m/s]; `n` copies.
  Oscillator(S omega0, S zeta, S q0, S v0, index n = 1)
      : omega0_(omega0),
        zeta_(zeta),
        q0_(q0),
        v0_(v0),
        q_(static_cast<std::size_t>(n), q0),
        v_(static_cast<std::size_t>(n), v0) {
    sinew::detail::require(omega0 > 0, "Oscillator: omega0 must be > 0");
    sinew::detail::require(zeta >= 0 && zeta < 1, "Oscillator: zeta must be in [0, 1)");
    sinew::detail::require(n > 0, "Oscillator: n must be > 0");
  }

  StateView<S> state() { return {q_.data(), v_.data(), static_cast<index>(q_.size())}; }
  void constrain(StateView<S>) {}
  void accelerations(S, ConstStateView<S> s, S* a) const {
    const S k = omega0_ * omega0_, c = S(2) * zeta_ * omega0_;
    for (index i = 0; i < s.n; ++i) a[i] = -k * s.q[i] - c * s.v[i];
  }

  /// Exact position at time t.
  double exact_q(double t) const {
    const double w0 = omega0_, z = zeta_, wd = w0 * std::sqrt(1 - z * z);
    return std::exp(-z * w0 * t) * (q0_ * std::cos(wd * t) + (v0_ + z * w0 * q0_) / wd * std::sin(wd * t));
  }
  /// Exact velocity at time t.
  double exact_v(double t) const {
    const double w0 = omega0_, z = zeta_, wd = w0 * std::sqrt(1 - z * z);
    const double b = (v0_ + z * w0 * q0_) / wd, e = std::exp(-z * w0 * t);
    return e * (-z * w0 * (q0_ * std::cos(wd * t) + b * std::sin(wd * t)) +
                (-q0_ * wd * std::sin(wd * t) + b * wd * std::cos(wd * t)));
  }
  /// Energy per unit mass of copy i, \f$ \tfrac12 v^2 + \tfrac12\omega_0^2 q^2 \f$.
  S energy(index i = 0) const {
    const auto k = static_cast<std::size_t>(i);
    return S(0.5) * v_[k] * v_[k] + S(0.5) * omega0_ * omega0_ * q_[k] * q_[k];
  }
  S omega0() const { return omega0_; }

 private:
  S omega0_, zeta_, q0_, v0_;
  std::vector<S> q_, v_;
};

}  // namespace sinew::test
