// DeviceScene: a scene whose state, tissue arrays and skeleton live in a device's memory and whose
// step runs there, every pass a kernel under the device's policy; downloads bring the state back
// into a host Scene, for output and inspection.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <tuple>
#include <type_traits>
#include <unordered_map>
#include <utility>
#include <vector>

#include "sinew/collide/none.hpp"
#include "sinew/core/error.hpp"
#include "sinew/exec/serial.hpp"
#include "sinew/kernels/skeleton.hpp"
#include "sinew/scene/scene.hpp"

namespace sinew {

/// Host memory as a DeviceScene's device, under the host policy Exec: the device path run on the
/// CPU (the device checks of tests/cuda where no GPU is). A device offers `policy`, `buffer<T>`
/// and static `upload`, `download` and `ptr` (docs/concepts/execution.md); CudaDevice
/// (exec/cuda.hpp) is the GPU's.
template <class Exec = Serial>
struct HostDevice {
  Exec policy;
  template <class T>
  using buffer = std::vector<T>;
  template <class T>
  static buffer<T> upload(const std::vector<T>& host) {
    return host;
  }
  template <class T>
  static std::vector<T> download(const buffer<T>& b) {
    return b;
  }
  template <class T>
  static T* ptr(buffer<T>& b) {
    return b.data();
  }
};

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
  template <class T>
  T* operator()(const std::vector<T>& host) const {
    const auto it = entries_.find(&host);
    detail::require(it != entries_.end(),
                    "DeviceArrays: a kernel reads an array that the tissue's visit_arrays does not list");
    return static_cast<T*>(it->second.device);
  }

  /// Uploads again the arrays that no kernel writes (after the tissue's parameters changed on
  /// the host: an activation), leaving the kernels' own (warm starts) as the device has them.
  template <class Tissue>
  void upload_parameters(const Tissue& tissue) {
    tissue.visit_arrays([&](auto& host, bool written) {
      if (written) return;
      Entry& e = entries_.at(&host);
      e.device = e.upload(&host);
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
    std::function<void*(const void*)> upload;  ///< returns the new copy's address
    std::function<void(void*)> download;
  };

  template <class V>
  void add(const V& host) {
    using T = typename V::value_type;
    using Buffer = typename Device::template buffer<T>;
    auto buffer = std::make_shared<Buffer>(Device::upload(host));
    Entry e;
    e.device = Device::ptr(*buffer);
    e.buffer = buffer;
    e.upload = [buffer](const void* h) {
      *buffer = Device::upload(*static_cast<const V*>(h));
      return static_cast<void*>(Device::ptr(*buffer));
    };
    e.download = [buffer](void* h) {
      const std::vector<T> values = Device::download(*buffer);
      std::copy(values.begin(), values.end(), static_cast<V*>(h)->begin());
    };
    entries_[&host] = std::move(e);
  }

  std::unordered_map<const void*, Entry> entries_;
};

namespace detail {

template <class T, class = void>
struct has_visit_arrays : std::false_type {};
template <class T>
struct has_visit_arrays<T, std::void_t<decltype(std::declval<const T&>().visit_arrays(
                               std::declval<void (*)(const std::vector<typename T::scalar>&, bool)>()))>>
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
/// The tissues must list their arrays (`visit_arrays`: SpringMuscle, ShapeMatchingSkin). Collision
/// rules do not run on a device yet: a DeviceScene steps without one (NoCollision).
template <class Device, class Integrator, class... Tissues>
class DeviceScene {
 public:
  using scalar = typename detail::first_scalar<Tissues...>::type;
  using S = scalar;
  using host_scene = BasicScene<S, Integrator, NoCollision, Serial, Tissues...>;
  using vec3 = Eigen::Matrix<S, 3, 1>;

  static_assert((detail::has_visit_arrays<Tissues>::value && ...),
                "sinew::DeviceScene: a tissue does not list its arrays (visit_arrays), so they cannot be copied to "
                "the device; SpringMuscle and ShapeMatchingSkin do");
  static_assert(sizeof(Pose<S>) == 18 * sizeof(S), "sinew::DeviceScene: a Pose must be 18 packed scalars");

  /// Builds the host scene (which checks every input; InvalidInput), then copies its state,
  /// skeleton and tissues to the device.
  DeviceScene(Skeleton<S> skeleton, SceneOptions<S> options, Tissues... tissues, Integrator integrator = {},
              Device device = {})
      : host_(std::move(skeleton), options, std::move(tissues)..., integrator),
        integrator_(integrator),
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
    bound_.reset(host_.energy(), host_.energy_scale());
  }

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
    integrator_.step(*this, device_.policy, time_, host_.options().dt,
                     Workspace<S>{scratch_ptr_.data(), Integrator::scratch_arrays, host_.dof_count()});
    time_ += host_.options().dt;
    ++steps_;
    const SceneOptions<S>& o = host_.options();
    if (o.check_interval > 0 && steps_ % o.check_interval == 0) check();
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
    const std::vector<S> sk = Device::download(skeleton_energy_);
    SceneEnergy<S> e;
    e.kinetic = sk[0], e.gravity = sk[1], e.limits = sk[2];
    visit([&](const auto& t, std::size_t i) {
      e.add(t.energy(device_.policy, points(q, i), points(v, i), g, arrays_[i]));
    });
    e.active_work = bound_.active_work;
    return e;
  }

  // --- transfers ---

  /// Copies the state, and the tissues' kernel-written arrays (rotations), into the host scene,
  /// whose poses and muscle surfaces then follow it; returns that scene.
  const host_scene& download() {
    const std::vector<S> q = Device::download(q_), v = Device::download(v_);
    host_.load_state(q.data(), v.data(), time_, steps_);
    visit([&](const auto& t, std::size_t i) { arrays_[i].download_written(t); });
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

  /// Where the joint angles start in the flat state.
  index joint_offset() const { return offset_.back(); }
  template <class T>
  Points<T> points(T* base, std::size_t i) const {
    return points_in_blocks(base + offset_[i], (offset_[i + 1] - offset_[i]) / 3);
  }

  /// The energy check of Scene (docs/model.md, "Instability") on the device's energy; a failure
  /// downloads the state, so that the host scene names its element.
  void check() {
    const SceneOptions<S>& o = host_.options();
    const SceneEnergy<S> e = energy();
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
  Device device_;
  buffer<S> q_, v_, scratch_, poses_, tau_, work_, skeleton_energy_;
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
};

}  // namespace sinew
