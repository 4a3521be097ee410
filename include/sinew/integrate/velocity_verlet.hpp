// VelocityVerlet: second order, two force evaluations per step.
#pragma once

#include "sinew/integrate/concept.hpp"
#include "sinew/kernels/update.hpp"

namespace sinew {

/// Velocity Verlet (Swope et al. 1982) with a predicted velocity for velocity-dependent forces:
/// \f[ v_{1/2} = v_n + \tfrac h2 a_n,\quad q_{n+1} = q_n + h v_{1/2},\quad
///     a_{n+1} = a(q_{n+1}, v_{1/2} + \tfrac h2 a_n),\quad v_{n+1} = v_{1/2} + \tfrac h2 a_{n+1} \f]
/// The predictor's error is \f$O(h^2)\f$ and enters the velocity times h, so the method stays
/// second order with damping (docs/model.md).
struct VelocityVerlet {
  static constexpr int scratch_arrays = 2;
  static constexpr int order = 2;

  template <class System, class Exec>
  void step(System& sys, const Exec& exec, typename System::scalar t, typename System::scalar h,
            Workspace<typename System::scalar> ws) const {
    using S = typename System::scalar;
    const StateView<S> s = sys.state();
    S* a = ws[0];
    S* v_pred = ws[1];
    // half kick and full drift with the old force
    sys.accelerations(t, s, a);
    for_each(exec, s.n, kernels::VerletDrift<S>{s.q, s.v, a, v_pred, h});
    // new force at the new positions and the predicted velocity
    const StateView<S> pred{s.q, v_pred, s.n};
    sys.constrain(pred);
    sys.accelerations(t + h, pred, a);
    // second half kick
    for_each(exec, s.n, kernels::VerletKick<S>{s.v, a, h});
    sys.constrain(s);
  }
};

}  // namespace sinew
