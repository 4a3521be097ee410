// Per-degree-of-freedom update kernels of the integrators. Each works on flat arrays q
// (positions), v (velocities) and a (accelerations) of the same length.
#pragma once

#include "sinew/core/config.hpp"

namespace sinew::kernels {

/// The paper's explicit Euler (Eq. 4-5): the position uses the old velocity.
/// \f$ q \leftarrow q + h v,\; v \leftarrow v + h a \f$.
template <class S>
struct ExplicitEulerUpdate {
  S* q;
  S* v;
  const S* a;
  S h;
  SINEW_HD void operator()(index i) const {
    const S vi = v[i];
    q[i] += h * vi;
    v[i] = vi + h * a[i];
  }
};

/// Symplectic (semi-implicit) Euler: \f$ v \leftarrow v + h a,\; q \leftarrow q + h v \f$.
/// Source: Hairer, Lubich & Wanner, Geometric Numerical Integration (2006), Sec. VI.3.
template <class S>
struct SymplecticEulerUpdate {
  S* q;
  S* v;
  const S* a;
  S h;
  SINEW_HD void operator()(index i) const {
    const S vi = v[i] + h * a[i];
    v[i] = vi;
    q[i] += h * vi;
  }
};

/// First half of velocity Verlet: \f$ v_{1/2} = v + \tfrac h2 a,\; q \leftarrow q + h v_{1/2} \f$,
/// and the predictor \f$ \tilde v = v_{1/2} + \tfrac h2 a \f$ at which the new force is taken.
template <class S>
struct VerletDrift {
  S* q;
  S* v;
  const S* a;
  S* v_pred;
  S h;
  SINEW_HD void operator()(index i) const {
    const S half = S(0.5) * h * a[i];
    const S vh = v[i] + half;
    v[i] = vh;
    q[i] += h * vh;
    v_pred[i] = vh + half;
  }
};

/// Second half of velocity Verlet: \f$ v \leftarrow v_{1/2} + \tfrac h2 a_{n+1} \f$.
template <class S>
struct VerletKick {
  S* v;
  const S* a;
  S h;
  SINEW_HD void operator()(index i) const { v[i] += S(0.5) * h * a[i]; }
};

/// One stage of classical RK4 on (q, v): accumulates the stage's slopes with weight `w` and
/// forms the next stage state \f$ q_s = q_0 + c\,v_s,\; v_s = v_0 + c\,a_s \f$.
template <class S>
struct Rk4Stage {
  const S* q0;
  const S* v0;
  const S* v_in;  ///< this stage's velocity (v0 in the first stage)
  const S* a;     ///< this stage's acceleration
  S* dq;
  S* dv;
  S* q_next;
  S* v_next;
  S w, c;
  bool first;
  SINEW_HD void operator()(index i) const {
    const S vi = v_in[i];
    const S ai = a[i];
    dq[i] = first ? w * vi : dq[i] + w * vi;
    dv[i] = first ? w * ai : dv[i] + w * ai;
    q_next[i] = q0[i] + c * vi;
    v_next[i] = v0[i] + c * ai;
  }
};

/// Last RK4 step: \f$ q \leftarrow q + \tfrac h6 (\Sigma_q + v_4),\; v \leftarrow v + \tfrac h6 (\Sigma_v + a_4) \f$.
template <class S>
struct Rk4Finish {
  S* q;
  S* v;
  const S* dq;
  const S* dv;
  const S* v4;
  const S* a4;
  S h6;
  SINEW_HD void operator()(index i) const {
    q[i] += h6 * (dq[i] + v4[i]);
    v[i] += h6 * (dv[i] + a4[i]);
  }
};

}  // namespace sinew::kernels
