// ClosestPointProjection: the paper's collision rule. A fat point found inside a muscle is moved
// to the closest point of that muscle's surface; muscle axis points and fat points are kept out
// of the bones' capsules the same way.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <type_traits>
#include <vector>

#include "sinew/collide/common.hpp"
#include "sinew/collide/concept.hpp"
#include "sinew/core/view.hpp"

namespace sinew {

namespace detail {

/// The axis points [first, last] of one muscle out of the bones' capsules, to each capsule's
/// radius plus `clearance` (the muscle's rest radius); returns whether any moved.
SINEW_HD_TEMPLATE
template <class Capsules, class S>
SINEW_HD bool axis_out_of_capsules(const Capsules& capsules, S clearance, S offset, Points<S> x, Points<S> v,
                                   const S* inv, index first, index last) {
  bool moved = false;
  for (index i = first; i <= last; ++i)
    if (inv[i] != 0)
      for (const auto& c : capsules) moved = project_out_of_capsule(c, c.radius + clearance, offset, x, v, i) || moved;
  return moved;
}

/// Whether fat point i at p is surely in no muscle: its distance bound to the muscles, less how
/// far they and it moved since it was taken, is positive.
template <class S>
struct SurelyOutsideMuscles {
  const S* bound;  ///< 2 per point, or null: no bounds kept
  Points<S> at;
  S muscle_drift;
  index i;
  SINEW_HD bool operator()(const Eigen::Matrix<S, 3, 1>& p) const {
    return bound != nullptr && bound[2 * i] - muscle_drift - (p - at.get(i)).norm() > 0;
  }
};

/// ClosestPointProjection's pass over the fat points of one tissue, a kernel over its points:
/// fresh distance bounds where asked, the exact skip, then fat_out. Mesh and Capsule: MeshView and
/// CapsuleView on the host, FlatMesh and FlatCapsule on a device.
template <class Mesh, class Capsule, class S>
struct FatProjection {
  Span<const Mesh> meshes;
  Span<const Capsule> capsules;
  S offset;
  Points<S> x, v;
  const S* inv;
  S* bound;        ///< 2 per point (to the muscles; to the muscles and bones), or null: no bounds kept
  Points<S> at;    ///< where each point's bounds were taken
  bool fresh;      ///< take the bounds anew
  const S* drift;  ///< the largest move since the bounds: of a muscle, of anything
  SINEW_HD_TEMPLATE SINEW_HD void operator()(index i) const {
    if (inv[i] == 0) return;
    if (bound != nullptr && fresh) {
      bound[2 * i] = distance_bound(meshes, x.get(i));
      bound[2 * i + 1] = min_hd(bound[2 * i], capsule_bound(capsules, x.get(i)));
      at.set(i, x.get(i));
    }
    // outside every muscle and bone for sure while bound - drift - |p - at| > 0
    if (bound != nullptr && bound[2 * i + 1] - drift[1] - (x.get(i) - at.get(i)).norm() > 0) return;
    fat_out(meshes, capsules, offset, x, v, i, SurelyOutsideMuscles<S>{bound, at, drift[0], i});
  }
};

}  // namespace detail

/// The paper's rule (DESIGN.md section 1, item 6): after each step, every fat point inside a
/// muscle's closed surface moves to the closest point of that surface, pushed `offset` [m]
/// beyond it; its velocity relative to the surface loses its inward normal part (an inelastic
/// contact that keeps the tangential motion). Muscle axis points and fat points inside a bone
/// capsule move out of it the same way (axis points by the capsule radius plus their muscle's
/// rest radius). A broad phase skips the muscles whose bounds a point is not in.
struct ClosestPointProjection {
  static constexpr bool active = true;
  double offset = 1e-6;  ///< distance beyond the surface a projected point is put [m]
  /// Steps a fat point's distance bound is reused before all bounds are taken anew (0: never
  /// reuse; every point is tested every step).
  int bound_steps = 16;

  /// Between steps: for each fat point a lower bound on its distance to every muscle and bone
  /// capsule, with the positions it was taken at. While the point has moved less than the bound
  /// minus the largest move of any muscle vertex, axis point or capsule end since, it is outside
  /// them all, and its tests are skipped (an exact skip, docs/model.md).
  template <class S>
  struct State {
    std::vector<S> bound;    ///< per fat point [m]; <= 0: none
    std::vector<S> at;       ///< fat positions the bounds were taken at (x, y, z blocks)
    std::vector<S> muscles;  ///< muscle vertices and axis points then, mesh by mesh, and capsule ends
    int age = -1;            ///< steps since the bounds were taken; < 0: not yet
    S drift = 0;             ///< the largest move of a muscle vertex, axis point or capsule end since [m]
    S muscle_drift = 0;      ///< the same for the muscles alone [m]
    // the step's lists of capsules and surfaces, kept so that a step allocates nothing (each
    // step sets them anew before it reads them)
    std::vector<detail::CapsuleView<S>> capsules;
    std::vector<detail::MeshView<S>> meshes;
  };

  template <class Scene>
  void begin_step(const Scene&, State<typename Scene::scalar>&) const {}

  /// The rule's part of a step: muscle axes out of the bones, the distance bounds renewed where
  /// they are old, then the fat points out of the muscles and the bones.
  template <class Scene>
  void resolve(Scene& scene, State<typename Scene::scalar>& st) const {
    using S = typename Scene::scalar;
    detail::bone_capsules(scene, st.capsules);
    axes_out_of_bones(scene, st);
    std::array<S, 2> drifts{};
    const bool fresh = renew_bounds(scene, st, drifts);
    fat_out_of_muscles_and_bones(scene, st, fresh, drifts);
  }

 private:
  /// Muscle axis points out of the bones' capsules, each surface following its moved axis; then
  /// every muscle surface listed into st.meshes.
  template <class Scene>
  void axes_out_of_bones(Scene& scene, State<typename Scene::scalar>& st) const {
    using S = typename Scene::scalar;
    const S off = S(offset);
    const auto& capsules = st.capsules;
    std::size_t mesh_count = 0;
    scene.visit_tissues([&](auto& t, Points<S> x, Points<S> v) {
      if constexpr (detail::has_surface<std::decay_t<decltype(t)>>::value) {
        const S* inv = t.inverse_mass().data();
        for (index m = 0; m < t.muscle_count(); ++m) {
          const bool moved = detail::axis_out_of_capsules(capsules, t.rest_radius(m), off, x, v, inv, t.first_point(m),
                                                          t.first_point(m) + t.muscle(m).segments);
          // the scene rebuilt the surfaces after the step; again where an axis point moved
          if (moved) detail::update_surface(t, m, scene.current_poses().data(), Points<const S>(x));
        }
        detail::list_meshes(t, Points<const S>(x), Points<const S>(v), st.meshes, mesh_count);
      }
    });
    st.meshes.erase(st.meshes.begin() + std::ptrdiff_t(mesh_count), st.meshes.end());
  }

  /// How far the muscles and bones moved since the fat's distance bounds were taken: the largest
  /// move of the muscles alone and of anything into `drifts`; new bounds (returns true) where they
  /// are bound_steps old, or the scene's sizes changed.
  template <class Scene>
  bool renew_bounds(Scene& scene, State<typename Scene::scalar>& st,
                    std::array<typename Scene::scalar, 2>& drifts) const {
    using S = typename Scene::scalar;
    using vec3 = Eigen::Matrix<S, 3, 1>;
    const auto& capsules = st.capsules;
    const auto& meshes = st.meshes;
    index fat_points = 0;
    scene.visit_tissues([&](auto& t, Points<S> x, Points<S>) {
      if constexpr (detail::is_fat<std::decay_t<decltype(t)>>::value) fat_points += x.size;
    });
    std::size_t moving = 6 * capsules.size();
    for (const auto& mesh : meshes) moving += std::size_t(3 * (mesh.last_vertex - mesh.first_vertex + mesh.axis.size));
    const bool use = bound_steps > 0;
    const bool fresh = !use || st.age < 0 || st.age >= bound_steps ||
                       st.bound.size() != static_cast<std::size_t>(2 * fat_points) || st.muscles.size() != moving;
    S drift = 0, muscle_drift = 0;  // the largest move of anything, and of the muscles alone
    if (use) {
      if (fresh) st.muscles.clear();
      std::size_t j = 0;
      auto visit = [&](const vec3& q) {
        if (fresh)
          st.muscles.insert(st.muscles.end(), {q.x(), q.y(), q.z()});
        else
          drift = std::max(drift, (q - vec3(st.muscles[j], st.muscles[j + 1], st.muscles[j + 2])).norm());
        j += 3;
      };
      for (const auto& mesh : meshes) {
        for (index k = mesh.first_vertex; k < mesh.last_vertex; ++k) visit(mesh.vertices.get(k));
        for (index k = 0; k < mesh.axis.size; ++k) visit(mesh.axis.get(k));
      }
      muscle_drift = drift;
      for (const auto& c : capsules) visit(c.a), visit(c.b);
      if (fresh) {
        st.bound.assign(static_cast<std::size_t>(2 * fat_points), S(0));
        st.at.assign(static_cast<std::size_t>(3 * fat_points), S(0));
        st.age = 0;
      }
      ++st.age;
      st.drift = drift, st.muscle_drift = muscle_drift;
    }
    drifts = {muscle_drift, drift};
    return fresh;
  }

  /// The fat points out of the muscles and the bones: each point moves only itself against
  /// read-only surfaces, so the points run in parallel under the scene's policy, with the same
  /// result on any thread count.
  template <class Scene>
  void fat_out_of_muscles_and_bones(Scene& scene, State<typename Scene::scalar>& st, bool fresh,
                                    const std::array<typename Scene::scalar, 2>& drifts) const {
    using S = typename Scene::scalar;
    const S off = S(offset);
    const bool use = bound_steps > 0;
    const index fat_points = index(st.bound.size() / 2);
    const auto& capsules = st.capsules;
    const auto& meshes = st.meshes;
    index first = 0;
    scene.visit_tissues([&](auto& t, Points<S> x, Points<S> v) {
      if constexpr (detail::is_fat<std::decay_t<decltype(t)>>::value) {
        const S d[2] = {drifts[0], drifts[1]};
        for_each(scene.execution(), x.size,
                 detail::FatProjection<detail::MeshView<S>, detail::CapsuleView<S>, S>{
                     {meshes.data(), index(meshes.size())},
                     {capsules.data(), index(capsules.size())},
                     off,
                     x,
                     v,
                     t.inverse_mass().data(),
                     use ? st.bound.data() + 2 * first : nullptr,
                     use ? points_in_blocks(st.at.data(), fat_points).sub(first, x.size) : Points<S>{},
                     use && fresh,
                     d});
        first += x.size;
      }
    });
  }
};

}  // namespace sinew
