// ClosestPointProjection: the paper's collision rule. A fat point found inside a muscle is moved
// to the closest point of that muscle's surface; muscle axis points and fat points are kept out
// of the bones' capsules the same way.
#pragma once

#include <algorithm>
#include <type_traits>
#include <vector>

#include "sinew/collide/common.hpp"
#include "sinew/collide/concept.hpp"
#include "sinew/core/view.hpp"

namespace sinew {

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
  };

  template <class Scene>
  void begin_step(const Scene&, State<typename Scene::scalar>&) const {}

  template <class Scene>
  void resolve(Scene& scene, State<typename Scene::scalar>& st) const {
    using S = typename Scene::scalar;
    using vec3 = Eigen::Matrix<S, 3, 1>;
    const S off = S(offset);
    const auto capsules = detail::bone_capsules(scene);
    // muscle axis points out of the bones, then the surfaces follow the moved axes
    std::vector<detail::MeshView<S>> meshes;
    scene.visit_tissues([&](auto& t, Points<S> x, Points<S> v) {
      if constexpr (detail::has_surface<std::decay_t<decltype(t)>>::value) {
        const S* inv = t.inverse_mass().data();
        for (index m = 0; m < t.muscle_count(); ++m) {
          const S clearance = t.rest_radius(m);
          bool moved = false;
          for (index i = t.first_point(m); i <= t.first_point(m) + t.muscle(m).segments; ++i)
            if (inv[i] != 0)
              for (const auto& c : capsules)
                moved = detail::project_out_of_capsule(c, c.radius + clearance, off, x, v, i) || moved;
          // the scene rebuilt the surfaces after the step; again where an axis point moved
          if (moved) detail::update_surface(t, m, scene.current_poses().data(), Points<const S>(x));
        }
        detail::append_meshes(t, Points<const S>(x), Points<const S>(v), meshes);
      }
    });
    // how far the muscles moved since the bounds were taken; new bounds when they are old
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
    // fat points out of the muscles and the bones
    index first = 0;
    scene.visit_tissues([&](auto& t, Points<S> x, Points<S> v) {
      if constexpr (detail::is_fat<std::decay_t<decltype(t)>>::value) {
        // each point moves only itself against read-only surfaces: the points run in parallel
        // under the scene's policy, with the same result on any thread count
        const S* inv = t.inverse_mass().data();
        const auto* m = &meshes;
        const auto* c = &capsules;
        // per point: its bound to the muscles, then to the muscles and the bones
        S* bound = use ? st.bound.data() + 2 * first : nullptr;
        const Points<S> at = use ? points_in_blocks(st.at.data(), fat_points).sub(first, x.size) : Points<S>{};
        for_each(scene.execution(), x.size, [=](index i) {
          if (inv[i] == 0) return;
          if (use && fresh) {
            bound[2 * i] = detail::distance_bound(*m, x.get(i));
            bound[2 * i + 1] = std::min(bound[2 * i], detail::capsule_bound(*c, x.get(i)));
            at.set(i, x.get(i));
          }
          // outside every muscle (and bone) for sure while bound - drift - |p - at| > 0
          auto outside = [&](const vec3& p) { return use && bound[2 * i] - muscle_drift - (p - at.get(i)).norm() > 0; };
          if (use && bound[2 * i + 1] - drift - (x.get(i) - at.get(i)).norm() > 0) return;
          detail::fat_out(*m, *c, off, x, v, i, outside);
        });
        first += x.size;
      }
    });
  }
};

}  // namespace sinew
