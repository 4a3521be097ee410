// The integrators' per-dof update kernels, ns per degree of freedom, on 1 and 2 threads.
#include <sinew/sinew.hpp>

#include "../support.hpp"

namespace {

template <class S>
struct Arrays {
  std::vector<S> q, v, a, w1, w2, w3;
  explicit Arrays(sinew::index n)
      : q(sinew::bench::random_vector<S>(n, -1, 1, 1)),
        v(sinew::bench::random_vector<S>(n, -1, 1, 2)),
        a(sinew::bench::random_vector<S>(n, -1, 1, 3)),
        w1(n),
        w2(n),
        w3(n) {}
};

template <class S, int Which>
void BM_Update(benchmark::State& state) {
  const sinew::index n = state.range(0);
  Arrays<S> d(n);
  const sinew::OpenMP exec{0, int(state.range(1))};
  const S h = S(1e-6);
  double arrays = 0;
  for (auto _ : state) {
    if constexpr (Which == 0) {
      sinew::for_each(exec, n, sinew::kernels::ExplicitEulerUpdate<S>{d.q.data(), d.v.data(), d.a.data(), h});
      arrays = 5;
    } else if constexpr (Which == 1) {
      sinew::for_each(exec, n, sinew::kernels::SymplecticEulerUpdate<S>{d.q.data(), d.v.data(), d.a.data(), h});
      arrays = 5;
    } else if constexpr (Which == 2) {
      sinew::for_each(exec, n, sinew::kernels::VerletDrift<S>{d.q.data(), d.v.data(), d.a.data(), d.w1.data(), h});
      sinew::for_each(exec, n, sinew::kernels::VerletKick<S>{d.v.data(), d.a.data(), h});
      arrays = 6 + 3;
    } else {
      sinew::for_each(exec, n,
                      sinew::kernels::Rk4Stage<S>{d.q.data(), d.v.data(), d.v.data(), d.a.data(), d.w1.data(),
                                                  d.w2.data(), d.w3.data(), d.w3.data(), S(1), h, true});
      arrays = 8;
    }
    benchmark::DoNotOptimize(d.q.data());
    benchmark::ClobberMemory();
  }
  sinew::bench::per_element(state, double(n));
  sinew::bench::bandwidth(state, double(n) * arrays * sizeof(S));
}

void sizes_threads(benchmark::internal::Benchmark* b) {
  for (int t : {1, 2})
    for (int n : {1 << 10, 1 << 13, 1 << 16, 1 << 20}) b->Args({n, t});
}

}  // namespace

BENCHMARK_TEMPLATE(BM_Update, double, 0)->Name("ExplicitEuler/double")->Apply(sizes_threads)->UseRealTime();
BENCHMARK_TEMPLATE(BM_Update, double, 1)->Name("SemiImplicitEuler/double")->Apply(sizes_threads)->UseRealTime();
BENCHMARK_TEMPLATE(BM_Update, double, 2)->Name("VelocityVerlet/double")->Apply(sizes_threads)->UseRealTime();
BENCHMARK_TEMPLATE(BM_Update, double, 3)->Name("RK4stage/double")->Apply(sizes_threads)->UseRealTime();
BENCHMARK_TEMPLATE(BM_Update, float, 1)->Name("SemiImplicitEuler/float")->Apply(sizes_threads)->UseRealTime();
SINEW_BENCH_STREAM_PROBE();
BENCHMARK_MAIN();
