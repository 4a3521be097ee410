// Where OpenMP starts to pay: one light pass (a symplectic update) at growing sizes, serial
// against a 2-thread parallel region. The crossover sets OpenMP::serial_below.
#include <sinew/sinew.hpp>

#include "../support.hpp"

namespace {

void BM_Pass(benchmark::State& state) {
  const sinew::index n = state.range(0);
  const int threads = int(state.range(1));
  auto q = sinew::bench::random_vector<double>(n, -1, 1, 1), v = q, a = q;
  const sinew::kernels::SymplecticEulerUpdate<double> k{q.data(), v.data(), a.data(), 1e-6};
  for (auto _ : state) {
    if (threads == 1)
      sinew::for_each(sinew::Serial{}, n, k);
    else
      sinew::for_each(sinew::OpenMP{0, threads}, n, k);
    benchmark::ClobberMemory();
  }
  sinew::bench::per_element(state, double(n));
}

}  // namespace

BENCHMARK(BM_Pass)->ArgsProduct({benchmark::CreateRange(256, 1 << 18, 2), {1, 2}})->UseRealTime();
BENCHMARK_MAIN();
