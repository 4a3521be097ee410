// The knee scene after 0.2 s of the flexion, for tests/cuda's check of its forces on the device;
// host code, compiled by the host compiler.
#include "kernel_checks.hpp"

namespace cuda_checks {

KneeState knee_after_flexion() {
  using S = double;
  const auto model = sinew::model::knee_model_from_slices<S>(sinew::model::leg_phantom());
  sinew::SceneOptions<S> o;
  o.dt = 6e-4;
  sinew::Scene<sinew::SemiImplicitEuler, sinew::ClosestPointProjection, sinew::Serial, sinew::SpringMuscle<S>,
               sinew::ShapeMatchingSkin<S>>
      scene(model.skeleton, o, model.muscles, model.fat);
  auto& muscles = scene.tissue<0>();
  for (int k = 0; k < 333; ++k) {
    for (const index f : {0, 1}) muscles.set_activation(f, sinew::model::flexor_activation(scene.time(), 0.85));
    scene.step();
  }
  // each tissue's state as x, y, z blocks
  std::vector<S> mx, mv, fx, fv;
  auto flat = [](sinew::Points<const S> p) {
    std::vector<S> out(p.x, p.x + p.size);
    out.insert(out.end(), p.y, p.y + p.size), out.insert(out.end(), p.z, p.z + p.size);
    return out;
  };
  scene.visit_tissues([&](const auto& t, sinew::Points<const S> x, sinew::Points<const S> v) {
    if constexpr (std::is_same_v<std::decay_t<decltype(t)>, sinew::SpringMuscle<S>>)
      mx = flat(x), mv = flat(v);
    else
      fx = flat(x), fv = flat(v);
  });
  return {scene.tissue<0>(),
          scene.tissue<1>(),
          mx,
          mv,
          fx,
          fv,
          scene.joint_angle(scene.skeleton().joint_index(sinew::model::LegNames::knee))};
}

KneeParts knee_parts() {
  const auto model = sinew::model::knee_model_from_slices<double>(sinew::model::leg_phantom());
  sinew::SceneOptions<double> o;
  o.dt = 6e-4;
  return {model.skeleton, o, model.muscles, model.fat};
}

template <class Integrator, class Collision = sinew::NoCollision>
using KneeScene =
    sinew::Scene<Integrator, Collision, sinew::Serial, sinew::SpringMuscle<double>, sinew::ShapeMatchingSkin<double>>;

template <class Integrator, class Collision>
std::vector<double> knee_on_cpu(index steps) {
  const KneeParts k = knee_parts();
  KneeScene<Integrator, Collision> scene(k.skeleton, k.options, k.muscles, k.fat);
  for (index i = 0; i < steps; ++i) {
    for (const index f : {0, 1}) scene.template tissue<0>().set_activation(f, knee_test_activation(scene.time()));
    scene.step();
  }
  const sinew::StateView<double> s = scene.state();
  std::vector<double> out(s.q, s.q + s.n);
  out.insert(out.end(), s.v, s.v + s.n);
  return out;
}
template std::vector<double> knee_on_cpu<sinew::SemiImplicitEuler, sinew::NoCollision>(index);
template std::vector<double> knee_on_cpu<sinew::RK4, sinew::NoCollision>(index);
template std::vector<double> knee_on_cpu<sinew::SemiImplicitEuler, sinew::ClosestPointProjection>(index);
template std::vector<double> knee_on_cpu<sinew::RK4, sinew::ClosestPointProjection>(index);

std::pair<index, std::string> knee_unstable_on_cpu(double dt, index steps) {
  KneeParts k = knee_parts();
  k.options.dt = dt;
  KneeScene<sinew::SemiImplicitEuler> scene(k.skeleton, k.options, k.muscles, k.fat);
  try {
    while (scene.step_count() < steps) scene.step();
  } catch (const sinew::Unstable& u) {
    return {scene.step_count(), u.what()};
  }
  return {-1, ""};
}

}  // namespace cuda_checks
