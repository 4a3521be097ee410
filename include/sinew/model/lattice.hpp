// Lattices of hexahedral elements for ShapeMatchingSkin: a box (for tests, benchmarks and first
// experiments), and the layered lattice between an inner and an outer ring in each slice (the
// paper's section 2, step 3), with masses and dampers from a density and a damping ratio.
#pragma once

#include <array>
#include <cmath>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "sinew/core/error.hpp"
#include "sinew/geometry/closest.hpp"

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

/// Index of the point of ring r, ray k (taken modulo `rays`) and layer l (0 inner .. layers
/// outer) in a layered_lattice of `rays` rays and `layers` layers.
inline index layered_point(index r, index k, index l, index rays, index layers) {
  return (r * rays + (k % rays)) * (layers + 1) + l;
}

/// Step 3: joins the rings of R slices into a lattice. inner[r] and outer[r] are ring r's K
/// points [m] on the inner and outer boundary, ray k of one ring corresponding to ray k of the
/// next; rings go downwards (ring r + 1 below ring r, towards -z) and the rays counter-clockwise
/// seen from above. `layers` hexahedra span each ray's inner-to-outer segment. The result has
/// R K (layers + 1) points and (R - 1) K layers elements, in ShapeMatchingSkin's corner order,
/// and the (R - 1) K quads of the outer layer as its display surface (facing outwards);
/// stiffness, damping and masses are left empty for the caller (lump_masses, damping_from_ratio).
template <class S>
SkinSpec<S> layered_lattice(const std::vector<std::vector<Eigen::Matrix<S, 3, 1>>>& inner,
                            const std::vector<std::vector<Eigen::Matrix<S, 3, 1>>>& outer, index layers) {
  const index R = static_cast<index>(inner.size());
  sinew::detail::require(R >= 2 && outer.size() == inner.size(),
                         "layered_lattice: needs two or more rings, inner and outer");
  const index K = static_cast<index>(inner[0].size());
  sinew::detail::require(K >= 3 && layers >= 1, "layered_lattice: needs 3 or more rays and 1 or more layers");
  for (index r = 0; r < R; ++r)
    sinew::detail::require(static_cast<index>(inner[r].size()) == K && static_cast<index>(outer[r].size()) == K,
                           "layered_lattice: ring " + std::to_string(r) + " does not have " + std::to_string(K) +
                               " inner and outer points");
  SkinSpec<S> s;
  auto id = [&](index r, index k, index l) { return layered_point(r, k, l, K, layers); };
  for (index r = 0; r < R; ++r)
    for (index k = 0; k < K; ++k)
      for (index l = 0; l <= layers; ++l)
        s.points.push_back(inner[r][k] + (outer[r][k] - inner[r][k]) * (S(l) / S(layers)));
  for (index r = 0; r + 1 < R; ++r)
    for (index k = 0; k < K; ++k)
      for (index l = 0; l < layers; ++l)
        s.elements.push_back({id(r, k, l), id(r, k + 1, l), id(r, k + 1, l + 1), id(r, k, l + 1), id(r + 1, k, l),
                              id(r + 1, k + 1, l), id(r + 1, k + 1, l + 1), id(r + 1, k, l + 1)});
  for (index r = 0; r + 1 < R; ++r)
    for (index k = 0; k < K; ++k)
      s.surface.push_back({id(r, k, layers), id(r + 1, k, layers), id(r + 1, k + 1, layers), id(r, k + 1, layers)});
  return s;
}

/// Masses: each element's volume times `density` [kg/m^3], an eighth to each of its points.
template <class S>
void lump_masses(SkinSpec<S>& s, S density) {
  s.mass.assign(s.points.size(), S(0));
  for (const auto& e : s.elements) {
    std::array<Eigen::Matrix<S, 3, 1>, 8> c;
    for (int l = 0; l < 8; ++l) c[std::size_t(l)] = s.points[static_cast<std::size_t>(e[std::size_t(l)])];
    const S m = density * geometry::hex_volume<S>(c.data()) / S(8);
    for (index p : e) s.mass[static_cast<std::size_t>(p)] += m;
  }
}

/// Dampers for a damping ratio zeta: d_e = 2 zeta sqrt(k_e m), m the mass of the element's first
/// point (needs stiffness and mass).
template <class S>
void damping_from_ratio(SkinSpec<S>& s, S zeta) {
  s.damping.clear();
  for (std::size_t e = 0; e < s.elements.size(); ++e)
    s.damping.push_back(S(2) * zeta * std::sqrt(s.stiffness[e] * s.mass[static_cast<std::size_t>(s.elements[e][0])]));
}

/// The number of distinct edges of a lattice's hexahedra (12 per element, shared ones once).
template <class S>
index lattice_edge_count(const SkinSpec<S>& s) {
  static constexpr int pairs[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                       {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  std::set<std::pair<index, index>> edges;
  for (const auto& e : s.elements)
    for (const auto& p : pairs) {
      const index a = e[std::size_t(p[0])], b = e[std::size_t(p[1])];
      edges.insert({std::min(a, b), std::max(a, b)});
    }
  return static_cast<index>(edges.size());
}

}  // namespace sinew::model
