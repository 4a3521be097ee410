// ClosestPointProjection: the paper's collision rule. A fat point found inside a muscle is moved
// to the closest point of that muscle's surface; muscle axis points and fat points are kept out
// of the bones' capsules the same way.
#pragma once

#include <algorithm>
#include <cstddef>
#include <type_traits>
#include <vector>

#include "sinew/collide/common.hpp"
#include "sinew/collide/concept.hpp"
#include "sinew/core/view.hpp"
#include "sinew/exec/memory.hpp"
#include "sinew/kernels/surface.hpp"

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
/// fresh distance bounds where asked, the exact skip, then fat_out, over FlatMesh and FlatCapsule
/// in the scene's memory.
template <class Mesh, class Capsule, class S>
struct FatProjection {
  /// Points near a muscle cost its tests, the others one bound: under OpenMP the pass goes to the
  /// threads 64 points at a time in turn, not the thigh's points to one thread and the shank's to the other.
  static constexpr index interleave = 64;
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

/// Bone b's capsule for a collision rule, in its bone's frame.
template <class S>
struct CapsuleSpec {
  index bone;
  S a[3], b[3], radius;
};

/// The bones' capsules at the poses (FlatCapsule: their ends in world coordinates): one capsule per index.
template <class S>
struct CapsulesAt {
  const CapsuleSpec<S>* specs;
  const Pose<S>* poses;
  FlatCapsule<S>* out;
  SINEW_HD void operator()(index c) const {
    using vec3 = Eigen::Matrix<S, 3, 1>;
    const CapsuleSpec<S> sp = specs[c];
    const vec3 a = poses[sp.bone].point(vec3(sp.a[0], sp.a[1], sp.a[2]));
    const vec3 b = poses[sp.bone].point(vec3(sp.b[0], sp.b[1], sp.b[2]));
    FlatCapsule<S>& o = out[c];
    for (int k = 0; k < 3; ++k) o.a[k] = a(k), o.b[k] = b(k);
    o.radius = sp.radius;
    o.pose = poses + sp.bone;
  }
};

/// The rule's first pass for one muscle tissue: muscle m's axis points out of the bones'
/// capsules, then its surface again where one moved.
template <class S>
struct AxisOutOfBones {
  kernels::SurfaceModel<S> surface;
  Span<const FlatCapsule<S>> capsules;
  const S* clearance;  ///< per muscle: its rest radius
  S offset;
  Points<S> x, v;
  const S* inv;
  const Pose<S>* poses;
  SINEW_HD void operator()(index m) const {
    const kernels::SurfaceChain c = surface.chains[m];
    if (axis_out_of_capsules(capsules, clearance[m], offset, x, v, inv, c.first, c.first + c.segments))
      surface.update(m, Points<const S>(x), poses);
  }
};

/// Each muscle's box (vertex_box): one mesh per index.
template <class S>
struct MeshBounds {
  FlatMesh<S>* meshes;
  SINEW_HD void operator()(index m) const {
    FlatMesh<S>& mesh = meshes[m];
    Eigen::Matrix<S, 3, 1> lo, hi;
    vertex_box(mesh.vertices, mesh.first_vertex, mesh.last_vertex, lo, hi);
    for (int k = 0; k < 3; ++k) mesh.lo[k] = lo(k), mesh.hi[k] = hi(k);
  }
};

/// Each slab's box and squared radius (slab_bounds): one slab per index, slab j being slab
/// local[j] of mesh mesh[j].
template <class S>
struct SlabBounds {
  const FlatMesh<S>* meshes;
  const index *mesh, *local;
  SINEW_HD void operator()(index j) const {
    const FlatMesh<S>& m = meshes[mesh[j]];
    const index r = local[j];
    Eigen::Matrix<S, 3, 1> lo, hi;
    slab_bounds(m.vertices, m.first_vertex, m.ring_vertices, m.axis, r, lo, hi, m.slab_radius2[r]);
    for (int k = 0; k < 3; ++k) m.slab_box[6 * r + k] = lo(k), m.slab_box[6 * r + 3 + k] = hi(k);
  }
};

/// A point whose move the rule's skip watches (a muscle vertex or axis point, a capsule end): its
/// coordinates' addresses.
template <class S>
struct WatchedPoint {
  const S *x, *y, *z;
};

/// How far each watched point moved since `then` (fresh: none; `then` taken now): one point per index.
template <class S>
struct WatchedMoves {
  const WatchedPoint<S>* points;
  S *then, *moved;
  bool fresh;
  SINEW_HD void operator()(index j) const {
    const WatchedPoint<S> p = points[j];
    const Eigen::Matrix<S, 3, 1> now(*p.x, *p.y, *p.z);
    if (fresh) {
      then[3 * j] = now(0), then[3 * j + 1] = now(1), then[3 * j + 2] = now(2);
      moved[j] = S(0);
    } else {
      moved[j] = (now - Eigen::Matrix<S, 3, 1>(then[3 * j], then[3 * j + 1], then[3 * j + 2])).norm();
    }
  }
};

/// The largest move of the first `muscles` watched points and of all n into drift[0] and drift[1]: one thread.
template <class S>
struct LargestMoves {
  const S* moved;
  index muscles, n;
  S* drift;
  SINEW_HD void operator()(index) const {
    S d = S(0);
    for (index j = 0; j < n; ++j) {
      if (j == muscles) drift[0] = d;
      d = max_hd(d, moved[j]);
    }
    if (muscles == n) drift[0] = d;
    drift[1] = d;
  }
};

}  // namespace detail

/// The paper's rule (DESIGN.md section 1, item 6): after each step, every fat point inside a
/// muscle's closed surface moves to the closest point of that surface, pushed `offset` [m]
/// beyond it; its velocity relative to the surface loses its inward normal part (an inelastic
/// contact that keeps the tangential motion). Muscle axis points and fat points inside a bone
/// capsule move out of it the same way (axis points by the capsule radius plus their muscle's
/// rest radius). A broad phase skips the muscles whose bounds a point is not in.
///
/// One source for every memory: its passes are kernels under the scene's policy, over the scene's
/// memory (host arrays under Serial and OpenMP; a device's under HostDevice and CudaDevice).
struct ClosestPointProjection {
  static constexpr bool active = true;
  static constexpr bool runs_on_device = true;  ///< its passes are kernels over the scene's memory
  double offset = 1e-6;                         ///< distance beyond the surface a projected point is put [m]
  /// Steps a fat point's distance bound is reused before all bounds are taken anew (0: never
  /// reuse; every point is tested every step).
  int bound_steps = 16;

  /// Between steps, in the scene's memory: the bones' capsules, the muscle surfaces as meshes
  /// with their boxes and slabs, and for each fat point lower bounds on its distance to every
  /// muscle and to every muscle and bone, with the positions they were taken at. While a point
  /// has moved less than its bound minus the largest move of any muscle vertex, axis point or
  /// capsule end since, it is outside them all, and its tests are skipped (an exact skip,
  /// docs/model.md). Built at the first step of a scene (again for a copy of it).
  template <class S>
  struct State {
    const S* built_for = nullptr;  ///< the state the meshes point into
    MemoryBlock<detail::CapsuleSpec<S>> capsule_specs;
    MemoryBlock<detail::FlatCapsule<S>> capsules;
    MemoryBlock<detail::FlatMesh<S>> meshes;
    MemoryBlock<index> slab_mesh, slab_local;
    MemoryBlock<S> slab_box, slab_radius2;
    std::vector<MemoryBlock<S>> clearance;  ///< per muscle tissue with a surface: each muscle's rest radius
    MemoryBlock<detail::WatchedPoint<S>> watched;
    MemoryBlock<S> watched_then, watched_moved;
    MemoryBlock<S> drift;     ///< the largest move since the bounds: of a muscle, of anything [m]
    MemoryBlock<S> bound_at;  ///< per fat point 2 bounds, then where they were taken (3 blocks)
    index watched_muscles = 0, fat_points = 0;
    int age = -1;  ///< steps since the fat points' bounds were taken; < 0: not yet
  };

  template <class Scene>
  void begin_step(const Scene&, State<typename Scene::scalar>&) const {}

  /// The rule's part of a step: muscle axes out of the bones, the meshes' bounds, the skip's
  /// drift, then every fat point out of the muscles and the bones.
  template <class Scene>
  void resolve(Scene& scene, State<typename Scene::scalar>& st) const {
    using S = typename Scene::scalar;
    if (st.built_for != scene.state().q) build(scene, st);
    const auto& exec = scene.execution();
    const S off = S(offset);
    const Pose<S>* poses = scene.pose_data();
    for_each(exec, st.capsules.size, detail::CapsulesAt<S>{st.capsule_specs.data, poses, st.capsules.data});
    const Span<const detail::FlatCapsule<S>> caps{st.capsules.data, st.capsules.size};
    std::size_t muscle_tissue = 0;
    scene.visit_tissue_arrays([&](const auto& t, Points<S> x, Points<S> v, const auto& arrays) {
      if constexpr (tissue_capabilities<std::decay_t<decltype(t)>>::surface)
        if (const auto* surf = t.surface())
          for_each(exec, surf->muscle_count(),
                   detail::AxisOutOfBones<S>{surf->model(arrays), caps, st.clearance[muscle_tissue++].data, off, x, v,
                                             arrays(t.inverse_mass()), poses});
    });
    for_each(exec, st.meshes.size, detail::MeshBounds<S>{st.meshes.data});
    for_each(exec, st.slab_mesh.size, detail::SlabBounds<S>{st.meshes.data, st.slab_mesh.data, st.slab_local.data});
    const bool use = bound_steps > 0;
    const bool fresh = !use || st.age < 0 || st.age >= bound_steps;
    if (use) {
      for_each(exec, st.watched.size,
               detail::WatchedMoves<S>{st.watched.data, st.watched_then.data, st.watched_moved.data, fresh});
      for_each(exec, 1,
               detail::LargestMoves<S>{st.watched_moved.data, st.watched_muscles, st.watched.size, st.drift.data});
      if (fresh) st.age = 0;
      ++st.age;
    }
    fat_out_of_muscles_and_bones(scene, st, use, fresh);
  }

 private:
  /// The state's arrays in the scene's memory: the capsules, the meshes over the scene's surfaces
  /// and state, their slabs, the watched points of the skip and the fat points' bounds.
  template <class Scene>
  static void build(Scene& scene, State<typename Scene::scalar>& st) {
    using S = typename Scene::scalar;
    using Memory = std::decay_t<decltype(scene.memory())>;
    st = State<S>{};
    const Skeleton<S>& sk = scene.skeleton();
    std::vector<detail::CapsuleSpec<S>> specs;
    for (index b = 0; b < sk.bone_count(); ++b) {
      const BoneSpec<S>& bone = sk.bone(b);
      if (bone.capsule_radius > 0)
        specs.push_back({b,
                         {bone.capsule_a(0), bone.capsule_a(1), bone.capsule_a(2)},
                         {bone.capsule_b(0), bone.capsule_b(1), bone.capsule_b(2)},
                         bone.capsule_radius});
    }
    st.capsule_specs = upload_block<Memory>(specs);
    st.capsules = upload_block<Memory>(std::vector<detail::FlatCapsule<S>>(specs.size(), detail::FlatCapsule<S>{}));
    // the meshes (their boxes follow each step), their slabs, and the muscles' clearances
    index slabs = 0;
    scene.visit_tissue_arrays([&](const auto& t, Points<S>, Points<S>, const auto&) {
      if constexpr (tissue_capabilities<std::decay_t<decltype(t)>>::surface)
        if (const auto* surf = t.surface())
          for (index m = 0; m < surf->muscle_count(); ++m) slabs += surf->chain(m).segments;
    });
    st.slab_box = upload_block<Memory>(std::vector<S>(static_cast<std::size_t>(6 * slabs), S(0)));
    st.slab_radius2 = upload_block<Memory>(std::vector<S>(static_cast<std::size_t>(slabs), S(0)));
    std::vector<detail::FlatMesh<S>> meshes;
    std::vector<index> slab_mesh, slab_local;
    std::vector<detail::WatchedPoint<S>> watched;
    scene.visit_tissue_arrays([&](const auto& t, Points<S> x, Points<S> v, const auto& arrays) {
      if constexpr (tissue_capabilities<std::decay_t<decltype(t)>>::surface) {
        const auto* surf = t.surface();
        if (surf == nullptr) return;
        std::vector<S> clearance;
        for (index m = 0; m < surf->muscle_count(); ++m) {
          const index f = surf->chain(m).first, n = surf->chain(m).segments + 1;
          const index first_slab = static_cast<index>(slab_mesh.size());
          detail::FlatMesh<S> mesh{surf->vertices(arrays),
                                   surf->triangle_data(arrays),
                                   surf->first_triangle(m),
                                   surf->first_triangle(m + 1),
                                   {0, 0, 0},
                                   {0, 0, 0},
                                   Points<const S>(x).sub(f, n),
                                   Points<const S>(v).sub(f, n),
                                   st.slab_box.data + 6 * first_slab,
                                   st.slab_radius2.data + first_slab,
                                   n - 1,
                                   surf->first_vertex(m),
                                   surf->first_vertex(m + 1),
                                   f,
                                   surf->ring_vertices(m)};
          for (index r = 0; r + 1 < n; ++r)
            slab_mesh.push_back(static_cast<index>(meshes.size())), slab_local.push_back(r);
          // watched in this order: each mesh's vertices, then its axis points
          for (index k = mesh.first_vertex; k < mesh.last_vertex; ++k)
            watched.push_back({mesh.vertices.x + k, mesh.vertices.y + k, mesh.vertices.z + k});
          for (index k = 0; k < n; ++k) watched.push_back({mesh.axis.x + k, mesh.axis.y + k, mesh.axis.z + k});
          meshes.push_back(mesh);
          clearance.push_back(t.rest_radius(m));
        }
        st.clearance.push_back(upload_block<Memory>(clearance));
      }
    });
    st.meshes = upload_block<Memory>(meshes);
    st.slab_mesh = upload_block<Memory>(slab_mesh);
    st.slab_local = upload_block<Memory>(slab_local);
    st.watched_muscles = static_cast<index>(watched.size());
    // then each capsule's two ends (addresses in the capsules' array, computed, not read here)
    using Capsule = detail::FlatCapsule<S>;
    const std::size_t ends[2] = {offsetof(Capsule, a), offsetof(Capsule, b)};
    const auto* caps = reinterpret_cast<const char*>(st.capsules.data);
    for (index c = 0; c < st.capsules.size; ++c)
      for (const std::size_t end : ends) {
        const auto* e = reinterpret_cast<const S*>(caps + std::size_t(c) * sizeof(Capsule) + end);
        watched.push_back({e, e + 1, e + 2});
      }
    st.watched = upload_block<Memory>(watched);
    st.watched_then = upload_block<Memory>(std::vector<S>(static_cast<std::size_t>(3 * watched.size()), S(0)));
    st.watched_moved = upload_block<Memory>(std::vector<S>(watched.size(), S(0)));
    st.drift = upload_block<Memory>(std::vector<S>(2, S(0)));
    scene.visit_tissue_arrays([&](const auto& t, Points<S> x, Points<S>, const auto&) {
      if constexpr (tissue_capabilities<std::decay_t<decltype(t)>>::collides) st.fat_points += x.size;
    });
    st.bound_at = upload_block<Memory>(std::vector<S>(static_cast<std::size_t>(5 * st.fat_points), S(0)));
    st.built_for = scene.state().q;
  }

  /// The fat points out of the muscles and the bones: each point moves only itself against
  /// read-only surfaces, so the points run in parallel under the scene's policy, with the same
  /// result on any thread count.
  template <class Scene>
  void fat_out_of_muscles_and_bones(Scene& scene, State<typename Scene::scalar>& st, bool use, bool fresh) const {
    using S = typename Scene::scalar;
    const S off = S(offset);
    const Span<const detail::FlatCapsule<S>> caps{st.capsules.data, st.capsules.size};
    const Span<const detail::FlatMesh<S>> meshes{st.meshes.data, st.meshes.size};
    S* const bound = st.bound_at.data;
    const Points<S> at = points_in_blocks(bound + 2 * st.fat_points, st.fat_points);
    index first = 0;
    scene.visit_tissue_arrays([&](const auto& t, Points<S> x, Points<S> v, const auto& arrays) {
      if constexpr (tissue_capabilities<std::decay_t<decltype(t)>>::collides) {
        const index n = x.size;
        for_each(scene.execution(), n,
                 detail::FatProjection<detail::FlatMesh<S>, detail::FlatCapsule<S>, S>{
                     meshes, caps, off, x, v, arrays(t.inverse_mass()), use ? bound + 2 * first : nullptr,
                     use ? at.sub(first, n) : Points<S>{}, use && fresh, st.drift.data});
        first += n;
      }
    });
  }
};

}  // namespace sinew
