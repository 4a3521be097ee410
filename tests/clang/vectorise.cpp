// The Clang test of SINEW_SIMD_LOOP without OpenMP (tests/CMakeLists.txt, "clang: "): one pass,
// the box lattice's fit, through Serial's for_each, which must vectorise. Clang needs the loop's
// mark for it: alone it cannot prove that the kernel's stores leave its loads alone, and it ran
// the fit unvectorised, 8x slower (docs/architecture.md, "Vectorization").
#include <sinew/exec/serial.hpp>
#include <sinew/kernels/grid_shape_matching.hpp>
#include <sinew/kernels/shape_matching.hpp>

void fit(const sinew::kernels::GridFitArgs<float>& args, sinew::index n) {
  sinew::for_each(sinew::Serial{}, n, sinew::kernels::GridFitAxial<float, 1>{args});
}
