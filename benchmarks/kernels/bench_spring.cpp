// The spring-force pass: SpringChainAccel over n springs in a lattice-ordered layout, on 1 and
// 2 threads, against a plain reference loop over array-of-structures data.
#include <Eigen/Core>
#include <sinew/sinew.hpp>

#include "../support.hpp"

namespace {

template <class S>
struct Chain {
  std::vector<S> x, y, z, vx, vy, vz, k, rest, d, inv_m, ax, ay, az;
  explicit Chain(sinew::index n)
      : x(sinew::bench::random_vector<S>(n, 0, 1, 1)),
        y(sinew::bench::random_vector<S>(n, 0, 1, 2)),
        z(sinew::bench::random_vector<S>(n, 0, 1, 3)),
        vx(sinew::bench::random_vector<S>(n, -1, 1, 4)),
        vy(sinew::bench::random_vector<S>(n, -1, 1, 5)),
        vz(sinew::bench::random_vector<S>(n, -1, 1, 6)),
        k(n, S(1000)),
        rest(n, S(0.1)),
        d(n, S(1)),
        inv_m(n, S(10)),
        ax(n),
        ay(n),
        az(n) {}
  sinew::kernels::SpringChainAccel<S> kernel() {
    return {
        x.data(),     y.data(),  z.data(),  vx.data(), vy.data(), vz.data(), k.data(), rest.data(),           d.data(),
        inv_m.data(), ax.data(), ay.data(), az.data(), 0,         0,         S(-9.81), sinew::index(x.size())};
  }
};

/// ns per spring of the gather kernel; state.range(1) threads (OpenMP, no serial threshold).
template <class S>
void BM_SpringChain(benchmark::State& state) {
  const sinew::index n = state.range(0);
  Chain<S> c(n + 1);
  const auto kern = c.kernel();
  const sinew::OpenMP exec{0, int(state.range(1))};
  for (auto _ : state) {
    sinew::for_each(exec, n - 1, kern);
    kern.boundary(0);
    kern.boundary(n);
    benchmark::DoNotOptimize(c.ax.data());
    benchmark::ClobberMemory();
  }
  sinew::bench::per_element(state, double(n));
  // reads x, v (6), k, L_eff, D, 1/m; writes a (3)
  sinew::bench::bandwidth(state, double(n) * 13 * sizeof(S));
}

/// The blocked kernel: each spring computed once.
template <class S>
void BM_SpringChainBlocked(benchmark::State& state) {
  const sinew::index n = state.range(0);
  Chain<S> c(n + 1);
  const sinew::kernels::SpringChainAccelBlocked<S> kern{c.kernel()};
  const sinew::OpenMP exec{0, int(state.range(1))};
  for (auto _ : state) {
    sinew::for_each(exec, kern.blocks(), kern);
    kern.chain.boundary(0);
    kern.chain.boundary(n);
    benchmark::DoNotOptimize(c.ax.data());
    benchmark::ClobberMemory();
  }
  sinew::bench::per_element(state, double(n));
  sinew::bench::bandwidth(state, double(n) * 13 * sizeof(S));
}

/// The plain reference: array of structures, one spring at a time, scatter to both ends.
template <class S>
void BM_SpringReference(benchmark::State& state) {
  using V = Eigen::Matrix<S, 3, 1>;
  const sinew::index n = state.range(0);
  std::vector<V> x(n + 1), v(n + 1), f(n + 1);
  auto r = sinew::bench::random_vector<S>(6 * (n + 1), -1, 1, 7);
  for (sinew::index i = 0; i <= n; ++i)
    x[i] = V(r[6 * i], r[6 * i + 1], r[6 * i + 2]), v[i] = V(r[6 * i + 3], r[6 * i + 4], r[6 * i + 5]);
  std::vector<S> k(n, 1000), rest(n, S(0.1)), d(n, 1), inv_m(n + 1, 10);
  for (auto _ : state) {
    for (auto& fi : f) fi.setZero();
    for (sinew::index j = 0; j < n; ++j) {
      const V e = x[j + 1] - x[j];
      const S l = e.norm();
      const V u = e / l;
      const S t = k[j] * (l - rest[j]) + d[j] * u.dot(v[j + 1] - v[j]);
      f[j] += t * u;
      f[j + 1] -= t * u;
    }
    for (sinew::index i = 0; i <= n; ++i) f[i] = inv_m[i] * f[i] + V(0, 0, S(-9.81));
    benchmark::DoNotOptimize(f.data());
    benchmark::ClobberMemory();
  }
  sinew::bench::per_element(state, double(n));
}

void sizes_threads(benchmark::internal::Benchmark* b) {
  for (int t : {1, 2})
    for (int n : {1 << 10, 1 << 13, 1 << 16, 1 << 20}) b->Args({n, t});
}
void sizes(benchmark::internal::Benchmark* b) {
  for (int n : {1 << 10, 1 << 13, 1 << 16, 1 << 20}) b->Args({n});
}

}  // namespace

BENCHMARK_TEMPLATE(BM_SpringChain, float)->Apply(sizes_threads)->UseRealTime();
BENCHMARK_TEMPLATE(BM_SpringChain, double)->Apply(sizes_threads)->UseRealTime();
BENCHMARK_TEMPLATE(BM_SpringChainBlocked, float)->Apply(sizes_threads)->UseRealTime();
BENCHMARK_TEMPLATE(BM_SpringChainBlocked, double)->Apply(sizes_threads)->UseRealTime();
BENCHMARK_TEMPLATE(BM_SpringReference, float)->Apply(sizes)->UseRealTime();
BENCHMARK_TEMPLATE(BM_SpringReference, double)->Apply(sizes)->UseRealTime();
SINEW_BENCH_STREAM_PROBE();
BENCHMARK_MAIN();
