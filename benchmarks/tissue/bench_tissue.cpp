// Tissue kernels per element: the shape-matching pass (rotation fit plus goal gather) per
// point, with the general kernels and with the grid kernels of a box lattice, the grid fit alone
// with and without subnormal numbers flushed, and the muscle-surface update per vertex, on 1 and
// 2 threads.
#include <sinew/sinew.hpp>

#include "../peer/lattice.hpp"
#include "../support.hpp"

namespace {

using S = double;

/// A box lattice of n^3 points, one warm-started rotation iteration per evaluation; `grid` false
/// keeps the general kernels.
template <class T>
sinew::SkinSpec<T> box(int n, bool grid) {
  sinew::SkinSpec<T> s = sinew::model::box_lattice<T>(n, n, n, T(0.01), T(100), T(0.1), T(0.001));
  s.iterations = 1;
  s.grid_kernels = grid;
  return s;
}

/// The box lattice of n = range(0) points a side with the kernels asked for, its points stretched by
/// 1.1 along x and sheared, at rest, under an OpenMP policy of range(1) threads.
template <class T, bool Grid>
struct StretchedBox {
  sinew::ShapeMatchingSkin<T> skin;
  sinew::index n;
  std::vector<T> q, v, a;
  sinew::OpenMP exec;
  explicit StretchedBox(benchmark::State& state)
      : skin(box<T>(int(state.range(0)), Grid)),
        n(skin.point_count()),
        q(3 * n),
        v(3 * n, 0),
        a(3 * n),
        exec{0, int(state.range(1))} {
    if (skin.uses_grid() != Grid) state.SkipWithError("the lattice did not take the kernels asked for");
    for (sinew::index i = 0; i < n; ++i) {
      const auto p = skin.spec().points[i];
      q[i] = T(1.1) * p.x(), q[n + i] = p.y() + T(0.1) * p.x(), q[2 * n + i] = p.z();
    }
  }
  sinew::Points<const T> x() const { return sinew::points_in_blocks<const T>(q.data(), n); }
  sinew::Points<const T> vel() const { return sinew::points_in_blocks<const T>(v.data(), n); }
  void evaluate() {
    skin.accelerations(exec, T(0), x(), vel(), sinew::points_in_blocks(a.data(), n), {0, 0, T(-9.81)});
  }
};

/// One shape-matching evaluation (fit every element, gather every point), ns per point: the
/// general kernels (per-slot indices and rest offsets) or the grid kernels.
template <class T, bool Grid>
void shape_matching(benchmark::State& state) {
  StretchedBox<T, Grid> b(state);
  const sinew::ShapeMatchingSkin<T>& skin = b.skin;
  const sinew::index n = b.n;
  for (auto _ : state) {
    b.evaluate();
    benchmark::ClobberMemory();
  }
  sinew::bench::per_element(state, double(n));
  const double e = double(skin.element_count()), t = sizeof(T);
  if (Grid)
    // the least traffic, each array once: per cell k, d, the rotation in and out and the 12 goal
    // values written; per point x and v for each pass, the 12 goal values read (each cell's
    // once), the 3 layer sums written and read, K, D, share, 1/m and its acceleration (about
    // 0.47 kB per point in double)
    sinew::bench::bandwidth(state, e * (2 + 8 + 12) * t + double(n) * (12 + 12 + 6 + 7) * t);
  else
    // per element its 8 slots' point index, rest offset and pull (written), k, d, the rotation in
    // and out and the centroid; per point x and v for each of the two passes, its 8 slot entries,
    // the 8 pulls it reads, K, D, share, 1/m and its acceleration (about 0.96 kB per point in
    // double, 0.54 kB in float)
    sinew::bench::bandwidth(state,
                            e * (8 * 8 + (8 * 3 + 8 * 3 + 2 + 8 + 3) * t) + double(n) * (8 * 8 + (12 + 24 + 7) * t));
}
template <class T>
void BM_ShapeMatching(benchmark::State& state) {
  shape_matching<T, false>(state);
}
template <class T>
void BM_GridShapeMatching(benchmark::State& state) {
  shape_matching<T, true>(state);
}

/// The skin's energy (what a checked step computes, once or, with a collision rule, twice): each
/// element's shape-matching energy in a pass, their sum, and the points' kinetic and gravitational
/// energy, on the box lattice of shape_matching with the general kernels or the grid kernels, after
/// one evaluation (the fit's rotations), ns per point.
template <class T, bool Grid>
void BM_SkinEnergy(benchmark::State& state) {
  StretchedBox<T, Grid> b(state);
  const sinew::index n = b.n;
  b.evaluate();
  T sink = 0;
  for (auto _ : state) {
    sink += b.skin.energy(b.exec, b.x(), b.vel(), {0, 0, T(-9.81)}).elastic;
    benchmark::DoNotOptimize(sink);
  }
  sinew::bench::per_element(state, double(n));
}

/// GridFit without its flush of subnormal numbers: the same operator(), no flush_subnormals.
template <class Fit>
struct Unflushed {
  Fit fit;
  SINEW_INLINE void operator()(sinew::index p) const { fit(p); }
};

/// The grid fit alone (kernels::GridFitAxial, one rotation step, serial), ns per cell, on the
/// states of bench_bullet's lattice of range(0) points a side after range(1) steps from rest:
/// each evaluation fits the same points again from the last rotation. Flushed: as a host runs it,
/// with subnormal numbers flushed to zero (detail::FlushSubnormals); not: the same fit without,
/// which shows what subnormal numbers among the fit's intermediate values cost (docs/benchmarks.md).
template <class T, bool Flushed>
void BM_GridFit(benchmark::State& state) {
  auto scene = sinew::bench::peer::sinew_scene<T>(int(state.range(0)), sinew::bench::peer::common_dt(), true);
  for (long s = 0; s < state.range(1); ++s) scene->step();
  const auto& skin = scene->template tissue<0>();
  if (!skin.uses_axial_grid()) state.SkipWithError("the lattice did not take the axial grid kernels");
  using Fit = sinew::kernels::GridFitAxial<T, 1>;
  const Fit fit{skin.grid_fit_kernel(scene->template positions<0>(), scene->template velocities<0>())};
  const sinew::index cells = skin.grid_fit_count();
  for (auto _ : state) {
    if constexpr (Flushed)
      sinew::for_each(sinew::Serial{}, cells, fit);
    else
      sinew::for_each(sinew::Serial{}, cells, Unflushed<Fit>{fit});
    benchmark::ClobberMemory();
  }
  sinew::bench::per_element(state, double(cells));
}

/// The surface update of `chains` muscles of 16 segments and 12 vertices per ring, ns per vertex.
void BM_SurfaceUpdate(benchmark::State& state) {
  const int chains = int(state.range(0));
  std::vector<sinew::MuscleSpec<S>> specs;
  for (int c = 0; c < chains; ++c) {
    sinew::MuscleSpec<S> m;
    m.name = "m" + std::to_string(c);
    m.origin = {0, {S(c) * 0.05, 0, 0}};
    m.segments = 16;
    m.mass = 0.1;
    m.stiffness = 100;
    for (int i = 0; i <= 16; ++i) m.path.push_back({S(c) * 0.05, 0.001 * i * i, -S(i) * 0.02});
    specs.push_back(m);
  }
  sinew::SpringMuscle<S> muscle(specs);
  sinew::Skeleton<S> sk;
  muscle.bind(sk);
  const sinew::index n = muscle.point_count();
  std::vector<S> q(3 * n), v(3 * n);
  const sinew::Pose<S> root{};
  muscle.initial_state(&root, sinew::points_in_blocks(q.data(), n), sinew::points_in_blocks(v.data(), n));
  sinew::MuscleSurface<S> surf(muscle.layout(), std::vector<sinew::SurfaceSpec<S>>(chains),
                               sinew::points_in_blocks<const S>(q.data(), n), &root);
  for (sinew::index i = 0; i < n; ++i) q[2 * n + i] *= 0.8;  // shortened
  for (auto _ : state) {
    surf.update(sinew::points_in_blocks<const S>(q.data(), n), &root);
    benchmark::ClobberMemory();
  }
  sinew::bench::per_element(state, double(surf.vertex_count()));
  sinew::bench::bandwidth(state, double(surf.vertex_count()) * 3 * sizeof(S));  // each vertex written once
}

}  // namespace

BENCHMARK_TEMPLATE(BM_ShapeMatching, double)->ArgsProduct({{10, 22, 47, 100}, {1, 2}})->UseRealTime();
BENCHMARK_TEMPLATE(BM_ShapeMatching, float)->ArgsProduct({{10, 22, 47, 100}, {1, 2}})->UseRealTime();
BENCHMARK_TEMPLATE(BM_GridShapeMatching, double)->ArgsProduct({{10, 22, 47, 100}, {1, 2}})->UseRealTime();
BENCHMARK_TEMPLATE(BM_GridShapeMatching, float)->ArgsProduct({{10, 22, 47, 100}, {1, 2}})->UseRealTime();
BENCHMARK_TEMPLATE(BM_GridFit, float, false)->ArgsProduct({{10, 20}, {50, 30000}})->UseRealTime();
BENCHMARK_TEMPLATE(BM_GridFit, float, true)->ArgsProduct({{10, 20}, {50, 30000}})->UseRealTime();
// lattices of 16 and 32 points a side beside their neighbours: the cell planes' stride
// (ShapeMatchingSkin::grid_plane_stride; docs/benchmarks.md, "Power-of-two lattices")
BENCHMARK_TEMPLATE(BM_GridFit, float, true)->ArgsProduct({{15, 16, 17, 31, 32, 33}, {50}})->UseRealTime();
BENCHMARK_TEMPLATE(BM_SkinEnergy, double, false)->ArgsProduct({{10, 22, 47}, {1}})->UseRealTime();
BENCHMARK_TEMPLATE(BM_SkinEnergy, double, true)->ArgsProduct({{10, 22, 47}, {1}})->UseRealTime();
BENCHMARK(BM_SurfaceUpdate)->Arg(16)->Arg(256)->Arg(4096)->UseRealTime();
SINEW_BENCH_STREAM_PROBE();
BENCHMARK_MAIN();
