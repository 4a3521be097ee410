// RK4: the classical fourth-order Runge-Kutta method on the first-order form (q, v).
#pragma once

#include "sinew/integrate/concept.hpp"
#include "sinew/kernels/update.hpp"

namespace sinew {

/// Classical Runge-Kutta (Kutta 1901) on \f$ \dot q = v,\ \dot v = a(q, v, t) \f$, with
/// stage weights 1, 2, 2, 1 over 6 and stage times t, t + h/2, t + h/2, t + h.
struct RK4 {
  static constexpr int scratch_arrays = 5;
  static constexpr int order = 4;

  template <class System, class Exec>
  void step(System& sys, const Exec& exec, typename System::scalar t, typename System::scalar h,
            Workspace<typename System::scalar> ws) const {
    using S = typename System::scalar;
    const StateView<S> s = sys.state();
    S* a = ws[0];
    S* qs = ws[1];
    S* vs = ws[2];
    S* dq = ws[3];
    S* dv = ws[4];
    const StateView<S> stage{qs, vs, s.n};
    const S half = S(0.5) * h;
    // stage 1 at the current state
    sys.accelerations(t, s, a);
    for_each(exec, s.n, kernels::Rk4Stage<S>{s.q, s.v, s.v, a, dq, dv, qs, vs, S(1), half, true});
    // stages 2 and 3 at the midpoint
    for (int k = 0; k < 2; ++k) {
      sys.constrain(stage);
      sys.accelerations(t + half, stage, a);
      for_each(exec, s.n, kernels::Rk4Stage<S>{s.q, s.v, vs, a, dq, dv, qs, vs, S(2), k == 0 ? half : h, false});
    }
    // stage 4 at the end, then the weighted sum
    sys.constrain(stage);
    sys.accelerations(t + h, stage, a);
    for_each(exec, s.n, kernels::Rk4Finish<S>{s.q, s.v, dq, dv, vs, a, h / S(6)});
    sys.constrain(s);
  }
};

}  // namespace sinew
