// suggest_dt and stable_step: each integrator's stable step on a damped mode against its closed
// form, and the suggested step of a muscle chain against the largest dt found stable by running
// it (bisection on the scene itself).
#include <cmath>

#include <catch2/catch.hpp>
#include <sinew/sinew.hpp>

namespace {
using S = double;

/// A chain of `segments` springs between two fixed points (bone 0, the world), activated.
sinew::SpringMuscle<S> chain(sinew::index segments) {
  sinew::MuscleSpec<S> m;
  m.name = "chain";
  m.origin = {0, {0, 0, 0}};
  m.insertion = {0, {0, 0, -0.3}};
  m.segments = segments;
  m.mass = 0.1;
  m.stiffness = 2000;
  m.max_force = 400;
  m.damping = sinew::model::spring_damping<S>(2000, 0.1, segments, 0.2);
  return sinew::SpringMuscle<S>({m});
}

/// Whether `steps` steps of dt run without the scene's instability check tripping.
template <class I>
bool runs(S dt, sinew::index segments, int steps) {
  sinew::Skeleton<S> sk(sinew::BoneSpec<S>{"ground"});
  sinew::SceneOptions<S> o;
  o.dt = dt;
  o.check_interval = 10;
  sinew::Scene<I, sinew::NoCollision, sinew::Serial, sinew::SpringMuscle<S>> scene(sk, o, chain(segments));
  scene.template tissue<0>().set_activation(0, 0.5);
  try {
    for (int s = 0; s < steps; ++s) scene.step();
  } catch (const sinew::Unstable&) {
    return false;
  }
  return true;
}

}  // namespace

TEST_CASE("stable_step: each integrator's limit on a damped mode matches its closed form", "[scene]") {
  const S w = 1500;
  for (const S zeta : {0.0, 0.1, 0.4}) {
    INFO("zeta " << zeta);
    // symplectic Euler: the step's matrix has trace 2 - h^2 - 2 zeta h and determinant
    // 1 - 2 zeta h (h = omega dt); Jury's conditions give h < 2 (sqrt(1 + zeta^2) - zeta), h < 1/zeta
    const S se = std::min(2 * (std::sqrt(1 + zeta * zeta) - zeta), zeta > 0 ? 1 / zeta : 1e9) / w;
    CHECK(sinew::stable_step<sinew::SemiImplicitEuler>(w, zeta) == Approx(se).epsilon(1e-9));
    // explicit Euler: |1 + h lambda| < 1 with lambda = omega (-zeta +- i sqrt(1 - zeta^2)): h < 2 zeta
    CHECK(sinew::stable_step<sinew::ExplicitEuler>(w, zeta) == Approx(2 * zeta / w).margin(1e-12));
  }
  // undamped: velocity Verlet 2 / omega, RK4 2 sqrt(2) / omega (its region on the imaginary axis)
  CHECK(sinew::stable_step<sinew::VelocityVerlet>(w, 0.0) == Approx(2 / w).epsilon(1e-9));
  CHECK(sinew::stable_step<sinew::RK4>(w, 0.0) == Approx(2 * std::sqrt(2.0) / w).epsilon(1e-9));
}

TEST_CASE("suggest_dt: a muscle chain's suggested step is safe and close to the largest stable one", "[scene]") {
  sinew::Skeleton<S> sk(sinew::BoneSpec<S>{"ground"});
  for (const sinew::index n : {4, 8}) {
    INFO(n << " segments");
    sinew::Scene<sinew::SemiImplicitEuler, sinew::NoCollision, sinew::Serial, sinew::SpringMuscle<S>> scene(
        sk, sinew::SceneOptions<S>{}, chain(n));
    const S suggested = sinew::suggest_dt(scene, 1.0);
    // the largest dt that runs 20 000 steps, by bisection between a stable and an unstable one
    S lo = suggested / 4, hi = suggested * 4;
    REQUIRE(runs<sinew::SemiImplicitEuler>(lo, n, 20000));
    REQUIRE(!runs<sinew::SemiImplicitEuler>(hi, n, 20000));
    for (int it = 0; it < 12; ++it) {
      const S mid = std::sqrt(lo * hi);
      (runs<sinew::SemiImplicitEuler>(mid, n, 20000) ? lo : hi) = mid;
    }
    // Gershgorin's bound is above the chain's fastest mode, 2 sqrt(k/m) sin((n - 1) pi / (2 n))
    // with both ends fixed: the suggestion is at most the limit, within that factor and the
    // bisection's 1.2 % below it
    CHECK(suggested <= hi * 1.001);
    CHECK(suggested >= lo * std::sin((n - 1) * M_PI / (2 * n)) * 0.97);
  }
}
