// A user-written integrator, the implicit midpoint's explicit cousin (Heun's method), plugged
// into a sinew scene without touching the library.
#include <cstdio>

#include <sinew/sinew.hpp>

namespace user {

/// Heun's method (explicit trapezoid), second order: two force evaluations per step.
struct Heun {
  static constexpr int scratch_arrays = 4;  // a0, q_pred, v_pred, a1

  template <class System, class Exec>
  void step(System& sys, const Exec& exec, typename System::scalar t, typename System::scalar h,
            sinew::Workspace<typename System::scalar> ws) const {
    using S = typename System::scalar;
    const sinew::StateView<S> s = sys.state();
    S *a0 = ws[0], *qp = ws[1], *vp = ws[2], *a1 = ws[3];
    // Euler predictor
    sys.accelerations(t, s, a0);
    for_each(exec, s.n, [=](sinew::index i) {
      qp[i] = s.q[i] + h * s.v[i];
      vp[i] = s.v[i] + h * a0[i];
    });
    const sinew::StateView<S> pred{qp, vp, s.n};
    sys.constrain(pred);
    // trapezoid corrector
    sys.accelerations(t + h, pred, a1);
    for_each(exec, s.n, [=](sinew::index i) {
      s.q[i] += S(0.5) * h * (s.v[i] + vp[i]);
      s.v[i] += S(0.5) * h * (a0[i] + a1[i]);
    });
    sys.constrain(s);
  }
};

}  // namespace user

int main() {
  using S = double;
  sinew::Skeleton<S> leg = sinew::model::leg_skeleton<S>();
  sinew::SpringMuscle<S> muscles(sinew::model::knee_muscles<S>(leg));
  sinew::SceneOptions<S> options;
  options.dt = 1e-4;
  sinew::Scene<user::Heun, sinew::NoCollision, sinew::Serial, sinew::SpringMuscle<S>> scene(leg, options, muscles);

  // contract the biceps femoris and watch the knee flex
  auto& m = scene.tissue<0>();
  m.set_activation(m.muscle_index("biceps_femoris_long"), 0.5);
  m.set_activation(m.muscle_index("biceps_femoris_short"), 0.5);
  const sinew::index knee = scene.skeleton().joint_index("knee");
  for (int k = 1; k <= 5; ++k) {
    scene.advance(0.2);
    std::printf("t = %.1f s  knee = %6.2f deg\n", scene.time(), scene.joint_angle(knee) * 180 / 3.14159265358979);
  }
  return scene.joint_angle(knee) > 0 ? 0 : 1;
}
