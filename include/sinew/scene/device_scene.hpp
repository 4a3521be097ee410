// DeviceScene: a scene whose state, tissue arrays and skeleton live in a device's memory and whose
// step runs there, every pass a kernel under the device's policy; downloads bring the state back
// into a host Scene, for output and inspection.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <type_traits>
#include <unordered_map>
#include <utility>
#include <vector>

#include "sinew/collide/closest_point.hpp"
#include "sinew/collide/none.hpp"
#include "sinew/core/error.hpp"
#include "sinew/exec/serial.hpp"
#include "sinew/kernels/skeleton.hpp"
#include "sinew/kernels/surface.hpp"
#include "sinew/scene/scene.hpp"

namespace sinew {

/// Host memory as a DeviceScene's device, under the host policy Exec: the device path run on the
/// CPU (the device checks of tests/cuda where no GPU is). A device offers `policy`, `buffer<T>`
/// and static `upload` (into a new buffer, or into an existing one of the same size, which keeps
/// its address), `download` and `ptr` (docs/concepts/execution.md); CudaDevice (exec/cuda.hpp) is
/// the GPU's.
template <class Exec = Serial>
struct HostDevice {
  Exec policy;
  template <class T>
  using buffer = std::vector<T>;
  template <class T>
  static buffer<T> upload(const std::vector<T>& host) {
    return host;
  }
  /// Into the buffer b of host.size() values, which keeps its address (InvalidInput for another size).
  template <class T>
  static void upload(buffer<T>& b, const std::vector<T>& host) {
    upload(b, host.data(), index(host.size()));
  }
  /// The same from host memory of n values, n = b.size() (InvalidInput otherwise), allocating nothing.
  template <class T>
  static void upload(buffer<T>& b, const T* host, index n) {
    detail::require_lazy(index(b.size()) == n, [&] {
      return "HostDevice::upload: " + std::to_string(n) + " values into a buffer of " + std::to_string(b.size());
    });
    std::copy(host, host + n, b.begin());
  }
  template <class T>
  static std::vector<T> download(const buffer<T>& b) {
    return b;
  }
  /// Into host memory of n values, n = b.size() (InvalidInput otherwise), allocating nothing.
  template <class T>
  static void download(const buffer<T>& b, T* host, index n) {
    detail::require_lazy(index(b.size()) == n, [&] {
      return "HostDevice::download: a buffer of " + std::to_string(b.size()) + " into " + std::to_string(n) + " values";
    });
    std::copy(b.begin(), b.end(), host);
  }
  template <class T>
  static T* ptr(buffer<T>& b) {
    return b.data();
  }
};

namespace detail {
template <class Device, class T, class = void>
struct uploads_from : std::false_type {};
template <class Device, class T>
struct uploads_from<Device, T,
                    std::void_t<decltype(Device::upload(std::declval<typename Device::template buffer<T>&>(),
                                                        std::declval<const T*>(), index(0)))>> : std::true_type {};
template <class Device, class T, class = void>
struct downloads_into : std::false_type {};
template <class Device, class T>
struct downloads_into<Device, T,
                      std::void_t<decltype(Device::download(std::declval<const typename Device::template buffer<T>&>(),
                                                            std::declval<T*>(), index(0)))>> : std::true_type {};

/// Copies n values at `host` into the device buffer b of n values (which keeps its address): by the
/// device's `upload(b, host, n)` where it offers one (HostDevice, CudaDevice: no allocation), else
/// through a vector for its `upload(b, vector)`.
template <class Device, class T>
void upload_from(typename Device::template buffer<T>& b, const T* host, index n) {
  if constexpr (uploads_from<Device, T>::value)
    Device::upload(b, host, n);
  else
    Device::upload(b, std::vector<T>(host, host + n));
}

/// Copies the device buffer b of n values into host memory at `host`: by the device's
/// `download(b, host, n)` where it offers one (HostDevice, CudaDevice: no allocation), else through
/// the vector of its `download(b)`.
template <class Device, class T>
void download_into(const typename Device::template buffer<T>& b, T* host, index n) {
  if constexpr (downloads_into<Device, T>::value) {
    Device::download(b, host, n);
  } else {
    const std::vector<T> values = Device::download(b);
    detail::require_lazy(index(values.size()) == n, [&] {
      return "DeviceScene: a download of " + std::to_string(values.size()) + " values where " + std::to_string(n) +
             " were expected";
    });
    std::copy(values.begin(), values.end(), host);
  }
}
}  // namespace detail

/// A copy of one tissue's arrays in a device's memory: `arrays(vector)` gives the copy of that
/// vector of the tissue (the arrays the tissue's `visit_arrays` lists), so that the tissue's own
/// kernel builders wire its kernels to device memory.
template <class Device>
class DeviceArrays {
 public:
  static constexpr bool device_memory = true;

  /// Uploads every array that `tissue.visit_arrays` lists.
  template <class Tissue>
  explicit DeviceArrays(const Tissue& tissue) {
    tissue.visit_arrays([&](auto& host, bool) { add(host); });
  }

  /// The device copy of the tissue's vector `host`; throws InvalidInput if the tissue did not list it.
  template <class T, class A>
  T* operator()(const std::vector<T, A>& host) const {
    const auto it = entries_.find(&host);
    detail::require(it != entries_.end(),
                    "DeviceArrays: a kernel reads an array that the tissue's visit_arrays does not list");
    return static_cast<T*>(it->second.device);
  }

  /// Uploads again the arrays that no kernel writes (after the tissue's parameters changed on
  /// the host: an activation), into the same device memory (kernels built before, a collision
  /// rule's meshes, keep their addresses), leaving the kernels' own (warm starts) as the device
  /// has them. Throws InvalidInput if an array changed its size.
  template <class Tissue>
  void upload_parameters(const Tissue& tissue) {
    tissue.visit_arrays([&](auto& host, bool written) {
      if (!written) entries_.at(&host).upload(&host);
    });
  }
  /// Copies the arrays that kernels write (the last fit's rotations) back into the tissue's vectors.
  template <class Tissue>
  void download_written(const Tissue& tissue) {
    tissue.visit_arrays([&](auto& host, bool written) {
      if constexpr (!std::is_const_v<std::remove_reference_t<decltype(host)>>)
        if (written) entries_.at(&host).download(&host);
    });
  }

 private:
  struct Entry {
    std::shared_ptr<void> buffer;
    void* device = nullptr;
    std::function<void(const void*)> upload;  ///< into the same device memory
    std::function<void(void*)> download;
  };

  template <class V>
  void add(const V& host) {
    using T = typename V::value_type;
    using Buffer = typename Device::template buffer<T>;
    auto buffer = std::make_shared<Buffer>(Device::upload(as_std_vector(host)));
    Entry e;
    e.device = Device::ptr(*buffer);
    e.buffer = buffer;
    // later transfers go through host memory (no vector, no copy of an AlignedVector where the device
    // offers them: update_tissue every frame allocates nothing); the sizes are checked on the way
    e.upload = [buffer](const void* h) {
      const V& v = *static_cast<const V*>(h);
      detail::upload_from<Device, T>(*buffer, v.data(), index(v.size()));
    };
    e.download = [buffer](void* h) {
      V& v = *static_cast<V*>(h);
      detail::download_into<Device, T>(*buffer, v.data(), index(v.size()));
    };
    entries_[&host] = std::move(e);
  }

  /// A device's first upload is from a std::vector<T> (docs/concepts/execution.md); a tissue's vector
  /// with another allocator (AlignedVector) goes through a copy, at construction only.
  template <class T>
  static const std::vector<T>& as_std_vector(const std::vector<T>& host) {
    return host;
  }
  template <class T, class A>
  static std::vector<T> as_std_vector(const std::vector<T, A>& host) {
    return std::vector<T>(host.begin(), host.end());
  }

  std::unordered_map<const void*, Entry> entries_;
};

namespace detail {

/// A visitor of any vector of a tissue (visit_arrays' argument, for has_visit_arrays).
struct AnyArrayVisitor {
  template <class V>
  void operator()(const V&, bool) const {}
};
template <class T, class = void>
struct has_visit_arrays : std::false_type {};
template <class T>
struct has_visit_arrays<T, std::void_t<decltype(std::declval<const T&>().visit_arrays(AnyArrayVisitor{}))>>
    : std::true_type {};

/// Bone poses at (q, v), and tau set to zero: one thread.
template <class S>
struct SkeletonForward {
  kernels::SkeletonModel<S> model;
  const S *q, *v;
  Pose<S>* poses;
  S* tau;  ///< dof_count values set to 0, or null
  SINEW_HD void operator()(index) const {
    model.forward(q, v, poses);
    if (tau != nullptr)
      for (index d = 0; d < model.dof_count; ++d) tau[d] = S(0);
  }
};

/// The joint accelerations from the torques tau: one thread.
template <class S>
struct SkeletonAccelerations {
  kernels::SkeletonModel<S> model;
  const Pose<S>* poses;
  const S *q, *v, *tau;
  S gx, gy, gz;
  S *a, *work;
  SINEW_HD void operator()(index) const {
    model.accelerations(poses, q, v, Eigen::Matrix<S, 3, 1>(gx, gy, gz), tau, a, work);
  }
};

/// The skeleton's energy at (q, v) into out[0..2] (kinetic, gravity, limits): one thread.
template <class S>
struct SkeletonEnergyTerms {
  kernels::SkeletonModel<S> model;
  const S *q, *v;
  Pose<S>* poses;
  S gx, gy, gz;
  S* out;
  SINEW_HD void operator()(index) const {
    model.forward(q, v, poses);
    const SkeletonEnergy<S> e = model.energy(poses, q, Eigen::Matrix<S, 3, 1>(gx, gy, gz));
    out[0] = e.kinetic, out[1] = e.gravity, out[2] = e.limits;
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

/// ClosestPointProjection's first pass for one muscle tissue: muscle m's axis points out of the
/// bones' capsules, then its surface again where one moved (as ClosestPointProjection::resolve).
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

/// A point whose move the projection rule's skip watches (a muscle vertex or axis point, a
/// capsule end): its coordinates' addresses.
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

/// A scene stepped on a device (Device: HostDevice, or CudaDevice from exec/cuda.hpp): the flat
/// state, the integrator's scratch, the bone poses, the skeleton and every tissue's arrays live in
/// the device's memory, and one step is the same sequence of passes as Scene's, each a kernel under
/// the device's policy; the skeleton's kinematics, torques and dynamics run in one-thread kernels
/// (kernels::SkeletonModel). Nothing crosses to the host between downloads but the energy check's
/// sums (a few values every check_interval steps) and the uploads a caller asks for (update_tissue).
///
/// A host Scene of the same parts (`host()`) builds and checks the model, gives the initial state,
/// and receives each download(): read positions, joint angles and energies from it, or record it.
/// The tissues must list their arrays (`visit_arrays`: SpringMuscle, ShapeMatchingSkin). The
/// collision rule is NoCollision or ClosestPointProjection, whose passes run as kernels over the
/// same functions as on the host (its muscle surfaces, boxes and distance bounds on the device).
template <class Device, class Integrator, class Collision, class... Tissues>
class DeviceScene {
 public:
  using scalar = typename detail::first_scalar<Tissues...>::type;
  using S = scalar;
  /// The host scene that checks the parts and receives the downloads (it never steps).
  using host_scene = BasicScene<S, Integrator, NoCollision, Serial, Tissues...>;
  using vec3 = Eigen::Matrix<S, 3, 1>;

  static_assert(std::is_same_v<Collision, NoCollision> || std::is_same_v<Collision, ClosestPointProjection>,
                "sinew::DeviceScene: the collision rules that run on a device are NoCollision and "
                "ClosestPointProjection");

  static_assert((detail::has_visit_arrays<Tissues>::value && ...),
                "sinew::DeviceScene: a tissue does not list its arrays (visit_arrays), so they cannot be copied to "
                "the device; SpringMuscle and ShapeMatchingSkin do");
  static_assert(sizeof(Pose<S>) == 18 * sizeof(S), "sinew::DeviceScene: a Pose must be 18 packed scalars");

  /// Builds the host scene (which checks every input; InvalidInput), then copies its state,
  /// skeleton and tissues to the device.
  DeviceScene(Skeleton<S> skeleton, SceneOptions<S> options, Tissues... tissues, Integrator integrator = {},
              Collision collision = {}, Device device = {})
      : host_(std::move(skeleton), options, std::move(tissues)..., integrator),
        integrator_(integrator),
        collision_(collision),
        device_(device) {
    const index n = host_.dof_count();
    StateView<S> s = host_.state();
    q_ = Device::upload(std::vector<S>(s.q, s.q + n));
    v_ = Device::upload(std::vector<S>(s.v, s.v + n));
    scratch_ = Device::upload(std::vector<S>(static_cast<std::size_t>(Integrator::scratch_arrays * n), S(0)));
    for (int k = 0; k < Integrator::scratch_arrays; ++k) scratch_ptr_.push_back(Device::ptr(scratch_) + k * n);
    // the flat layout, as the host scene's: each tissue's x, y, z blocks, then the joints
    visit([&](const auto& t, std::size_t i) { offset_[i + 1] = offset_[i] + 3 * t.point_count(); });
    // the skeleton's arrays, its poses, torques and scratch
    const Skeleton<S>& sk = host_.skeleton();
    joints_ = Device::upload(sk.joint_data());
    bones_ = Device::upload(sk.bone_data());
    dof_joint_ = Device::upload(sk.dof_joints());
    poses_ = Device::upload(std::vector<S>(static_cast<std::size_t>(18 * sk.bone_count()), S(0)));
    tau_ = Device::upload(std::vector<S>(static_cast<std::size_t>(sk.dof_count() + 1), S(0)));
    work_ = Device::upload(std::vector<S>(
        static_cast<std::size_t>(kernels::skeleton_scratch_size(sk.bone_count(), sk.dof_count())), S(0)));
    skeleton_energy_ = Device::upload(std::vector<S>(3, S(0)));
    visit([&](const auto& t, std::size_t) { arrays_.emplace_back(t); });
    // the poses of the state (the surfaces the host built on them are the device's copies)
    current_poses_ = Device::upload(std::vector<S>(static_cast<std::size_t>(18 * sk.bone_count()), S(0)));
    for_each(device_.policy, 1,
             detail::SkeletonForward<S>{model(), Device::ptr(q_) + joint_offset(), Device::ptr(v_) + joint_offset(),
                                        current_poses(), nullptr});
    if constexpr (Collision::active) build_projection();
    bound_.reset(host_.energy(), host_.energy_scale());
  }

  /// Its kernels hold addresses of its own arrays: it is neither copied nor moved.
  DeviceScene(const DeviceScene&) = delete;
  DeviceScene& operator=(const DeviceScene&) = delete;

  // --- the System concept (what the integrator drives; every pointer is device memory) ---

  StateView<S> state() { return {Device::ptr(q_), Device::ptr(v_), host_.dof_count()}; }
  index dof_count() const { return host_.dof_count(); }

  /// Sets every attached point from the bones' poses at state s.
  void constrain(StateView<S> s) {
    for_each(device_.policy, 1,
             detail::SkeletonForward<S>{model(), s.q + joint_offset(), s.v + joint_offset(), poses(), nullptr});
    visit([&](const auto& t, std::size_t i) {
      t.constrain(device_.policy, poses(), points(s.q, i), points(s.v, i), arrays_[i]);
    });
  }

  /// Accelerations of every degree of freedom at state s and time t: the bones' poses, the
  /// tissues' forces and the torques of their attachments, then the skeleton's dynamics.
  void accelerations(S t, ConstStateView<S> s, S* a) {
    const S* th = s.q + joint_offset();
    const S* dth = s.v + joint_offset();
    const vec3& g = host_.options().gravity;
    for_each(device_.policy, 1, detail::SkeletonForward<S>{model(), th, dth, poses(), Device::ptr(tau_)});
    visit([&](const auto& tissue, std::size_t i) {
      const Points<const S> x = points(s.q, i), v = points(s.v, i);
      tissue.accelerations(device_.policy, arrays_[i], t, x, v, points(a, i), g);
      tissue.attachment_torques(device_.policy, arrays_[i], model(), poses(), x, v, Device::ptr(tau_));
    });
    for_each(device_.policy, 1,
             detail::SkeletonAccelerations<S>{model(), poses(), th, dth, Device::ptr(tau_), g(0), g(1), g(2),
                                              a + joint_offset(), Device::ptr(work_)});
  }

  // --- stepping ---

  /// Advances the scene by one step of dt on the device. Throws Unstable (after downloading the
  /// state, which it then names) if the checked energy is not finite or rose beyond the bound.
  void step() {
    const SceneOptions<S>& o = host_.options();
    integrator_.step(*this, device_.policy, time_, o.dt,
                     Workspace<S>{scratch_ptr_.data(), Integrator::scratch_arrays, host_.dof_count()});
    // the poses and muscle surfaces follow the new state, then the collision rule (as Scene::step)
    follow_state();
    const bool checked = o.check_interval > 0 && (steps_ + 1) % o.check_interval == 0;
    std::optional<SceneEnergy<S>> after;
    if constexpr (Collision::active)
      after = detail::resolve_measured(
          checked, bound_, [&] { return energy(); }, [&] { resolve(); });
    time_ += o.dt;
    ++steps_;
    if (checked) check(after ? *after : energy());
  }
  /// Steps until `duration` more seconds have passed (rounded to whole steps).
  void advance(S duration) {
    const auto n = static_cast<index>(std::llround(double(duration) / double(host_.options().dt)));
    for (index i = 0; i < n; ++i) step();
  }
  S time() const { return time_; }
  index step_count() const { return steps_; }

  /// Energy of the state on the device (its sums downloaded), with the active work done since the start.
  SceneEnergy<S> energy() {
    const S* q = Device::ptr(q_);
    const S* v = Device::ptr(v_);
    const vec3& g = host_.options().gravity;
    for_each(device_.policy, 1,
             detail::SkeletonEnergyTerms<S>{model(), q + joint_offset(), v + joint_offset(), poses(), g(0), g(1), g(2),
                                            Device::ptr(skeleton_energy_)});
    S sk[3];  // kinetic, gravity, limits (no allocation: a checked step downloads them)
    detail::download_into<Device, S>(skeleton_energy_, sk, 3);
    SceneEnergy<S> e;
    e.kinetic = sk[0], e.gravity = sk[1], e.limits = sk[2];
    visit([&](const auto& t, std::size_t i) {
      e.add(t.energy(device_.policy, points(q, i), points(v, i), g, arrays_[i]));
    });
    e.active_work = bound_.active_work;
    return e;
  }

  // --- transfers ---

  /// Copies the state and the tissues' kernel-written arrays (rotations, muscle surfaces) into the
  /// host scene, whose bone poses then follow it; returns that scene.
  const host_scene& download() {
    const std::vector<S> q = Device::download(q_), v = Device::download(v_);
    visit([&](const auto& t, std::size_t i) { arrays_[i].download_written(t); });
    host_.load_state(q.data(), v.data(), time_, steps_, true);
    return host_;
  }
  /// The host scene as of the last download (construction before the first).
  const host_scene& host() const { return host_; }

  /// Changes tissue I on the host with f(tissue) (an activation: `set_activation`), then uploads
  /// its parameters, the arrays its kernels read but do not write.
  template <std::size_t I, class F>
  void update_tissue(F&& f) {
    auto& t = host_.template tissue<I>();
    f(t);
    arrays_[I].upload_parameters(t);
  }

  const Device& device() const { return device_; }

 private:
  template <class F>
  void visit(F&& f) {
    std::size_t i = 0;
    host_.visit_tissues([&](auto& t, Points<S>, Points<S>) { f(t, i++); });
  }

  kernels::SkeletonModel<S> model() {
    const Skeleton<S>& sk = host_.skeleton();
    return {Device::ptr(joints_), Device::ptr(bones_), Device::ptr(dof_joint_),
            sk.joint_count(),     sk.bone_count(),     sk.dof_count()};
  }
  Pose<S>* poses() { return reinterpret_cast<Pose<S>*>(Device::ptr(poses_)); }
  /// The poses at the end of the last step, which the surfaces and the collision rule read.
  Pose<S>* current_poses() { return reinterpret_cast<Pose<S>*>(Device::ptr(current_poses_)); }

  /// Where the joint angles start in the flat state.
  index joint_offset() const { return offset_.back(); }
  template <class T>
  Points<T> points(T* base, std::size_t i) const {
    return points_in_blocks(base + offset_[i], (offset_[i + 1] - offset_[i]) / 3);
  }

  /// The poses at the end of the step, and each muscle surface on its axis (Scene::follow_state).
  void follow_state() {
    const S* q = Device::ptr(q_);
    const S* v = Device::ptr(v_);
    for_each(device_.policy, 1,
             detail::SkeletonForward<S>{model(), q + joint_offset(), v + joint_offset(), current_poses(), nullptr});
    visit([&](const auto& t, std::size_t i) {
      if constexpr (detail::has_surface<std::decay_t<decltype(t)>>::value)
        if (const auto* surf = t.surface())
          for_each(device_.policy, surf->muscle_count(),
                   kernels::UpdateSurfaces<S>{surf->model(arrays_[i]), points(q, i), current_poses()});
    });
  }

  /// ClosestPointProjection's device form: the meshes over the device's surfaces and state, their
  /// slabs, the capsules, the watched points of the skip and the fat points' bounds.
  void build_projection() {
    const Skeleton<S>& sk = host_.skeleton();
    std::vector<detail::CapsuleSpec<S>> specs;
    for (index b = 0; b < sk.bone_count(); ++b) {
      const BoneSpec<S>& bone = sk.bone(b);
      if (bone.capsule_radius > 0)
        specs.push_back({b,
                         {bone.capsule_a(0), bone.capsule_a(1), bone.capsule_a(2)},
                         {bone.capsule_b(0), bone.capsule_b(1), bone.capsule_b(2)},
                         bone.capsule_radius});
    }
    capsule_specs_ = Device::upload(specs);
    capsules_ = Device::upload(std::vector<detail::FlatCapsule<S>>(specs.size(), detail::FlatCapsule<S>{}));
    capsule_count_ = static_cast<index>(specs.size());
    // the meshes (their boxes follow each step), their slabs, and the muscles' clearances
    index slabs = 0;
    visit([&](const auto& t, std::size_t) {
      if constexpr (detail::has_surface<std::decay_t<decltype(t)>>::value)
        if (const auto* surf = t.surface())
          for (index m = 0; m < surf->muscle_count(); ++m) slabs += surf->chain(m).segments;
    });
    slab_box_ = Device::upload(std::vector<S>(static_cast<std::size_t>(6 * slabs), S(0)));
    slab_radius2_ = Device::upload(std::vector<S>(static_cast<std::size_t>(slabs), S(0)));
    std::vector<detail::FlatMesh<S>> meshes;
    std::vector<index> slab_mesh, slab_local;
    std::vector<detail::WatchedPoint<S>> watched, capsule_ends;
    S* const q = Device::ptr(q_);
    S* const v = Device::ptr(v_);
    visit([&](const auto& t, std::size_t i) {
      if constexpr (detail::has_surface<std::decay_t<decltype(t)>>::value) {
        const auto* surf = t.surface();
        if (surf == nullptr) return;
        std::vector<S> clearance;
        for (index m = 0; m < surf->muscle_count(); ++m) {
          const index f = surf->chain(m).first, n = surf->chain(m).segments + 1;
          const index first_slab = static_cast<index>(slab_mesh.size());
          detail::FlatMesh<S> mesh{surf->vertices(arrays_[i]),
                                   surf->triangle_data(arrays_[i]),
                                   surf->first_triangle(m),
                                   surf->first_triangle(m + 1),
                                   {0, 0, 0},
                                   {0, 0, 0},
                                   points(static_cast<const S*>(q), i).sub(f, n),
                                   points(static_cast<const S*>(v), i).sub(f, n),
                                   Device::ptr(slab_box_) + 6 * first_slab,
                                   Device::ptr(slab_radius2_) + first_slab,
                                   n - 1,
                                   surf->first_vertex(m),
                                   surf->first_vertex(m + 1),
                                   f,
                                   surf->ring_vertices(m)};
          for (index r = 0; r + 1 < n; ++r)
            slab_mesh.push_back(static_cast<index>(meshes.size())), slab_local.push_back(r);
          // watched as ClosestPointProjection::resolve visits them: the vertices, then the axis points
          for (index k = mesh.first_vertex; k < mesh.last_vertex; ++k)
            watched.push_back({mesh.vertices.x + k, mesh.vertices.y + k, mesh.vertices.z + k});
          for (index k = 0; k < n; ++k) watched.push_back({mesh.axis.x + k, mesh.axis.y + k, mesh.axis.z + k});
          meshes.push_back(mesh);
          clearance.push_back(t.rest_radius(m));
        }
        clearance_.push_back(Device::upload(clearance));
      }
    });
    mesh_count_ = static_cast<index>(meshes.size());
    meshes_ = Device::upload(meshes);
    slab_mesh_ = Device::upload(slab_mesh);
    slab_local_ = Device::upload(slab_local);
    slab_count_ = slabs;
    watched_muscles_ = static_cast<index>(watched.size());
    // each capsule's ends in the device's array (addresses, not read here)
    const detail::FlatCapsule<S> probe{};
    const auto* const base = reinterpret_cast<const char*>(&probe);
    const std::size_t ends[2] = {std::size_t(reinterpret_cast<const char*>(probe.a) - base),
                                 std::size_t(reinterpret_cast<const char*>(probe.b) - base)};
    const auto* caps = reinterpret_cast<const char*>(Device::ptr(capsules_));
    for (index c = 0; c < capsule_count_; ++c)
      for (const std::size_t end : ends) {
        const auto* e = reinterpret_cast<const S*>(caps + std::size_t(c) * sizeof(detail::FlatCapsule<S>) + end);
        watched.push_back({e, e + 1, e + 2});
      }
    watched_count_ = static_cast<index>(watched.size());
    watched_ = Device::upload(watched);
    watched_then_ = Device::upload(std::vector<S>(static_cast<std::size_t>(3 * watched_count_), S(0)));
    watched_moved_ = Device::upload(std::vector<S>(static_cast<std::size_t>(watched_count_), S(0)));
    drift_ = Device::upload(std::vector<S>(2, S(0)));
    // each fat point's bounds, and where they were taken (x, y, z blocks over all fat points)
    fat_points_ = 0;
    visit([&](const auto& t, std::size_t) {
      if constexpr (detail::is_fat<std::decay_t<decltype(t)>>::value) fat_points_ += t.point_count();
    });
    bound_at_ = Device::upload(std::vector<S>(static_cast<std::size_t>(5 * fat_points_), S(0)));
  }

  /// ClosestPointProjection::resolve on the device: the muscles' axes out of the bones, the meshes'
  /// bounds, the skip's drift, then every fat point out of the muscles and bones.
  void resolve() {
    const S off = S(collision_.offset);
    for_each(device_.policy, capsule_count_,
             detail::CapsulesAt<S>{Device::ptr(capsule_specs_), current_poses(), Device::ptr(capsules_)});
    const Span<const detail::FlatCapsule<S>> caps{Device::ptr(capsules_), capsule_count_};
    std::size_t muscle_tissue = 0;
    visit([&](const auto& t, std::size_t i) {
      if constexpr (detail::has_surface<std::decay_t<decltype(t)>>::value)
        if (const auto* surf = t.surface())
          for_each(device_.policy, surf->muscle_count(),
                   detail::AxisOutOfBones<S>{surf->model(arrays_[i]), caps, Device::ptr(clearance_[muscle_tissue++]),
                                             off, points(Device::ptr(q_), i), points(Device::ptr(v_), i),
                                             arrays_[i](t.inverse_mass()), current_poses()});
    });
    for_each(device_.policy, mesh_count_, detail::MeshBounds<S>{Device::ptr(meshes_)});
    for_each(device_.policy, slab_count_,
             detail::SlabBounds<S>{Device::ptr(meshes_), Device::ptr(slab_mesh_), Device::ptr(slab_local_)});
    const bool use = collision_.bound_steps > 0;
    const bool fresh = !use || age_ < 0 || age_ >= collision_.bound_steps;
    if (use) {
      for_each(device_.policy, watched_count_,
               detail::WatchedMoves<S>{Device::ptr(watched_), Device::ptr(watched_then_), Device::ptr(watched_moved_),
                                       fresh});
      for_each(
          device_.policy, 1,
          detail::LargestMoves<S>{Device::ptr(watched_moved_), watched_muscles_, watched_count_, Device::ptr(drift_)});
      if (fresh) age_ = 0;
      ++age_;
    }
    S* const bound = Device::ptr(bound_at_);
    const Points<S> at = points_in_blocks(bound + 2 * fat_points_, fat_points_);
    index first = 0;
    visit([&](const auto& t, std::size_t i) {
      if constexpr (detail::is_fat<std::decay_t<decltype(t)>>::value) {
        const index n = t.point_count();
        for_each(
            device_.policy, n,
            detail::FatProjection<detail::FlatMesh<S>, detail::FlatCapsule<S>, S>{{Device::ptr(meshes_), mesh_count_},
                                                                                  caps,
                                                                                  off,
                                                                                  points(Device::ptr(q_), i),
                                                                                  points(Device::ptr(v_), i),
                                                                                  arrays_[i](t.inverse_mass()),
                                                                                  use ? bound + 2 * first : nullptr,
                                                                                  use ? at.sub(first, n) : Points<S>{},
                                                                                  use && fresh,
                                                                                  Device::ptr(drift_)});
        first += n;
      }
    });
  }

  /// The energy check of Scene (docs/model.md, "Instability") on the device's energy e; a failure
  /// downloads the state, so that the host scene names its element.
  void check(const SceneEnergy<S>& e) {
    const SceneOptions<S>& o = host_.options();
    bool finite = detail::is_finite_hd(e.total());
    S excess = 0, bound = 0;
    if (finite) {
      std::tie(excess, bound) = bound_.check(e, o.dt, S(o.check_interval), o.energy_tolerance);
      finite = detail::is_finite_hd(bound_.active_work);
    }
    if (finite && !(excess > bound)) return;
    download();
    if (!finite) host_.throw_nonfinite();
    host_.throw_energy_rise(excess, bound);
  }

  template <class T>
  using buffer = typename Device::template buffer<T>;

  host_scene host_;
  Integrator integrator_;
  Collision collision_;
  Device device_;
  buffer<S> q_, v_, scratch_, poses_, current_poses_, tau_, work_, skeleton_energy_;
  buffer<kernels::JointData<S>> joints_;
  buffer<kernels::BoneData<S>> bones_;
  buffer<index> dof_joint_;
  std::vector<S*> scratch_ptr_;
  std::vector<DeviceArrays<Device>> arrays_;
  std::array<index, sizeof...(Tissues) + 1>
      offset_{};  ///< tissue i's values start at offset_[i]; the joints at the last
  S time_ = 0;
  index steps_ = 0;
  detail::EnergyBound<S> bound_;
  // ClosestPointProjection's device form (build_projection)
  buffer<detail::CapsuleSpec<S>> capsule_specs_;
  buffer<detail::FlatCapsule<S>> capsules_;
  buffer<detail::FlatMesh<S>> meshes_;
  buffer<S> slab_box_, slab_radius2_, watched_then_, watched_moved_, drift_;
  buffer<S> bound_at_;  ///< per fat point 2 bounds, then where they were taken (3 blocks)
  buffer<index> slab_mesh_, slab_local_;
  buffer<detail::WatchedPoint<S>> watched_;
  std::vector<buffer<S>> clearance_;  ///< per muscle tissue with a surface: each muscle's rest radius
  index capsule_count_ = 0, mesh_count_ = 0, slab_count_ = 0, watched_muscles_ = 0, watched_count_ = 0, fat_points_ = 0;
  int age_ = -1;  ///< steps since the fat points' bounds were taken; < 0: not yet
};

}  // namespace sinew
