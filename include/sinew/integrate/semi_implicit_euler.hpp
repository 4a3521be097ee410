// SemiImplicitEuler: the symplectic Euler step, first order with bounded energy error.
#pragma once

#include "sinew/integrate/concept.hpp"
#include "sinew/kernels/update.hpp"

namespace sinew {

/// \f$ v_{n+1} = v_n + h\,a(q_n, v_n),\quad q_{n+1} = q_n + h\,v_{n+1} \f$.
/// Stable on an undamped spring for \f$ h < 2/\omega \f$ (docs/model.md).
struct SemiImplicitEuler {
  static constexpr int scratch_arrays = 1;
  static constexpr int order = 1;

  template <class System, class Exec>
  void step(System& sys, const Exec& exec, typename System::scalar t, typename System::scalar h,
            Workspace<typename System::scalar> ws) const {
    using S = typename System::scalar;
    // kick with the old forces, then drift with the new velocity
    const StateView<S> s = sys.state();
    sys.accelerations(t, s, ws[0]);
    for_each(exec, s.n, kernels::SymplecticEulerUpdate<S>{s.q, s.v, ws[0], h});
    sys.constrain(s);
  }
};

}  // namespace sinew
