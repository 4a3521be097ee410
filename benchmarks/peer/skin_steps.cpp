// Steps bench_bullet's sinew scene (benchmarks/peer/lattice.hpp: an n x n x n box lattice, its
// bottom layer fixed) a given number of times, for an instruction count under callgrind that
// does not move with the machine's load: benchmarks/callgrind_skin.sh counts only run_steps.
//   skin_steps N STEPS float|double grid|general
#include <cstdio>
#include <cstdlib>
#include <string>

#include "lattice.hpp"

namespace {

/// The steps alone (callgrind's --toggle-collect names this function), not the scene's set-up.
template <class Scene>
__attribute__((noinline)) void run_steps(Scene& scene, long steps) {
  for (long s = 0; s < steps; ++s) scene.step();
}

template <class S>
int run(int n, long steps, bool grid) {
  auto scene = sinew::bench::peer::sinew_scene<S>(n, sinew::bench::peer::common_dt(), grid);
  run_steps(*scene, steps);
  const auto x = scene->template positions<0>();
  // the top corner's height, so that the steps are not optimised away and a blow-up shows
  std::printf("skin_steps: %d^3 points, %ld steps, top corner at z = %.6f m\n", n, steps,
              double(x.get(x.size - 1).z()));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5 || (std::string(argv[3]) != "float" && std::string(argv[3]) != "double") ||
      (std::string(argv[4]) != "grid" && std::string(argv[4]) != "general")) {
    std::fprintf(stderr, "usage: skin_steps N STEPS float|double grid|general\n");
    return 2;
  }
  const int n = std::atoi(argv[1]);
  const long steps = std::atol(argv[2]);
  if (n < 2 || steps < 0) {
    std::fprintf(stderr, "skin_steps: N must be at least 2 and STEPS at least 0\n");
    return 2;
  }
  const bool grid = std::string(argv[4]) == "grid";
  return std::string(argv[3]) == "float" ? run<float>(n, steps, grid) : run<double>(n, steps, grid);
}
