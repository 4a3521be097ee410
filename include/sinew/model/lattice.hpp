// A box-shaped lattice of hexahedral elements: the simplest ShapeMatchingSkin input, for
// tests, benchmarks and first experiments.
#pragma once

#include <Eigen/Core>

#include "sinew/tissue/shape_matching_skin.hpp"

namespace sinew::model {

/// nx * ny * nz points at spacing h [m] from the corner `lo`, one hexahedron per cell (corner
/// order as ShapeMatchingSkin expects), every element with stiffness k [N/m] and damping d
/// [N s/m], every point of mass m [kg].
template <class S>
SkinSpec<S> box_lattice(int nx, int ny, int nz, S h, S k, S d, S m,
                        const Eigen::Matrix<S, 3, 1>& lo = Eigen::Matrix<S, 3, 1>::Zero()) {
  SkinSpec<S> s;
  s.name = "box";
  auto id = [&](int i, int j, int l) { return index(i + nx * (j + ny * l)); };
  for (int l = 0; l < nz; ++l)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) s.points.push_back(lo + h * Eigen::Matrix<S, 3, 1>(S(i), S(j), S(l)));
  for (int l = 0; l + 1 < nz; ++l)
    for (int j = 0; j + 1 < ny; ++j)
      for (int i = 0; i + 1 < nx; ++i)
        s.elements.push_back({id(i, j, l), id(i + 1, j, l), id(i + 1, j + 1, l), id(i, j + 1, l), id(i, j, l + 1),
                              id(i + 1, j, l + 1), id(i + 1, j + 1, l + 1), id(i, j + 1, l + 1)});
  s.stiffness.assign(s.elements.size(), k);
  s.damping.assign(s.elements.size(), d);
  s.mass.assign(s.points.size(), m);
  return s;
}

}  // namespace sinew::model
