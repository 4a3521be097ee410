// ClosestPointProjection: the paper's collision rule. A fat point found inside a muscle is moved
// to the closest point of that muscle's surface; muscle axis points and fat points are kept out
// of the bones' capsules the same way.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "sinew/collide/concept.hpp"
#include "sinew/core/view.hpp"
#include "sinew/geometry/closest.hpp"
#include "sinew/skeleton/skeleton.hpp"

namespace sinew {

namespace detail {

template <class T, class = void>
struct has_surface : std::false_type {};
template <class T>
struct has_surface<T, std::void_t<decltype(std::declval<const T&>().surface())>> : std::true_type {};

template <class T, class = void>
struct is_fat : std::false_type {};
template <class T>
struct is_fat<T, std::enable_if_t<T::collides_with_muscles>> : std::true_type {};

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
};

/// A bone capsule in world coordinates with the bone's pose (for its surface velocity).
template <class S>
struct CapsuleView {
  Eigen::Matrix<S, 3, 1> a, b;
  S radius;
  const Pose<S>* pose;
};

}  // namespace detail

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

/// The paper's rule (DESIGN.md section 1, item 6): after each step, every fat point inside a
/// muscle's closed surface moves to the closest point of that surface, pushed `offset` [m]
/// beyond it; its velocity relative to the surface loses its inward normal part (an inelastic
/// contact that keeps the tangential motion). Muscle axis points and fat points inside a bone
/// capsule move out of it the same way (axis points by the capsule radius plus their muscle's
/// rest radius). A broad phase skips the muscles whose bounds a point is not in.
struct ClosestPointProjection {
  static constexpr bool active = true;
  double offset = 1e-6;  ///< distance beyond the surface a projected point is put [m]

  template <class Scene>
  void resolve(Scene& scene) const {
    using S = typename Scene::scalar;
    using vec3 = Eigen::Matrix<S, 3, 1>;
    // the bones' capsules at the new pose
    std::vector<detail::CapsuleView<S>> capsules;
    const auto& poses = scene.current_poses();
    for (index b = 0; b < scene.skeleton().bone_count(); ++b) {
      const BoneSpec<S>& bone = scene.skeleton().bone(b);
      if (bone.capsule_radius > 0)
        capsules.push_back(
            {poses[b].point(bone.capsule_a), poses[b].point(bone.capsule_b), bone.capsule_radius, &poses[b]});
    }
    // muscle axis points out of the bones, then the surfaces follow the moved axes
    std::vector<detail::MeshView<S>> meshes;
    scene.visit_tissues([&](auto& t, Points<S> x, Points<S> v) {
      if constexpr (detail::has_surface<std::decay_t<decltype(t)>>::value) {
        const S* inv = t.inverse_mass().data();
        bool moved = false;
        for (index m = 0; m < t.muscle_count(); ++m) {
          const S clearance = t.rest_radius(m);
          for (index i = t.first_point(m); i <= t.first_point(m) + t.muscle(m).segments; ++i)
            if (inv[i] != 0)
              for (const auto& c : capsules) moved = project_out_of_capsule(c, c.radius + clearance, x, v, i) || moved;
        }
        // the scene rebuilt the surfaces after the step; again only if an axis point moved
        if (moved) t.after_step(poses.data(), Points<const S>(x));
        if (const auto* surf = t.surface()) {
          for (index m = 0; m < surf->muscle_count(); ++m) {
            const index f = surf->chain(m).first, n = surf->chain(m).segments + 1;
            detail::MeshView<S> mv{surf->vertices(),
                                   surf->triangles().data(),
                                   surf->first_triangle(m),
                                   surf->first_triangle(m + 1),
                                   vec3::Constant(S(1e30)),
                                   vec3::Constant(S(-1e30)),
                                   Points<const S>(x).sub(f, n),
                                   Points<const S>(v).sub(f, n)};
            for (index k = surf->first_vertex(m); k < surf->first_vertex(m + 1); ++k) {
              mv.lo = mv.lo.cwiseMin(surf->vertices().get(k));
              mv.hi = mv.hi.cwiseMax(surf->vertices().get(k));
            }
            const index K = surf->ring_vertices(m), v0 = surf->first_vertex(m);
            for (index r = 0; r + 1 < n; ++r) {
              vec3 lo = vec3::Constant(S(1e30)), hi = vec3::Constant(S(-1e30));
              for (index k = v0 + r * K; k < v0 + (r + 2) * K; ++k) {
                lo = lo.cwiseMin(surf->vertices().get(k));
                hi = hi.cwiseMax(surf->vertices().get(k));
              }
              mv.slabs.push_back({lo, hi});
            }
            meshes.push_back(mv);
          }
        }
      }
    });
    // fat points out of the muscles and the bones
    scene.visit_tissues([&](auto& t, Points<S> x, Points<S> v) {
      if constexpr (detail::is_fat<std::decay_t<decltype(t)>>::value) {
        const S* inv = t.inverse_mass().data();
        for (index i = 0; i < x.size; ++i) {
          if (inv[i] == 0) continue;
          // a point pushed out of one muscle may land in an overlapping one: a few passes
          for (int pass = 0; pass < 4 && project_out_of_meshes(meshes, x, v, i); ++pass) {
          }
          for (const auto& c : capsules) project_out_of_capsule(c, c.radius, x, v, i);
        }
      }
    });
  }

 private:
  /// Whether p lies inside mesh: in its bounds, in one of its slabs, and of winding number 1.
  template <class S>
  static bool inside(const detail::MeshView<S>& mesh, const Eigen::Matrix<S, 3, 1>& p) {
    auto in = [&](const Eigen::Matrix<S, 3, 1>& lo, const Eigen::Matrix<S, 3, 1>& hi) {
      return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
    };
    if (!in(mesh.lo, mesh.hi)) return false;
    if (std::none_of(mesh.slabs.begin(), mesh.slabs.end(), [&](const auto& b) { return in(b.first, b.second); }))
      return false;
    return winding_number(p, mesh.vertices, mesh.triangles, mesh.first_triangle, mesh.last_triangle) >= S(0.5);
  }

  /// Closest point to p on the surface of mesh, and the outward normal of its triangle.
  template <class S>
  static std::pair<Eigen::Matrix<S, 3, 1>, Eigen::Matrix<S, 3, 1>> closest_on_mesh(const detail::MeshView<S>& mesh,
                                                                                   const Eigen::Matrix<S, 3, 1>& p) {
    S best = S(1e30);
    Eigen::Matrix<S, 3, 1> c = p, n = Eigen::Matrix<S, 3, 1>::Zero();
    for (index t = mesh.first_triangle; t < mesh.last_triangle; ++t) {
      const auto& tri = mesh.triangles[t];
      const Eigen::Matrix<S, 3, 1> a = mesh.vertices.get(tri[0]), b = mesh.vertices.get(tri[1]),
                                   d = mesh.vertices.get(tri[2]);
      const Eigen::Matrix<S, 3, 1> q = geometry::closest_on_triangle<S>(p, a, b, d);
      const S dist = (q - p).squaredNorm();
      if (dist < best) best = dist, c = q, n = (b - a).cross(d - a);
    }
    return {c, n.normalized()};
  }

  /// A point inside one or more muscles moves to the nearest point of the surface of their
  /// union: the nearest of each containing muscle's closest points that no other muscle
  /// contains (muscles may overlap, and a point pushed out of one must not land in another).
  template <class S>
  bool project_out_of_meshes(const std::vector<detail::MeshView<S>>& meshes, Points<S> x, Points<S> v, index i) const {
    using vec3 = Eigen::Matrix<S, 3, 1>;
    const vec3 p = x.get(i);
    bool any = false;
    for (const auto& mesh : meshes) any = any || inside(mesh, p);
    if (!any) return false;
    // the best candidate outside every other muscle, else the best of all
    struct Candidate {
      S depth = S(1e30);
      vec3 target, normal;
      const detail::MeshView<S>* owner = nullptr;
    } free_best, any_best;
    for (const auto& mesh : meshes) {
      if (!inside(mesh, p)) continue;
      // the face normal, not (c - p) / depth, which has no direction for a point on the surface
      const auto [c, n] = closest_on_mesh(mesh, p);
      const S depth = (c - p).norm();
      const vec3 out = c + n * S(offset);
      bool free = true;
      for (const auto& other : meshes) free = free && (&other == &mesh || !inside(other, out));
      if (depth < any_best.depth) any_best = {depth, out, n, &mesh};
      if (free && depth < free_best.depth) free_best = {depth, out, n, &mesh};
    }
    const Candidate& chosen = free_best.owner != nullptr ? free_best : any_best;
    const detail::MeshView<S>* owner = chosen.owner;
    const vec3 target = chosen.target, normal = chosen.normal;
    if (owner == nullptr || (chosen.target - p).norm() == 0) return false;
    // the surface moves with its axis: take the nearest axis point's velocity
    index near = 0;
    S nd = S(1e30);
    for (index k = 0; k < owner->axis.size; ++k) {
      const S d = (owner->axis.get(k) - target).squaredNorm();
      if (d < nd) nd = d, near = k;
    }
    place(x, v, i, target, normal, owner->axis_velocity.get(near));
    return true;
  }

  /// Moves point i out of the capsule to `clearance` from its axis; returns whether it moved.
  template <class S>
  bool project_out_of_capsule(const detail::CapsuleView<S>& cap, S clearance, Points<S> x, Points<S> v, index i) const {
    using vec3 = Eigen::Matrix<S, 3, 1>;
    const vec3 p = x.get(i);
    const vec3 c = geometry::closest_on_segment<S>(p, cap.a, cap.b);
    const vec3 d = p - c;
    const S dist = d.norm();
    if (dist >= clearance) return false;
    // on the capsule's axis any direction normal to it is closest: take one
    const vec3 n = dist > 0 ? vec3(d / dist) : vec3((cap.b - cap.a).unitOrthogonal());
    const vec3 target = c + n * (clearance + S(offset));
    place(x, v, i, target, n, cap.pose->point_velocity(target));
    return true;
  }

  /// Moves point i to `target` and removes the inward part of its velocity relative to `vs`.
  template <class S>
  static void place(Points<S> x, Points<S> v, index i, const Eigen::Matrix<S, 3, 1>& target,
                    const Eigen::Matrix<S, 3, 1>& n, const Eigen::Matrix<S, 3, 1>& vs) {
    x.set(i, target);
    const Eigen::Matrix<S, 3, 1> vi = v.get(i);
    const S vn = (vi - vs).dot(n);
    if (vn < 0) v.set(i, Eigen::Matrix<S, 3, 1>(vi - vn * n));
  }
};

}  // namespace sinew
