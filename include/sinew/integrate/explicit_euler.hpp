// ExplicitEuler: the paper's integrator (Eq. 4-5), first order, no stable step for an undamped
// spring.
#pragma once

#include "sinew/integrate/concept.hpp"
#include "sinew/kernels/update.hpp"

namespace sinew {

/// \f$ P(T+dT) = P(T) + V(T)\,dT,\quad V(T+dT) = V(T) + F/m\,dT \f$ (the paper, Eq. 4-5).
struct ExplicitEuler {
  static constexpr int scratch_arrays = 1;
  static constexpr int order = 1;

  template <class System, class Exec>
  void step(System& sys, const Exec& exec, typename System::scalar t, typename System::scalar h,
            Workspace<typename System::scalar> ws) const {
    using S = typename System::scalar;
    // forces at the old state, then both updates from old values
    const StateView<S> s = sys.state();
    sys.accelerations(t, s, ws[0]);
    for_each(exec, s.n, kernels::ExplicitEulerUpdate<S>{s.q, s.v, ws[0], h});
    sys.constrain(s);
  }
};

}  // namespace sinew
