// The lattice that bench_bullet compares with Bullet's soft body and skin_steps counts under
// callgrind: an n x n x n box of points 1 cm apart (1 g each), its bottom layer attached to the
// ground, sagging under gravity; one ShapeMatchingSkin element per cell (k_e = 1000 N/m, damping
// ratio 0.1, one warm-started rotation iteration an evaluation), semi-implicit Euler, no collision.
#pragma once

#include <limits>
#include <memory>

#include <sinew/sinew.hpp>

namespace sinew::bench::peer {

inline constexpr double h = 0.01, k_e = 1000, point_mass = 1e-3;

/// The lattice: box_lattice with its bottom layer (z = 0) attached to the ground; `grid` false
/// keeps ShapeMatchingSkin's general kernels for it (per-slot indices), true its grid kernels.
template <class S>
inline sinew::SkinSpec<S> lattice(int n, bool grid = true) {
  sinew::SkinSpec<S> s = sinew::model::box_lattice<S>(n, n, n, S(h), S(k_e), S(0), S(point_mass));
  s.grid_kernels = grid;
  sinew::model::damping_from_ratio(s, S(0.1));
  for (sinew::index i = 0; i < sinew::index(s.points.size()); ++i)
    if (s.points[std::size_t(i)].z() == 0) s.attached.push_back({0, i});
  s.iterations = 1;
  return s;
}

template <class S, class Exec = sinew::Serial>
using SkinScene = sinew::Scene<sinew::SemiImplicitEuler, sinew::NoCollision, Exec, sinew::ShapeMatchingSkin<S>>;

/// The scene on the lattice, stepping under `exec` (Serial, or OpenMP with its threads), under
/// gravity g [m/s^2] (z down by default).
template <class S, class Exec = sinew::Serial>
inline std::unique_ptr<SkinScene<S, Exec>> sinew_scene(int n, double dt, bool grid = true, const Exec& exec = {},
                                                       const Eigen::Vector3d& g = {0, 0, -9.81}) {
  sinew::SceneOptions<S> o;
  o.dt = S(dt);
  o.gravity = g.cast<S>();
  o.check_interval = std::numeric_limits<sinew::index>::max();  // no check within the timed steps
  sinew::Skeleton<S> ground(sinew::BoneSpec<S>{"ground"});
  return std::make_unique<SkinScene<S, Exec>>(ground, o, sinew::ShapeMatchingSkin<S>(lattice<S>(n, grid)),
                                              sinew::SemiImplicitEuler{}, sinew::NoCollision{}, exec);
}

/// The dt the comparison runs at: sinew's suggest_dt for the lattice (the same for every n).
inline double common_dt() {
  static const double dt = [] {
    auto scene = sinew_scene<double>(4, 1e-4);
    return double(sinew::suggest_dt(*scene));
  }();
  return dt;
}

}  // namespace sinew::bench::peer
