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
        for (index m = 0; m < t.muscle_count(); ++m) {
          const S clearance = t.rest_radius(m);
          for (index i = t.first_point(m); i <= t.first_point(m) + t.muscle(m).segments; ++i)
            if (inv[i] != 0)
              for (const auto& c : capsules) project_out_of_capsule(c, c.radius + clearance, x, v, i);
        }
        t.after_step(poses.data(), Points<const S>(x));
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
          for (const auto& mesh : meshes) project_out_of_mesh(mesh, x, v, i);
          for (const auto& c : capsules) project_out_of_capsule(c, c.radius, x, v, i);
        }
      }
    });
  }

 private:
  template <class S>
  void project_out_of_mesh(const detail::MeshView<S>& mesh, Points<S> x, Points<S> v, index i) const {
    using vec3 = Eigen::Matrix<S, 3, 1>;
    const vec3 p = x.get(i);
    // broad phase: the mesh's bounds; narrow phase: the winding number
    if ((p.array() < mesh.lo.array()).any() || (p.array() > mesh.hi.array()).any()) return;
    if (winding_number(p, mesh.vertices, mesh.triangles, mesh.first_triangle, mesh.last_triangle) < S(0.5)) return;
    S best = S(1e30);
    vec3 c = p;
    for (index t = mesh.first_triangle; t < mesh.last_triangle; ++t) {
      const auto& tri = mesh.triangles[t];
      const vec3 q = geometry::closest_on_triangle<S>(p, mesh.vertices.get(tri[0]), mesh.vertices.get(tri[1]),
                                                      mesh.vertices.get(tri[2]));
      const S d = (q - p).squaredNorm();
      if (d < best) best = d, c = q;
    }
    const S depth = std::sqrt(best);
    if (depth <= 0) return;
    const vec3 n = (c - p) / depth;  // outward: p is inside
    // the surface moves with its axis: take the nearest axis point's velocity
    index near = 0;
    S nd = S(1e30);
    for (index k = 0; k < mesh.axis.size; ++k) {
      const S d = (mesh.axis.get(k) - c).squaredNorm();
      if (d < nd) nd = d, near = k;
    }
    place(x, v, i, vec3(c + n * S(offset)), n, mesh.axis_velocity.get(near));
  }

  template <class S>
  void project_out_of_capsule(const detail::CapsuleView<S>& cap, S clearance, Points<S> x, Points<S> v, index i) const {
    using vec3 = Eigen::Matrix<S, 3, 1>;
    const vec3 p = x.get(i);
    const vec3 c = geometry::closest_on_segment<S>(p, cap.a, cap.b);
    const vec3 d = p - c;
    const S dist = d.norm();
    if (dist >= clearance) return;
    // on the capsule's axis any direction normal to it is closest: take one
    const vec3 n = dist > 0 ? vec3(d / dist) : vec3((cap.b - cap.a).unitOrthogonal());
    const vec3 target = c + n * (clearance + S(offset));
    place(x, v, i, target, n, cap.pose->point_velocity(target));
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
