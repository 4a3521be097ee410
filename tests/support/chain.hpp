// Test helpers: a vertical spring chain hanging from the world root.
#pragma once

#include <sinew/sinew.hpp>

namespace sinew::test {

/// One muscle hanging from the world at the origin along -z: `n` springs of whole-muscle
/// stiffness k_m, interior point mass m, bottom point mass M, initial length `length`.
template <class S>
MuscleSpec<S> hanging_chain(index n, S k_m, S m, S M, S length, S rest_length, S damping) {
  MuscleSpec<S> spec;
  spec.name = "chain";
  spec.origin = {0, {0, 0, 0}};
  spec.insertion = {-1, {0, 0, 0}};
  spec.segments = n;
  spec.stiffness = k_m;
  spec.damping = damping;
  spec.rest_length = rest_length;
  spec.point_mass.assign(static_cast<std::size_t>(n + 1), m);
  spec.point_mass.back() = M;
  for (index i = 0; i <= n; ++i) spec.path.push_back({0, 0, -length * S(i) / S(n)});
  return spec;
}

}  // namespace sinew::test
