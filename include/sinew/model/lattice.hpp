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

/// The elastic material of a skin lattice: what the lattice's elements are made of, so that the
/// same tissue gives the same response at any resolution (docs/model.md, "The fat as a material").
template <class S>
struct SkinMaterial {
  S modulus = S(10e3);       ///< Young's modulus E [Pa]
  S density = S(900);        ///< [kg/m^3]
  S damping_ratio = S(0.3);  ///< each element's damper, as a ratio of its critical damping
};

/// The share of each point: 1 / (the number of elements that hold it), the weight shape matching
/// gives it in each of them (kernels::ElementEnergyTerms).
template <class S>
std::vector<S> point_shares(const SkinSpec<S>& s) {
  std::vector<S> share(s.points.size(), S(0));
  for (const auto& e : s.elements)
    for (index p : e) share[static_cast<std::size_t>(p)] += S(1);
  for (S& v : share) v = v > 0 ? S(1) / v : S(0);
  return share;
}

/// The paper's stiffness k_e [N/m] that gives element e of the paper's form (SkinSpec::stiffness)
/// the modulus E [Pa] under a uniform strain (docs/model.md, "The fat as a material"): shape
/// matching stores 1/2 k_e sum_l s_l |R r_l - d_l|^2 for the displacements d_l of its corners from
/// the rigid fit, which under a small symmetric strain eps is 1/2 k_e tr(eps^T eps sum_l s_l r_l
/// r_l^T); a material of Poisson ratio 0 stores 1/2 E V |eps|^2. Equal for the mean of the moment's
/// diagonal: k_e = 3 E V / sum_l s_l |r_l|^2, r_l the corners' offsets from their centroid at rest,
/// s_l their points' shares (point_shares), V the element's volume. Exact for a cube only: a thin
/// element is softer across its thickness than its material; the material form (apply_material)
/// is not.
template <class S>
S element_stiffness(const SkinSpec<S>& s, index e, S modulus, const std::vector<S>& share) {
  std::array<Eigen::Matrix<S, 3, 1>, 8> c;
  Eigen::Matrix<S, 3, 1> centre = Eigen::Matrix<S, 3, 1>::Zero();
  const auto& el = s.elements[static_cast<std::size_t>(e)];
  for (int l = 0; l < 8; ++l) centre += (c[std::size_t(l)] = s.points[static_cast<std::size_t>(el[std::size_t(l)])]);
  centre /= S(8);
  S moment = 0;
  for (int l = 0; l < 8; ++l)
    moment += share[static_cast<std::size_t>(el[std::size_t(l)])] * (c[std::size_t(l)] - centre).squaredNorm();
  const S volume = geometry::hex_volume<S>(c.data());
  sinew::detail::require_lazy(volume > 0 && moment > 0, [&] {
    return "skin '" + s.name + "': element " + std::to_string(e) + " has no volume at rest (" +
           std::to_string(double(volume)) + " m^3): no stiffness follows from a modulus";
  });
  return S(3) * modulus * volume / moment;
}

/// Makes the lattice of the material `m` in the material form (SkinSpec::modulus): each element's
/// modulus `modulus_of(e)` [Pa] (the material's, or a region's), the points' masses from the
/// density (lump_masses) and each damper d_e = 2 zeta sqrt(k_h m) from the damping ratio, k_h the
/// element's hourglass stiffness (ShapeMatchingSkin::material_constants) and m its first point's
/// mass. The stiffness stays empty: the skin derives it.
template <class S, class ModulusOf>
void apply_material(SkinSpec<S>& s, const SkinMaterial<S>& m, const ModulusOf& modulus_of) {
  sinew::detail::require(m.modulus > 0 && m.density > 0 && m.damping_ratio >= 0,
                         "skin '" + s.name +
                             "': the material needs a modulus > 0 Pa, a density > 0 kg/m^3 and a "
                             "damping ratio >= 0");
  lump_masses(s, m.density);
  s.stiffness.clear(), s.modulus.clear(), s.damping.clear();
  for (index e = 0; e < static_cast<index>(s.elements.size()); ++e) {
    const auto& el = s.elements[static_cast<std::size_t>(e)];
    std::array<Eigen::Matrix<S, 3, 1>, 8> c;
    for (int l = 0; l < 8; ++l) c[std::size_t(l)] = s.points[static_cast<std::size_t>(el[std::size_t(l)])];
    const S E = S(modulus_of(e));
    sinew::detail::require_lazy(std::isfinite(double(E)) && E > 0 && geometry::hex_volume<S>(c.data()) > 0, [&] {
      return "skin '" + s.name + "': element " + std::to_string(e) +
             " needs a modulus > 0 Pa and a volume > 0 at rest for its material";
    });
    const S kh = ShapeMatchingSkin<S>::material_constants(c.data(), E).hourglass;
    s.modulus.push_back(E);
    s.damping.push_back(S(2) * m.damping_ratio * std::sqrt(kh * s.mass[static_cast<std::size_t>(el[0])]));
  }
}
/// The same, every element of the material's modulus.
template <class S>
void apply_material(SkinSpec<S>& s, const SkinMaterial<S>& m) {
  apply_material(s, m, [&](index) { return m.modulus; });
}

/// A box lattice (box_lattice's numbering) of the material `m`: nx * ny * nz points at spacing h.
template <class S>
SkinSpec<S> box_lattice(int nx, int ny, int nz, S h, const SkinMaterial<S>& m,
                        const Eigen::Matrix<S, 3, 1>& lo = Eigen::Matrix<S, 3, 1>::Zero()) {
  SkinSpec<S> s = box_lattice<S>(nx, ny, nz, h, S(0), S(0), S(0), lo);
  apply_material(s, m);
  return s;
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
