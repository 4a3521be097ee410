// ClosestPointProjection: the paper's collision rule. A fat point found inside a muscle is moved
// to the closest point of that muscle's surface; muscle axis points and fat points are kept out
// of the bones' capsules the same way.
#pragma once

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

  template <class Scene>
  void resolve(Scene& scene) const {
    using S = typename Scene::scalar;
    const S off = S(offset);
    const auto capsules = detail::bone_capsules(scene);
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
              for (const auto& c : capsules)
                moved = detail::project_out_of_capsule(c, c.radius + clearance, off, x, v, i) || moved;
        }
        // the scene rebuilt the surfaces after the step; again only if an axis point moved
        if (moved) t.after_step(scene.current_poses().data(), Points<const S>(x));
        detail::append_meshes(t, Points<const S>(x), Points<const S>(v), meshes);
      }
    });
    // fat points out of the muscles and the bones
    scene.visit_tissues([&](auto& t, Points<S> x, Points<S> v) {
      if constexpr (detail::is_fat<std::decay_t<decltype(t)>>::value) {
        // each point moves only itself against read-only surfaces: the points run in parallel
        // under the scene's policy, with the same result on any thread count
        const S* inv = t.inverse_mass().data();
        const auto* m = &meshes;
        const auto* c = &capsules;
        for_each(scene.execution(), x.size, [=](index i) {
          if (inv[i] != 0) detail::fat_out(*m, *c, off, x, v, i);
        });
      }
    });
  }
};

}  // namespace sinew
