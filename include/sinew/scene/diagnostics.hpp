// Scene diagnostics: skin element quality, penetration of fat into muscles, and each muscle's
// volume ratio, gathered over the tissues of a scene.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <vector>

#include "sinew/collide/closest_point.hpp"
#include "sinew/tissue/shape_matching_skin.hpp"
#include "sinew/tissue/spring_muscle.hpp"

namespace sinew {

/// What a scene reports each step (or whenever asked).
template <class S>
struct Diagnostics {
  S worst_volume_ratio = 1;  ///< smallest skin element volume, current over rest
  S mean_volume_ratio = 1;
  index inverted = 0;                  ///< inverted or collapsed skin elements
  S max_penetration = 0;               ///< deepest free fat point inside a muscle [m]
  S max_penetration_attached = 0;      ///< deepest bone-fixed fat point inside a muscle [m]
  std::vector<S> muscle_volume_ratio;  ///< per muscle with a surface, current over rest volume
};

namespace detail {
template <class T, class = void>
struct has_quality : std::false_type {};
template <class T>
struct has_quality<
    T, std::void_t<decltype(std::declval<const T&>().quality(std::declval<Points<const typename T::scalar>>()))>>
    : std::true_type {};
}  // namespace detail

/// Gathers the diagnostics of `scene`. The penetration depth uses its own inside test (the
/// winding number of the whole surface, for points in a muscle's bounds) and the closest point
/// over every triangle of each muscle.
template <class Scene>
Diagnostics<typename Scene::scalar> diagnose(const Scene& scene) {
  using S = typename Scene::scalar;
  Diagnostics<S> d;
  S ratio_sum = 0;
  index elements = 0;
  std::vector<const MuscleSurface<S>*> surfaces;
  scene.visit_tissues([&](const auto& t, Points<const S>, Points<const S>) {
    if constexpr (detail::has_surface<std::decay_t<decltype(t)>>::value) {
      if (const auto* s = t.surface()) {
        surfaces.push_back(s);
        for (index m = 0; m < s->muscle_count(); ++m) d.muscle_volume_ratio.push_back(s->volume(m) / s->rest_volume(m));
      }
    }
  });
  scene.visit_tissues([&](const auto& t, Points<const S> x, Points<const S>) {
    using T = std::decay_t<decltype(t)>;
    if constexpr (detail::has_quality<T>::value) {
      const SkinQuality<S> q = t.quality(x);
      d.worst_volume_ratio =
          elements == 0 ? q.worst_volume_ratio : std::min(d.worst_volume_ratio, q.worst_volume_ratio);
      d.inverted += q.inverted;
      ratio_sum += q.mean_volume_ratio * S(t.element_count());
      elements += t.element_count();
    }
    if constexpr (detail::is_fat<T>::value) {
      // each muscle's bounds: outside them the winding number is 0
      using vec3 = Eigen::Matrix<S, 3, 1>;
      std::vector<std::vector<std::pair<vec3, vec3>>> bounds;
      for (const MuscleSurface<S>* s : surfaces) {
        bounds.emplace_back();
        for (index m = 0; m < s->muscle_count(); ++m) {
          vec3 lo = vec3::Constant(std::numeric_limits<S>::max()), hi = -lo;
          for (index k = s->first_vertex(m); k < s->first_vertex(m + 1); ++k)
            lo = lo.cwiseMin(s->vertices().get(k)), hi = hi.cwiseMax(s->vertices().get(k));
          bounds.back().push_back({lo, hi});
        }
      }
      const S* inv = t.inverse_mass().data();
      for (index i = 0; i < x.size; ++i)
        for (std::size_t j = 0; j < surfaces.size(); ++j)
          for (index m = 0; m < surfaces[j]->muscle_count(); ++m) {
            const MuscleSurface<S>* s = surfaces[j];
            const auto p = x.get(i);
            const auto& [lo, hi] = bounds[j][static_cast<std::size_t>(m)];
            if ((p.array() < lo.array()).any() || (p.array() > hi.array()).any()) continue;
            const index f = s->first_triangle(m), l = s->first_triangle(m + 1);
            if (winding_number(p, s->vertices(), s->triangles().data(), f, l) < S(0.5)) continue;
            S best = std::numeric_limits<S>::max();
            for (index k = f; k < l; ++k) {
              const auto& tri = s->triangles()[static_cast<std::size_t>(k)];
              best = std::min(best,
                              (geometry::closest_on_triangle<S>(p, s->vertices().get(tri[0]), s->vertices().get(tri[1]),
                                                                s->vertices().get(tri[2])) -
                               p)
                                  .squaredNorm());
            }
            S& worst = inv[i] > 0 ? d.max_penetration : d.max_penetration_attached;
            worst = std::max(worst, std::sqrt(best));
          }
    }
  });
  if (elements > 0) d.mean_volume_ratio = ratio_sum / S(elements);
  return d;
}

}  // namespace sinew
