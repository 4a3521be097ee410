// Contraction models of the spring muscle: the tension its contractile element adds along the
// chain, from the activation and the muscle's length and speed (docs/model.md, "Contraction").
//  - LinearContraction: the paper's a F_max, whatever the length and speed;
//  - HillContraction<Curves>: a Hill-type muscle, a F_max f_L f_V + F_max f_PE along a rigid
//    tendon with constant-thickness pennation, on the curves of De Groote et al. (2016) by default
//    or MuJoCo's (MuJoCoCurves).
// And the first-order activation dynamics that turns an excitation into an activation.
#pragma once

#include <algorithm>
#include <cmath>

#include "sinew/core/config.hpp"

namespace sinew {

/// A muscle's fibres (Hill-type models; docs/model.md, "Contraction"). Zeros take the defaults
/// noted; LinearContraction reads none of them.
template <class S>
struct MuscleFibre {
  S optimal_length = 0;  ///< optimal fibre length L_o [m]; 0: the chain's rest length less tendon_slack
  S tendon_slack = 0;    ///< tendon slack length L_ts [m] (the tendon is rigid)
  S pennation = 0;       ///< pennation angle at the optimal fibre length [rad], in [0, pi/2)
  S max_velocity = 10;   ///< maximum contraction velocity [optimal lengths / s], > 0
  /// The lengths are a reference muscle's (a literature table's), not the chain's: both are
  /// scaled by L_rest / (L_ts + L_o cos(alpha_o)), so that the chain's rest length holds the
  /// fibres at their optimal length with the reference's ratio of tendon to fibre.
  bool scale_to_rest = false;
};

/// First-order activation dynamics, da/dt = (u - a) / tau, with tau = t_act (0.5 + 1.5 a) while
/// the excitation u exceeds a and t_deact / (0.5 + 1.5 a) otherwise (Millard et al. 2013, the
/// form MuJoCo's muscles use; docs/model.md, "Activation dynamics").
template <class S>
struct ActivationDynamics {
  S activation_time = S(0.01);    ///< t_act [s], > 0
  S deactivation_time = S(0.04);  ///< t_deact [s], > 0

  /// da/dt at activation a and excitation u.
  S rate(S a, S u) const { return (u - a) / time_constant(a, u); }
  S time_constant(S a, S u) const {
    const S f = S(0.5) + S(1.5) * std::clamp(a, S(0), S(1));
    return u > a ? activation_time * f : deactivation_time / f;
  }
  /// The activation after a step dt from a at a constant u: the exponential step with tau taken
  /// at the step's midpoint (second order in dt, never overshooting u, stable for any dt).
  S step(S a, S u, S dt) const {
    const S half = u + (a - u) * std::exp(-S(0.5) * dt / time_constant(a, u));
    return u + (a - u) * std::exp(-dt / time_constant(half, u));
  }
};

/// The paper's contraction: the tension a F_max along the chain, whatever its length and speed.
struct LinearContraction {
  static constexpr bool state_dependent = false;  ///< the tension reads only the activation
  static constexpr const char* name = "linear";
  template <class S>
  static S tension(const MuscleFibre<S>&, S max_force, S a, S /*length*/, S /*rate*/) {
    return a * max_force;
  }
};

/// The curves of De Groote et al. (2016), "Evaluation of direct collocation optimal control
/// problem formulations for solving the muscle redundancy problem", Ann. Biomed. Eng. 44,
/// Supplementary Material: active force-length f_L (three Gaussian-like terms), force-velocity
/// f_V (an inverse hyperbolic sine; v normalised by the maximum velocity, positive lengthening)
/// and passive force-length f_PE (an exponential). Two are clamped at 0 where the published forms
/// turn negative, so that the fibres never push: f_V below v = -1.038 (faster shortening than the
/// maximum) and f_PE below the optimal length (where it dips to -0.019). Each is continuous.
struct DeGroote2016Curves {
  static constexpr const char* name = "De Groote 2016";
  template <class S>
  static S active_length(S l) {
    // (b1, b2, b3, b4) of the three terms
    constexpr double b[3][4] = {
        {0.815, 1.055, 0.162, 0.063}, {0.433, 0.717, -0.030, 0.200}, {0.100, 1.000, 0.354, 0.0}};
    S f = 0;
    for (const auto& t : b) {
      const S w = S(t[2]) + S(t[3]) * l, d = (l - S(t[1])) / w;
      f += S(t[0]) * std::exp(S(-0.5) * d * d);
    }
    return f;
  }
  template <class S>
  static S velocity(S v) {
    const S d1 = S(-0.318), d2 = S(-8.149), d3 = S(-0.374), d4 = S(0.886);
    const S y = d2 * v + d3;
    return std::max(d1 * std::log(y + std::sqrt(y * y + 1)) + d4, S(0));
  }
  template <class S>
  static S passive(S l) {
    const S kpe = 4, e0 = S(0.6);
    return std::max((std::exp(kpe * (l - 1) / e0) - 1) / (std::exp(kpe) - 1), S(0));
  }
};

/// MuJoCo's muscle curves (MuJoCo 2.2, `mju_muscleGain`, `mju_muscleBias`; the documented
/// `muscle` actuator), at its default shape lmin = 0.5, lmax = 1.6, fvmax = 1.2, fpmax = 1.3:
/// f_L a bump of four quadratic pieces, 0 outside [lmin, lmax] and 1 at 1; f_V 0 below v = -1,
/// (v + 1)^2 up to 0, then rising to fvmax at v = fvmax - 1; f_PE 0 below 1, a quadratic to half
/// fpmax at (1 + lmax) / 2, then linear. v is normalised by vmax optimal lengths per second (set
/// MuscleFibre::max_velocity to MuJoCo's vmax, 1.5 by default). A MuJoCo muscle of `range`
/// (r0, r1) and `lengthrange` (L0, L1) is the fibre L_o = (L1 - L0) / (r1 - r0),
/// L_ts = L0 - r0 L_o, no pennation (mujoco_fibre).
struct MuJoCoCurves {
  static constexpr const char* name = "MuJoCo";
  static constexpr double lmin = 0.5, lmax = 1.6, fvmax = 1.2, fpmax = 1.3, vmax = 1.5;
  template <class S>
  static S active_length(S l) {
    if (l < S(lmin) || l > S(lmax)) return S(0);
    const S a = S(0.5) * (S(lmin) + 1), b = S(0.5) * (1 + S(lmax));
    if (l <= a) {
      const S x = (l - S(lmin)) / (a - S(lmin));
      return S(0.5) * x * x;
    }
    if (l <= 1) {
      const S x = (1 - l) / (1 - a);
      return 1 - S(0.5) * x * x;
    }
    if (l <= b) {
      const S x = (l - 1) / (b - 1);
      return 1 - S(0.5) * x * x;
    }
    const S x = (S(lmax) - l) / (S(lmax) - b);
    return S(0.5) * x * x;
  }
  template <class S>
  static S velocity(S v) {
    const S y = S(fvmax) - 1;
    if (v <= -1) return S(0);
    if (v <= 0) return (v + 1) * (v + 1);
    if (v <= y) return S(fvmax) - (y - v) * (y - v) / y;
    return S(fvmax);
  }
  template <class S>
  static S passive(S l) {
    const S b = S(0.5) * (1 + S(lmax));
    if (l <= 1) return S(0);
    if (l <= b) {
      const S x = (l - 1) / (b - 1);
      return S(fpmax) * S(0.5) * x * x;
    }
    return S(fpmax) * (S(0.5) + (l - b) / (b - 1));
  }
};

/// The fibre's state from the muscle-tendon length L and its rate (rigid tendon, constant-thickness
/// pennation: the fibre keeps its height L_o sin(alpha_o) across the muscle).
template <class S>
struct FibreState {
  S length = 0;     ///< normalised fibre length l / L_o
  S velocity = 0;   ///< normalised fibre velocity (dl/dt) / (v_max L_o), positive lengthening
  S cos_angle = 1;  ///< cos of the pennation angle now
  static FibreState of(const MuscleFibre<S>& f, S length, S rate) {
    const S along = std::max(length - f.tendon_slack, S(0));  // the fibre's projection on the line of action
    const S h = f.optimal_length * std::sin(f.pennation);
    const S l = std::sqrt(along * along + h * h);
    FibreState s;
    s.cos_angle = l > 0 ? along / l : S(1);
    s.length = l / f.optimal_length;
    s.velocity = rate * s.cos_angle / (f.max_velocity * f.optimal_length);
    return s;
  }
};

/// The fibres of a MuJoCo muscle of `range` (r0, r1) and `lengthrange` (L0, L1) [m], with its vmax
/// [optimal lengths / s] (MuJoCoCurves).
template <class S>
MuscleFibre<S> mujoco_fibre(S r0, S r1, S length0, S length1, S vmax = S(MuJoCoCurves::vmax)) {
  MuscleFibre<S> f;
  f.optimal_length = (length1 - length0) / (r1 - r0);
  f.tendon_slack = length0 - r0 * f.optimal_length;
  f.max_velocity = vmax;
  return f;
}

/// A Hill-type muscle: the tension along the chain is
/// F_max (a f_L(l) f_V(v) + f_PE(l)) cos(alpha), l and v the fibre's normalised length and
/// velocity (FibreState), on the curves `Curves` (static active_length, velocity, passive).
template <class Curves = DeGroote2016Curves>
struct HillContraction {
  static constexpr bool state_dependent = true;
  static constexpr const char* name = "Hill";
  using curves = Curves;
  template <class S>
  static S tension(const MuscleFibre<S>& f, S max_force, S a, S length, S rate) {
    const FibreState<S> s = FibreState<S>::of(f, length, rate);
    return max_force *
           (a * Curves::active_length(s.length) * Curves::velocity(s.velocity) + Curves::passive(s.length)) *
           s.cos_angle;
  }
};

}  // namespace sinew
