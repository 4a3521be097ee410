// What the collision rules share: the bones' capsules and the muscles' closed surfaces at the
// end of a step, the inside test, closest points, and the projection of a point out of them.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "sinew/core/view.hpp"
#include "sinew/geometry/closest.hpp"
#include "sinew/skeleton/skeleton.hpp"

namespace sinew {

/// Winding number of point p with respect to triangles [first, last) of a closed outward mesh:
/// about 1 inside, 0 outside.
template <class S>
S winding_number(const Eigen::Matrix<S, 3, 1>& p, Points<const S> v, const std::array<index, 3>* tris, index first,
                 index last) {
  S w = 0;
  for (index t = first; t < last; ++t)
    w += geometry::solid_angle_fraction<S>(p, v.get(tris[t][0]), v.get(tris[t][1]), v.get(tris[t][2]));
  return w;
}

namespace detail {

template <class T, class = void>
struct has_surface : std::false_type {};
template <class T>
struct has_surface<T, std::void_t<decltype(std::declval<const T&>().surface())>> : std::true_type {};

template <class T, class = void>
struct is_fat : std::false_type {};
template <class T>
struct is_fat<T, std::enable_if_t<T::collides_with_muscles>> : std::true_type {};

template <class T, class = void>
struct has_update_surface : std::false_type {};
template <class T>
struct has_update_surface<T, std::void_t<decltype(&T::update_surface)>> : std::true_type {};

/// Muscle m's surface of tissue t follows its axis x: through t.update_surface where the tissue
/// has it, else t.after_step (every surface).
template <class T, class S>
void update_surface(T& t, index m, const Pose<S>* poses, Points<const S> x) {
  if constexpr (has_update_surface<T>::value)
    t.update_surface(m, poses, x);
  else
    t.after_step(poses, x);
}

/// A closed triangle mesh with its bounds, and the velocity of the axis it surrounds.
template <class S>
struct MeshView {
  Points<const S> vertices;
  const std::array<index, 3>* triangles;
  index first_triangle, last_triangle;
  Eigen::Matrix<S, 3, 1> lo, hi;
  Points<const S> axis, axis_velocity;  ///< the muscle's axis points (for the surface velocity)
  /// Bounds of each slab between two neighbouring rings: a point in none of them is outside.
  std::vector<std::pair<Eigen::Matrix<S, 3, 1>, Eigen::Matrix<S, 3, 1>>> slabs;
  /// Each slab's squared radius about its axis segment (axis points r, r + 1): the capsule of
  /// that radius holds every vertex of the slab's closed surface, so, being convex, the slab.
  std::vector<S> slab_radius2{};
  index first_vertex = 0, last_vertex = 0;  ///< this muscle's vertices in `vertices`
  index first_axis_point = 0;               ///< its axis points in its tissue's state
  index ring_vertices = 0;

  /// The axis point nearest to p (its index in `axis`).
  index nearest_axis_point(const Eigen::Matrix<S, 3, 1>& p) const {
    index near = 0;
    S nd = S(1e30);
    for (index k = 0; k < axis.size; ++k) {
      const S d = (axis.get(k) - p).squaredNorm();
      if (d < nd) nd = d, near = k;
    }
    return near;
  }
  /// The velocity of the surface near p: that of the nearest axis point.
  Eigen::Matrix<S, 3, 1> velocity_near(const Eigen::Matrix<S, 3, 1>& p) const {
    return axis_velocity.get(nearest_axis_point(p));
  }
};

/// A bone capsule in world coordinates with the bone's pose (for its surface velocity).
template <class S>
struct CapsuleView {
  Eigen::Matrix<S, 3, 1> a, b;
  S radius;
  const Pose<S>* pose;
};

/// The bones' capsules at the scene's current poses.
template <class Scene>
std::vector<CapsuleView<typename Scene::scalar>> bone_capsules(const Scene& scene) {
  using S = typename Scene::scalar;
  std::vector<CapsuleView<S>> capsules;
  const auto& poses = scene.current_poses();
  for (index b = 0; b < scene.skeleton().bone_count(); ++b) {
    const BoneSpec<S>& bone = scene.skeleton().bone(b);
    if (bone.capsule_radius > 0)
      capsules.push_back(
          {poses[b].point(bone.capsule_a), poses[b].point(bone.capsule_b), bone.capsule_radius, &poses[b]});
  }
  return capsules;
}

/// Appends the closed surfaces of a muscle tissue `t` (axis positions x, velocities v) to meshes.
template <class T, class S>
void append_meshes(const T& t, Points<const S> x, Points<const S> v, std::vector<MeshView<S>>& meshes) {
  using vec3 = Eigen::Matrix<S, 3, 1>;
  const auto* surf = t.surface();
  if (surf == nullptr) return;
  for (index m = 0; m < surf->muscle_count(); ++m) {
    const index f = surf->chain(m).first, n = surf->chain(m).segments + 1;
    MeshView<S> mv{surf->vertices(),
                   surf->triangles().data(),
                   surf->first_triangle(m),
                   surf->first_triangle(m + 1),
                   vec3::Constant(S(1e30)),
                   vec3::Constant(S(-1e30)),
                   x.sub(f, n),
                   v.sub(f, n),
                   {}};
    mv.first_vertex = surf->first_vertex(m);
    mv.last_vertex = surf->first_vertex(m + 1);
    mv.first_axis_point = f;
    mv.ring_vertices = surf->ring_vertices(m);
    for (index k = mv.first_vertex; k < mv.last_vertex; ++k) {
      mv.lo = mv.lo.cwiseMin(surf->vertices().get(k));
      mv.hi = mv.hi.cwiseMax(surf->vertices().get(k));
    }
    const index K = mv.ring_vertices, v0 = mv.first_vertex;
    // each ring's radius about its axis point: a slab's vertices lie within the larger of its two
    // rings' radii of its axis segment
    std::vector<S> ring_r2(static_cast<std::size_t>(n), S(0));
    for (index r = 0; r < n; ++r)
      for (index k = v0 + r * K; k < v0 + (r + 1) * K; ++k)
        ring_r2[std::size_t(r)] =
            std::max(ring_r2[std::size_t(r)], (surf->vertices().get(k) - x.get(f + r)).squaredNorm());
    for (index r = 0; r + 1 < n; ++r) {
      // the slab's closed surface: its side and the two ring fans around its axis points
      vec3 lo = x.get(f + r).cwiseMin(x.get(f + r + 1)), hi = x.get(f + r).cwiseMax(x.get(f + r + 1));
      for (index k = v0 + r * K; k < v0 + (r + 2) * K; ++k) {
        lo = lo.cwiseMin(surf->vertices().get(k));
        hi = hi.cwiseMax(surf->vertices().get(k));
      }
      mv.slabs.push_back({lo, hi});
      mv.slab_radius2.push_back(std::max(ring_r2[std::size_t(r)], ring_r2[std::size_t(r + 1)]));
    }
    meshes.push_back(std::move(mv));
  }
}

/// Winding number of p with respect to slab r of a muscle surface (the closed surface of its
/// side between rings r and r + 1 and the fans of those rings around their axis points). The
/// fans of neighbouring slabs cancel, so the slabs' numbers sum to the whole surface's; a slab's
/// number is 0 outside its bounds. The side triangles are the mesh's (MuscleSurface's order:
/// 2 K per segment, ring by ring).
template <class S>
S slab_winding_number(const MeshView<S>& mesh, index r, const Eigen::Matrix<S, 3, 1>& p) {
  using vec3 = Eigen::Matrix<S, 3, 1>;
  const index K = mesh.ring_vertices, first = mesh.first_vertex + r * K;
  // each of the slab's 2 K + 2 points once, from p, with its length: local 0..K-1 ring r,
  // K..2K-1 ring r + 1, 2K and 2K+1 the axis points
  constexpr index small = 64;
  vec3 d_small[small + 2];
  S l_small[small + 2];
  std::vector<vec3> d_big;
  std::vector<S> l_big;
  vec3* d = d_small;
  S* l = l_small;
  if (2 * K > small) {
    d_big.resize(std::size_t(2 * K + 2)), l_big.resize(std::size_t(2 * K + 2));
    d = d_big.data(), l = l_big.data();
  }
  for (index j = 0; j < 2 * K; ++j) d[j] = mesh.vertices.get(first + j) - p;
  d[2 * K] = mesh.axis.get(r) - p, d[2 * K + 1] = mesh.axis.get(r + 1) - p;
  for (index j = 0; j < 2 * K + 2; ++j) l[j] = detail::sqrt_hd(d[j].squaredNorm());
  auto omega = [&](index i, index j, index k) {
    const vec3 &x = d[i], &y = d[j], &z = d[k];
    const S num = x.dot(y.cross(z));
    const S den = l[i] * l[j] * l[k] + x.dot(y) * l[k] + y.dot(z) * l[i] + z.dot(x) * l[j];
    return geometry::atan2_approx(num, den);
  };
  S w = 0;
  // the side: the mesh's own triangles (MuscleSurface's order, 2 K per segment), then the fans:
  // ring r closes the slab facing back (as the surface's first cap), ring r + 1 facing on
  for (index t = mesh.first_triangle + 2 * K * r; t < mesh.first_triangle + 2 * K * (r + 1); ++t) {
    const auto& tri = mesh.triangles[t];
    w += omega(tri[0] - first, tri[1] - first, tri[2] - first);
  }
  for (index k = 0; k < K; ++k) {
    const index a = k, b = (k + 1) % K;
    w += omega(2 * K, b, a);
    w += omega(2 * K + 1, a + K, b + K);
  }
  return w / S(2 * M_PI);  // each atan2 is half its triangle's solid angle
}

/// Whether p lies inside mesh: the sum of the winding numbers of the slabs whose box and capsule
/// hold p (equal to the whole surface's winding number) is at least 1/2.
template <class S>
bool inside(const MeshView<S>& mesh, const Eigen::Matrix<S, 3, 1>& p) {
  auto in = [&](const Eigen::Matrix<S, 3, 1>& lo, const Eigen::Matrix<S, 3, 1>& hi) {
    return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
  };
  if (!in(mesh.lo, mesh.hi)) return false;
  S w = 0;
  for (std::size_t r = 0; r < mesh.slabs.size(); ++r) {
    if (!in(mesh.slabs[r].first, mesh.slabs[r].second)) continue;
    const auto ri = static_cast<index>(r);
    if ((p - geometry::closest_on_segment<S>(p, mesh.axis.get(ri), mesh.axis.get(ri + 1))).squaredNorm() >
        mesh.slab_radius2[r])
      continue;
    w += slab_winding_number(mesh, ri, p);
  }
  return w >= S(0.5);
}

/// Closest point to p on the surface of mesh, and the outward normal of its triangle. The slabs
/// are visited nearest box first; a slab whose box lies farther than the best point so far holds
/// no nearer triangle (its side, and for the end slabs their caps, lie in its box).
template <class S>
std::pair<Eigen::Matrix<S, 3, 1>, Eigen::Matrix<S, 3, 1>> closest_on_mesh(const MeshView<S>& mesh,
                                                                          const Eigen::Matrix<S, 3, 1>& p) {
  using vec3 = Eigen::Matrix<S, 3, 1>;
  S best = S(1e30);
  vec3 c = p, n = vec3::Zero();
  auto visit = [&](index t) {
    const auto& tri = mesh.triangles[t];
    const vec3 a = mesh.vertices.get(tri[0]), b = mesh.vertices.get(tri[1]), d = mesh.vertices.get(tri[2]);
    const vec3 q = geometry::closest_on_triangle<S>(p, a, b, d);
    const S dist = (q - p).squaredNorm();
    if (dist < best) best = dist, c = q, n = (b - a).cross(d - a);
  };
  const index slabs = static_cast<index>(mesh.slabs.size()), K = mesh.ring_vertices;
  if (slabs == 0 || mesh.last_triangle - mesh.first_triangle != 2 * K * (slabs + 1)) {
    for (index t = mesh.first_triangle; t < mesh.last_triangle; ++t) visit(t);
    return {c, n.normalized()};
  }
  std::vector<std::pair<S, index>> order;
  for (index r = 0; r < slabs; ++r) {
    const auto& [lo, hi] = mesh.slabs[std::size_t(r)];
    order.push_back({(p.cwiseMax(lo).cwiseMin(hi) - p).squaredNorm(), r});
  }
  std::sort(order.begin(), order.end());
  const index caps = mesh.first_triangle + 2 * K * slabs;  // then cap 0 and cap 1 alternate
  for (const auto& [box, r] : order) {
    if (box >= best) break;
    for (index t = mesh.first_triangle + 2 * K * r; t < mesh.first_triangle + 2 * K * (r + 1); ++t) visit(t);
    if (r == 0)
      for (index k = 0; k < K; ++k) visit(caps + 2 * k);
    if (r == slabs - 1)
      for (index k = 0; k < K; ++k) visit(caps + 2 * k + 1);
  }
  return {c, n.normalized()};
}

/// Removes the inward part (against n) of point i's velocity relative to a surface moving at vs.
template <class S>
void stop_inward(Points<S> v, index i, const Eigen::Matrix<S, 3, 1>& n, const Eigen::Matrix<S, 3, 1>& vs) {
  const Eigen::Matrix<S, 3, 1> vi = v.get(i);
  const S vn = (vi - vs).dot(n);
  if (vn < 0) v.set(i, Eigen::Matrix<S, 3, 1>(vi - vn * n));
}

/// Moves point i to `target` and removes the inward part of its velocity relative to `vs`.
template <class S>
void place(Points<S> x, Points<S> v, index i, const Eigen::Matrix<S, 3, 1>& target, const Eigen::Matrix<S, 3, 1>& n,
           const Eigen::Matrix<S, 3, 1>& vs) {
  x.set(i, target);
  stop_inward(v, i, n, vs);
}

/// A point inside one or more muscles moves to the nearest point of the surface of their
/// union, `offset` beyond it: the nearest of each containing muscle's closest points that no
/// other muscle contains (muscles may overlap, and a point pushed out of one must not land in
/// another). Returns the muscle it left, or nullptr where it was in none.
template <class S>
const MeshView<S>* project_out_of_meshes(const std::vector<MeshView<S>>& meshes, S offset, Points<S> x, Points<S> v,
                                         index i) {
  using vec3 = Eigen::Matrix<S, 3, 1>;
  const vec3 p = x.get(i);
  // the best candidate outside every other muscle, else the best of all (no candidate: p is in
  // no muscle)
  struct Candidate {
    S depth = S(1e30);
    vec3 target, normal;
    const MeshView<S>* owner = nullptr;
  } free_best, any_best;
  for (const auto& mesh : meshes) {
    if (!inside(mesh, p)) continue;
    // the face normal, not (c - p) / depth, which has no direction for a point on the surface
    const auto [c, n] = closest_on_mesh(mesh, p);
    const S depth = (c - p).norm();
    const vec3 out = c + n * offset;
    bool free = true;
    for (const auto& other : meshes) free = free && (&other == &mesh || !inside(other, out));
    if (depth < any_best.depth) any_best = {depth, out, n, &mesh};
    if (free && depth < free_best.depth) free_best = {depth, out, n, &mesh};
  }
  const Candidate& chosen = free_best.owner != nullptr ? free_best : any_best;
  if (chosen.owner == nullptr || (chosen.target - p).norm() == 0) return nullptr;
  place(x, v, i, chosen.target, chosen.normal, chosen.owner->velocity_near(chosen.target));
  return chosen.owner;
}

/// Moves point i out of the capsule to `clearance` (+ offset) from its axis; returns whether
/// it moved.
template <class S>
bool project_out_of_capsule(const CapsuleView<S>& cap, S clearance, S offset, Points<S> x, Points<S> v, index i) {
  using vec3 = Eigen::Matrix<S, 3, 1>;
  const vec3 p = x.get(i);
  // outside the capsule's box: outside the capsule
  if (((p.array() < cap.a.array().min(cap.b.array()) - clearance) ||
       (p.array() > cap.a.array().max(cap.b.array()) + clearance))
          .any())
    return false;
  const vec3 c = geometry::closest_on_segment<S>(p, cap.a, cap.b);
  const vec3 d = p - c;
  const S dist = d.norm();
  if (dist >= clearance) return false;
  // on the capsule's axis any direction normal to it is closest: take one
  const vec3 n = dist > 0 ? vec3(d / dist) : vec3((cap.b - cap.a).unitOrthogonal());
  const vec3 target = c + n * (clearance + offset);
  place(x, v, i, target, n, cap.pose->point_velocity(target));
  return true;
}

/// A lower bound on the distance from p to every bone capsule (<= 0 where p may be in one): the
/// distance to the capsule's axis less its radius.
template <class S>
S capsule_bound(const std::vector<CapsuleView<S>>& capsules, const Eigen::Matrix<S, 3, 1>& p) {
  S bound = S(1e30);
  for (const auto& c : capsules)
    bound = std::min(bound, (p - geometry::closest_on_segment<S>(p, c.a, c.b)).norm() - c.radius);
  return bound;
}

/// A lower bound on the distance from p to every muscle of `meshes` (0 where p is in one). Per
/// muscle: the least, over its slabs, of the larger of p's distances to the slab's box and to
/// its capsule (both hold the slab); where that does not separate p from the muscle, the exact
/// distance: 0 inside, else the distance to the closest point of the surface.
template <class S>
S distance_bound(const std::vector<MeshView<S>>& meshes, const Eigen::Matrix<S, 3, 1>& p) {
  using vec3 = Eigen::Matrix<S, 3, 1>;
  auto box = [&](const vec3& lo, const vec3& hi) { return (p.cwiseMax(lo).cwiseMin(hi) - p).norm(); };
  S bound = S(1e30);
  for (const auto& mesh : meshes) {
    if (box(mesh.lo, mesh.hi) >= bound) continue;
    S b = S(1e30);
    for (std::size_t r = 0; r < mesh.slabs.size(); ++r) {
      const S in_box = box(mesh.slabs[r].first, mesh.slabs[r].second);
      if (in_box >= b) continue;
      const auto ri = static_cast<index>(r);
      const S in_capsule = (p - geometry::closest_on_segment<S>(p, mesh.axis.get(ri), mesh.axis.get(ri + 1))).norm() -
                           std::sqrt(mesh.slab_radius2[r]);
      b = std::min(b, std::max(in_box, in_capsule));
    }
    if (b <= S(0)) b = inside(mesh, p) ? S(0) : (closest_on_mesh(mesh, p).first - p).norm();
    bound = std::min(bound, b);
  }
  return bound;
}

/// Fat point i out of the muscles and the bones: passes of both projections until neither moves
/// it (a point pushed out of one muscle may land in an overlapping one, or out of a bone into a
/// muscle), at most four; where a muscle overlaps a bone and the point is caught between them,
/// the last pass is out of the muscles. `outside(p)` may tell that p is surely in no muscle,
/// which skips the muscle tests there. Returns the last muscle it left, or nullptr.
template <class S, class Outside>
const MeshView<S>* fat_out(const std::vector<MeshView<S>>& meshes, const std::vector<CapsuleView<S>>& capsules,
                           S offset, Points<S> x, Points<S> v, index i, const Outside& outside) {
  auto out_of_meshes = [&]() -> const MeshView<S>* {
    return outside(x.get(i)) ? nullptr : project_out_of_meshes(meshes, offset, x, v, i);
  };
  const MeshView<S>* owner = nullptr;
  for (int pass = 0; pass < 4; ++pass) {
    const MeshView<S>* left = out_of_meshes();
    if (left != nullptr) owner = left;
    bool moved = left != nullptr;
    for (const auto& c : capsules) moved = project_out_of_capsule(c, c.radius, offset, x, v, i) || moved;
    if (!moved) return owner;
  }
  for (int pass = 0; pass < 4; ++pass) {
    const MeshView<S>* left = out_of_meshes();
    if (left == nullptr) break;
    owner = left;
  }
  return owner;
}

/// fat_out with every muscle tested.
template <class S>
const MeshView<S>* fat_out(const std::vector<MeshView<S>>& meshes, const std::vector<CapsuleView<S>>& capsules,
                           S offset, Points<S> x, Points<S> v, index i) {
  return fat_out(meshes, capsules, offset, x, v, i, [](const Eigen::Matrix<S, 3, 1>&) { return false; });
}

}  // namespace detail
}  // namespace sinew
