// The knee example's whole model (muscles with surfaces, the fat lattice from the phantom's slices)
// at sizes from 1k to 100k fat points: the cost of one step per fat point, without and with the
// projection rule, on one and two threads (docs/benchmarks.md, "The knee at its real sizes").
#include <algorithm>

#include <sinew/sinew.hpp>

#include "../support.hpp"

namespace {

using S = double;

/// The knee from the phantom with `rays` fat rays and rings `spacing` apart [m]; the phantom's
/// slices are as close as the rings (5 mm, or closer where the rings are).
sinew::model::KneeModel<S> knee_of_size(int rays, double spacing) {
  sinew::model::PhantomOptions p;
  p.slice_spacing = std::min(p.slice_spacing, spacing);
  sinew::model::SliceModelOptions<S> o;
  o.fat.rays = rays;
  o.fat.ring_spacing = spacing;
  return sinew::model::knee_model_from_slices<S>(sinew::model::leg_phantom(p), {}, o);
}

/// Range: fat rays, ring spacing [0.1 mm], the rule (0: none, 1: the projection rule), threads.
/// The scene steps at suggest_dt (or 6e-4 s where that is smaller), checks every 10 steps, the
/// flexors at 0.5, as knee_flexion does; "ns_per_elem" is the step's time per fat point,
/// "fat_points" the lattice's size.
template <class Collision>
void knee_of_size_steps(benchmark::State& state) {
  const auto model = knee_of_size(int(state.range(0)), double(state.range(1)) * 1e-4);
  sinew::SceneOptions<S> o;
  o.dt = 6e-4;
  o.check_interval = 10;
  sinew::OpenMP exec;
  exec.threads = int(state.range(3));
  using Scene = sinew::Scene<sinew::SemiImplicitEuler, Collision, sinew::OpenMP, sinew::SpringMuscle<S>,
                             sinew::ShapeMatchingSkin<S>>;
  o.dt = std::min(o.dt, sinew::suggest_dt(Scene(model.skeleton, o, model.muscles, model.fat, sinew::SemiImplicitEuler{},
                                                Collision{}, exec)));
  Scene scene(model.skeleton, o, model.muscles, model.fat, sinew::SemiImplicitEuler{}, Collision{}, exec);
  auto& m = scene.template tissue<0>();
  m.set_activation(m.muscle_index("biceps_femoris_long"), 0.5);
  m.set_activation(m.muscle_index("biceps_femoris_short"), 0.5);
  for (auto _ : state) scene.step();
  const double points = double(model.fat.point_count());
  sinew::bench::per_element(state, points);
  state.counters["fat_points"] = points;
}

void BM_KneeSizeStep(benchmark::State& state) {
  if (state.range(2) == 0)
    knee_of_size_steps<sinew::NoCollision>(state);
  else
    knee_of_size_steps<sinew::ClosestPointProjection>(state);
}

// 1,088 (the default), 4,288, 17,024, 63,744 and 99,600 fat points
void sizes(benchmark::internal::Benchmark* b) {
  const int sizes[5][2] = {{16, 200}, {32, 100}, {64, 50}, {128, 25}, {200, 25}};
  for (const auto& s : sizes)
    for (int rule : {0, 1})
      for (int threads : {1, 2}) b->Args({s[0], s[1], rule, threads});
}

}  // namespace

BENCHMARK(BM_KneeSizeStep)->Apply(sizes)->UseRealTime()->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
