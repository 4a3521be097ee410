// Scene: the composition of a skeleton, tissue models, an integrator, a collision rule and an
// execution policy, chosen at compile time, and the step that runs them in order. The policy says
// where the state lives: host memory (Serial, OpenMP), or a memory space of its own (HostDevice,
// CudaDevice), whose passes are kernels over its buffers, with a host mirror that copies follow.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "sinew/collide/concept.hpp"
#include "sinew/core/arrays.hpp"
#include "sinew/core/error.hpp"
#include "sinew/core/math.hpp"
#include "sinew/core/view.hpp"
#include "sinew/exec/concept.hpp"
#include "sinew/exec/memory.hpp"
#include "sinew/exec/serial.hpp"
#include "sinew/integrate/concept.hpp"
#include "sinew/kernels/skeleton.hpp"
#include "sinew/kernels/surface.hpp"
#include "sinew/skeleton/drive.hpp"
#include "sinew/skeleton/skeleton.hpp"
#include "sinew/tissue/concept.hpp"

namespace sinew {

/// Run-time settings of a scene.
template <class S>
struct SceneOptions {
  S dt = S(1e-4);                                     ///< time step [s], > 0
  Eigen::Matrix<S, 3, 1> gravity = {0, 0, S(-9.81)};  ///< [m/s^2]
  /// Check for NaN/Inf and energy blow-up every this many steps, >= 1 (checks cannot be turned
  /// off: a large interval makes them rare; BasicScene::verify() checks between them).
  index check_interval = 1;
  /// Allowed rise of energy beyond the active work, as a fraction of the energy scale
  /// (docs/model.md, "Instability").
  S energy_tolerance = S(0.5);
};

/// Energy of the whole scene [J], and the work the actuators have done since the start.
template <class S>
struct SceneEnergy {
  S kinetic = 0, elastic = 0, gravity = 0, limits = 0;
  S active_work = 0;       ///< the actuators' work since the energy reference, at the last check [J]
  S active_power = 0;      ///< the actuators' power at this state [W]
  S drive_power = 0;       ///< the joint drives' and external torques' part of it [W]
  S active_potential = 0;  ///< the tissues' contraction potential, sum_j t_j l_j (TissueEnergy) [J]
  S total() const { return kinetic + elastic + gravity + limits; }
  /// Adds a tissue's terms.
  void add(const TissueEnergy<S>& t) {
    kinetic += t.kinetic;
    elastic += t.elastic;
    gravity += t.gravity;
    active_power += t.active_power;
    active_potential += t.active_potential;
  }
};

namespace detail {

/// The blow-up bound of docs/model.md, "Instability": the energy may rise above its start by the
/// actuators' work and the collision rule's, plus `tolerance` times the energy in play. The
/// tissues' contraction forces, held over each step, do the work `-sum_j t_j dl_j`: the fall of
/// their potential `sum_j t_j l_j` plus the work of each change of tension at fixed lengths
/// (`tension_work`, counted at every step's start), exact on every step whatever the velocities.
/// The drives' work is the trapezoid rule on their power over the checked steps.
template <class S>
struct EnergyBound {
  SceneEnergy<S> start;
  S drive_power = 0, drive_work = 0, tension_work = 0, active_work = 0, constraint_work = 0, scale = 1;

  /// Takes e as the start, with the energy scale `energy_scale`; the work done so far is reset.
  void reset(const SceneEnergy<S>& e, S energy_scale) {
    start = e;
    start.active_work = 0;
    drive_power = e.drive_power;
    drive_work = tension_work = active_work = constraint_work = 0;
    scale = energy_scale;
  }
  /// Adds the drives' work since the last check (`steps` steps of dt ago) at the energy e now,
  /// and returns {excess, bound}: the state is unstable where excess > bound.
  std::pair<S, S> check(const SceneEnergy<S>& e, S dt, S steps, S tolerance) {
    using std::abs;
    drive_work += S(0.5) * (drive_power + e.drive_power) * dt * steps;
    drive_power = e.drive_power;
    active_work = drive_work + tension_work - (e.active_potential - start.active_potential);
    const S excess = (e.total() - start.total()) - active_work - constraint_work;
    // the integrator's error grows with the energy in play: the scale, plus what the
    // actuators and the collision rule have put in
    return {excess, tolerance * (scale + abs(active_work) + abs(constraint_work))};
  }
};

/// A collision rule's part of a step: resolve() moves points, and what that changes in the energy
/// and the contraction potential (a tension's work on a point the rule moves back is undone with
/// it) is work done on the scene, measured on the checked steps (on the others it counts towards
/// the tolerance); returns the energy after it where the step is checked.
template <class S, class Energy, class Resolve>
std::optional<SceneEnergy<S>> resolve_measured(bool checked, EnergyBound<S>& bound, const Energy& energy,
                                               const Resolve& resolve) {
  if (!checked) {
    resolve();
    return std::nullopt;
  }
  const SceneEnergy<S> e = energy();
  const S before = e.total() + e.active_potential;
  resolve();
  const SceneEnergy<S> after = energy();
  bound.constraint_work += after.total() + after.active_potential - before;
  return after;
}

template <class T, class = void>
struct scalar_of {
  using type = double;  // not a tissue: the scene's static_assert names the problem
};
template <class T>
struct scalar_of<T, std::void_t<typename T::scalar>> {
  using type = typename T::scalar;
};
template <class... T>
struct first_scalar {
  using type = double;
};
template <class T, class... R>
struct first_scalar<T, R...> : scalar_of<T> {};

/// Whether a collision rule's passes run over a memory space's buffers (`runs_on_device = true`):
/// NoCollision (no passes) and ClosestPointProjection.
template <class C, class = void>
struct rule_runs_on_device : std::bool_constant<!C::active> {};
template <class C>
struct rule_runs_on_device<C, std::enable_if_t<C::runs_on_device>> : std::true_type {};

/// What a scene in a memory space (HostDevice, CudaDevice) keeps there: the flat state, the
/// integrator's scratch, the bone poses, torques and the skeleton's arrays, and each tissue's
/// arrays (DeviceArrays). Nothing for a scene in host memory.
template <class Device, class S, bool = is_memory_space<Device>::value>
struct DeviceState {};
template <class Device, class S>
struct DeviceState<Device, S, true> {
  template <class T>
  using buffer = typename Device::template buffer<T>;
  buffer<S> q, v, scratch, poses, current_poses, tau, work, skeleton_energy;
  buffer<kernels::JointData<S>> joints;
  buffer<kernels::BoneData<S>> bones;
  buffer<index> dof_joint;
  std::vector<S*> scratch_ptr;
  std::vector<DeviceArrays<Device>> arrays;
};

/// A member that makes its owner neither copyable nor movable where `pinned` (a scene in a memory
/// space: its tissues' copies there are found by the address of the host vectors).
template <bool pinned>
struct PinnedIf {};
template <>
struct PinnedIf<true> {
  PinnedIf() = default;
  PinnedIf(const PinnedIf&) = delete;
  PinnedIf& operator=(const PinnedIf&) = delete;
};
}  // namespace detail

/// A scene over scalar S. The flat state holds, in order, each tissue's points as x, y and z
/// blocks, then the skeleton's joint angles; its velocities mirror it.
///
/// One step runs, in the order of DESIGN.md section 1: activation (set by the caller before
/// the step) -> muscle forces -> joint torques -> skeleton dynamics -> muscle axis update, all
/// inside the integrator's force evaluations, then the collision rule, then the diagnostics.
///
/// Exec is a host policy (Serial, OpenMP: the state is in host memory, and every accessor reads
/// it), or a memory space with a policy of its own (HostDevice<P>, CudaDevice). Then the state, the
/// skeleton's arrays and every tissue's arrays (`visit_arrays`) live in the space's buffers and
/// each pass of the step is a kernel over them (the skeleton's in one thread,
/// kernels::SkeletonModel). The scene's tissues, state and poses on the host are a mirror:
/// `download()` copies the space's state into it, `update_tissue` changes a tissue and copies
/// its parameters back, and every read-only accessor reads the mirror. Nothing else crosses
/// between the checks' few sums.
template <class S, class Integrator, class Collision, class Exec, class... Tissues>
class BasicScene {
  /// Whether the state lives in a memory space of its own (HostDevice, CudaDevice).
  static constexpr bool on_device = detail::is_memory_space<Exec>::value;
  using Policy = typename detail::kernel_policy<Exec>::type;

  static_assert(std::is_floating_point_v<S>, "sinew::Scene: the scalar must be float or double");
  static_assert(is_integrator_v<Integrator, S>,
                "sinew::Scene: the first policy is not an Integrator. It must be a trivially copyable type "
                "with `static constexpr int scratch_arrays` and `step(system, exec, t, dt, workspace)`; "
                "see docs/concepts/integrator.md");
  static_assert(is_collision_rule_v<Collision>,
                "sinew::Scene: the second policy is not a Collision rule. It must be a trivially copyable type "
                "with `static constexpr bool active`; see docs/concepts/collision.md");
  static_assert(is_execution_policy_v<Policy>,
                "sinew::Scene: the third policy is not an Execution policy or a memory space with one. "
                "`for_each(exec, n, kernel)` and `reduce(exec, n, zero, term)` must be found for it; see "
                "docs/concepts/execution.md");
  static_assert(on_device || !runs_on_device_v<Exec>,
                "sinew::Scene: the execution policy runs kernels on device memory (Cuda) and names no memory: "
                "give the scene the memory space that holds its buffers, Scene<Integrator, Collision, CudaDevice, "
                "Tissues...> (sinew/exec/cuda.hpp); see docs/concepts/execution.md");
  static_assert(!on_device || (tissue_capabilities<Tissues>::device_arrays && ...),
                "sinew::Scene: in a memory space, a tissue must list its arrays (visit_arrays), so that they can be "
                "copied there; SpringMuscle and ShapeMatchingSkin do");
  static_assert(!on_device || detail::rule_runs_on_device<Collision>::value,
                "sinew::Scene: in a memory space, the collision rule's passes must run there (runs_on_device): "
                "NoCollision and ClosestPointProjection do");
  static_assert(!on_device || sizeof(Pose<S>) == 18 * sizeof(S),
                "sinew::Scene: in a memory space, a Pose must be 18 packed scalars");
  static_assert((is_tissue_v<Tissues> && ...),
                "sinew::Scene: a tissue argument is not a Tissue model; see docs/concepts/tissue.md");
  static_assert((std::is_same_v<typename detail::scalar_of<Tissues>::type, S> && ...),
                "sinew::Scene: every tissue must use the scene's scalar type");

 public:
  using scalar = S;
  using vec3 = Eigen::Matrix<S, 3, 1>;
  using integrator_type = Integrator;
  static constexpr std::size_t tissue_count = sizeof...(Tissues);
  /// Where the state lives: the memory space Exec, or HostMemory.
  using memory_type = std::conditional_t<on_device, Exec, HostMemory>;

  /// Builds the scene at its initial pose. Throws InvalidInput for bad options or for tissues
  /// that do not fit the skeleton.
  BasicScene(Skeleton<S> skeleton, SceneOptions<S> options, Tissues... tissues, Integrator integrator = {},
             Collision collision = {}, Exec exec = {})
      : skeleton_(std::move(skeleton)),
        tissues_(std::move(tissues)...),
        options_(options),
        integrator_(integrator),
        collision_(collision),
        exec_(exec) {
    detail::require(std::isfinite(double(options_.dt)) && options_.dt > 0,
                    "SceneOptions: dt must be > 0, got " + std::to_string(options_.dt));
    detail::require(options_.gravity.allFinite(), "SceneOptions: gravity must be finite");
    detail::require(options_.check_interval >= 1,
                    "SceneOptions: check_interval must be >= 1, got " + std::to_string(options_.check_interval) +
                        " (checks cannot be turned off; a large interval makes them rare)");
    detail::require(options_.energy_tolerance > 0, "SceneOptions: energy_tolerance must be > 0");
    // lay out the flat state
    index off = 0;
    for_each_tissue([&](auto& t, std::size_t i) {
      offset_[i] = off;
      point_counts_[i] = t.point_count();
      for (index c = 0; c < 3; ++c) block_lengths_[3 * i + std::size_t(c)] = t.point_count();
      off += 3 * t.point_count();
    });
    joint_offset_ = off;
    n_ = off + skeleton_.dof_count();
    // one decision for every pass of the step (OpenMP: all serial or all parallel, by the points)
    if constexpr (!on_device && detail::has_step_policy<Exec>::value)
      exec_ = detail::step_policy_for(exec_, point_count());
    q_.assign(static_cast<std::size_t>(n_), S(0));
    v_.assign(static_cast<std::size_t>(n_), S(0));
    if constexpr (!on_device) {
      // the integrator's arrays each from a cache line, as the state's (AlignedVector)
      const index stride = lines_of<S>(n_) * index(values_per_line<S>);
      scratch_.assign(static_cast<std::size_t>(Integrator::scratch_arrays * stride), S(0));
      for (int k = 0; k < Integrator::scratch_arrays; ++k) scratch_ptr_.push_back(scratch_.data() + k * stride);
    }
    poses_.resize(static_cast<std::size_t>(skeleton_.bone_count()));
    current_poses_.resize(poses_.size());
    tau_.assign(static_cast<std::size_t>(skeleton_.dof_count()), S(0));
    const auto dofs = static_cast<std::size_t>(skeleton_.dof_count());
    paths_.resize(dofs), prescribed_.assign(dofs, 0), external_tau_.assign(dofs, S(0)), drive_tau_.assign(dofs, S(0));
    // initial pose, then the tissues on it
    skeleton_.initial_state(q_.data() + joint_offset_, v_.data() + joint_offset_);
    skeleton_.forward(q_.data() + joint_offset_, v_.data() + joint_offset_, poses_.data());
    for_each_tissue([&](auto& t, std::size_t i) {
      t.bind(skeleton_);
      t.initial_state(poses_.data(), points(q_.data(), i), points(v_.data(), i));
    });
    constrain_host(StateView<S>{q_.data(), v_.data(), n_});
    current_poses_ = poses_;
    const SceneEnergy<S> e0 = energy();
    bound_.reset(e0, compute_energy_scale(e0));
    if constexpr (on_device) upload_scene();
  }

  // --- the System concept (what an integrator drives; in a memory space, its pointers) ---

  /// The state the integrator steps: host memory, or the memory space's buffers.
  StateView<S> state() {
    if constexpr (on_device)
      return {Exec::ptr(dev_.q), Exec::ptr(dev_.v), n_};
    else
      return {q_.data(), v_.data(), n_};
  }
  /// The host state (in a memory space: its mirror, as of the last download()), read-only.
  ConstStateView<S> state() const { return {q_.data(), v_.data(), n_}; }
  index dof_count() const { return n_; }

  /// Sets every attached point from the bones' poses at state s.
  void constrain(StateView<S> s) {
    if constexpr (on_device) {
      for_each(exec_.policy, 1,
               kernels::SkeletonForward<S>{model(), s.q + joint_offset_, s.v + joint_offset_, device_poses(), nullptr});
      for_each_tissue([&](auto& t, std::size_t i) {
        t.constrain(exec_.policy, device_poses(), points(s.q, i), points(s.v, i), dev_.arrays[i]);
      });
    } else {
      constrain_host(s);
    }
  }

  /// Accelerations a of every degree of freedom at state s and time t: the bones' poses, the
  /// tissues' forces and the torques of their attachments, then the skeleton's dynamics.
  void accelerations(S t, ConstStateView<S> s, S* a) {
    const S* th = s.q + joint_offset_;
    const S* dth = s.v + joint_offset_;
    const vec3& g = options_.gravity;
    if constexpr (on_device) {
      S* const tau = Exec::ptr(dev_.tau);
      for_each(exec_.policy, 1, kernels::SkeletonForward<S>{model(), th, dth, device_poses(), tau});
      for_each_tissue([&](const auto& tissue, std::size_t i) {
        const Points<const S> x = points(s.q, i), v = points(s.v, i);
        tissue.accelerations(exec_.policy, dev_.arrays[i], t, x, v, points(a, i), g);
        tissue.attachment_torques(exec_.policy, dev_.arrays[i], model(), device_poses(), x, v, tau);
      });
      for_each(exec_.policy, 1,
               kernels::SkeletonAccelerations<S>{model(), device_poses(), th, dth, tau, g(0), g(1), g(2),
                                                 a + joint_offset_, Exec::ptr(dev_.work)});
    } else {
      skeleton_.forward(th, dth, poses_.data());
      std::fill(tau_.begin(), tau_.end(), S(0));
      // muscle forces, and the torques their attachments put on the joints
      for_each_tissue([&](auto& tissue, std::size_t i) {
        const Points<const S> x = points(s.q, i), v = points(s.v, i);
        tissue.accelerations(exec_, t, x, v, points(a, i), g);
        tissue.attachment_forces(x, v, [&](index bone, const vec3& p, const vec3& f) {
          skeleton_.add_point_force(poses_.data(), bone, p, f, tau_.data());
        });
      });
      for (std::size_t d = 0; d < tau_.size(); ++d) tau_[d] += external_tau_[d];
      // skeleton dynamics; a prescribed joint moves along its path (zero acceleration between its
      // knots), and the drive's torque that holds it is its row's inverse dynamics
      if (any_prescribed_) {
        for (std::size_t d = 0; d < prescribed_.size(); ++d)
          if (prescribed_[d]) a[joint_offset_ + index(d)] = S(0);
        skeleton_.accelerations_prescribed(poses_.data(), th, dth, g, tau_.data(), prescribed_.data(),
                                           a + joint_offset_, drive_tau_.data());
      } else {
        skeleton_.accelerations(poses_.data(), th, dth, g, tau_.data(), a + joint_offset_);
      }
    }
  }

  // --- stepping ---

  /// Advances the scene by one step of dt. Throws Unstable if the checked state is not finite
  /// or its energy rose beyond the bound.
  void step() {
    begin_tensions();
    if constexpr (collision_stateful) collision_.begin_step(*this, collision_state_);
    integrator_.step(*this, integrator_exec(), time_, options_.dt,
                     Workspace<S>{scratch_pointers(), Integrator::scratch_arrays, n_});
    if (any_prescribed_) follow_paths(time_ + options_.dt);
    // the bone poses and derived geometry (muscle surfaces) follow the new state, then the collision rule
    follow_state();
    const bool checked = (steps_ + 1) % options_.check_interval == 0;
    std::optional<SceneEnergy<S>> after;  // the energy after the rule, where the step is checked
    if constexpr (Collision::active)
      after = detail::resolve_measured(
          checked, bound_, [&] { return energy_now(); }, [&] { resolve_collisions(); });
    time_ += options_.dt;
    ++steps_;
    if (checked) check(after ? *after : energy_now());
  }

  /// Replaces the state with n = dof_count() positions q and velocities v (a state stepped
  /// elsewhere), and the clock with `time` and `steps`; the bone poses and the derived geometry
  /// (muscle surfaces) follow it (in a memory space: copied there, and followed there too). The
  /// energy bound keeps its reference and work.
  void load_state(const S* q, const S* v, S time, index steps) {
    std::copy(q, q + n_, q_.begin());
    std::copy(v, v + n_, v_.begin());
    time_ = time;
    steps_ = steps;
    checked_at_ = steps - steps % options_.check_interval;  // as if the regular checks had run
    follow_state_host();
    if constexpr (on_device) {
      detail::upload_from<Exec, S>(dev_.q, q_.data(), n_);
      detail::upload_from<Exec, S>(dev_.v, v_.data(), n_);
      follow_state();
    }
  }

  // --- joint drives (docs/model.md, "Joint drives"; host memory) ---

  /// Prescribes joint j's angle along `path` from now on: the joint is put on the path at the
  /// scene's time, moves with the path's rate between its knots, and is set on it at the end of
  /// every step; the other joints, the muscles and the fat move as usual, and drive_torque(j) is
  /// the torque that holds it (the inverse dynamics of its row). The energy bound counts the
  /// drive's work (its power, and the jump of its rate at a knot), and restarts here. Throws
  /// InvalidInput for a joint out of range or fixed.
  void prescribe(index j, JointPath<S> path) {
    static_assert(!on_device, "sinew::Scene::prescribe: joint drives run in host memory (Serial, OpenMP)");
    const index d = driven_dof(j, "prescribe");
    paths_[std::size_t(d)] = std::move(path);
    prescribed_[std::size_t(d)] = 1;
    any_prescribed_ = true;
    follow_paths(time_);
    follow_state_host();
    reset_energy_reference();
  }
  /// Lets joint j move freely again (its drive's torque 0 from the next evaluation).
  void release(index j) {
    const index d = driven_dof(j, "release");
    prescribed_[std::size_t(d)] = 0;
    paths_[std::size_t(d)].reset();
    drive_tau_[std::size_t(d)] = S(0);
    any_prescribed_ = std::any_of(prescribed_.begin(), prescribed_.end(), [](unsigned char p) { return p != 0; });
  }
  /// Applies an external torque tau [N m] about joint j from the next evaluation on (0 removes
  /// it): a motor, a load; its work counts in the energy bound as the actuators' does.
  void set_joint_torque(index j, S tau) {
    static_assert(!on_device, "sinew::Scene::set_joint_torque: joint drives run in host memory (Serial, OpenMP)");
    detail::require_lazy(std::isfinite(double(tau)), [&] {
      return "set_joint_torque: the torque must be finite, got " + std::to_string(double(tau));
    });
    const index d = driven_dof(j, "set_joint_torque");
    external_tau_[std::size_t(d)] = skeleton_.joint_ratio(j) * tau;  // a coupled joint's torque on its dof
  }
  /// The torque [N m] about joint j that its drive applied at the last force evaluation (0 where the
  /// joint is not prescribed).
  S drive_torque(index j) const {
    const index d = driven_dof(j, "drive_torque");
    return drive_tau_[std::size_t(d)] / skeleton_.joint_ratio(j);
  }
  /// The torque [N m] about joint j that it needs now, beyond the tissues' torques, for the
  /// angular acceleration `acceleration` [rad/s^2], the other joints moving freely: the inverse
  /// dynamics of its row, what set_joint_torque would apply for it (the external torques now are
  /// left out; those of other joints count). Throws InvalidInput for a joint out of range or
  /// fixed, or a non-finite acceleration.
  S torque_for(index j, S acceleration) const {
    static_assert(!on_device, "sinew::Scene::torque_for: joint drives run in host memory (Serial, OpenMP)");
    const index d = driven_dof(j, "torque_for");
    detail::require_lazy(std::isfinite(double(acceleration)), [&] {
      return "torque_for: the acceleration must be finite, got " + std::to_string(double(acceleration));
    });
    const std::vector<Pose<S>> p = poses();
    std::vector<S> tau = tissue_torques(p.data()), a(tau.size(), S(0)), drive(tau.size(), S(0));
    for (std::size_t k = 0; k < tau.size(); ++k)
      if (k != std::size_t(d)) tau[k] += external_tau_[k];
    std::vector<unsigned char> held(prescribed_);  // prescribed joints move along their paths: 0 between knots
    held[std::size_t(d)] = 1;
    const S r = skeleton_.joint_ratio(j);
    a[std::size_t(d)] = acceleration / r;
    skeleton_.accelerations_prescribed(p.data(), joints_q(), joints_v(), options_.gravity, tau.data(), held.data(),
                                       a.data(), drive.data());
    return drive[std::size_t(d)] / r;
  }
  /// Whether joint j is prescribed.
  bool prescribed(index j) const { return prescribed_[std::size_t(driven_dof(j, "prescribed"))] != 0; }

  // --- transfers (a memory space's; under a host policy they copy nothing) ---

  /// Copies the state and the tissues' kernel-written arrays (rotations, muscle surfaces) from the
  /// memory space into the host mirror, whose bone poses then follow it; returns the scene, whose
  /// accessors read the mirror. Under a host policy, the state is the host's already.
  const BasicScene& download() {
    if constexpr (on_device) {
      detail::download_into<Exec, S>(dev_.q, q_.data(), n_);
      detail::download_into<Exec, S>(dev_.v, v_.data(), n_);
      for_each_tissue([&](const auto& t, std::size_t i) { dev_.arrays[i].download_written(t); });
      skeleton_.forward(joints_q(), joints_v(), current_poses_.data());
    }
    return *this;
  }

  /// Changes tissue I with f(tissue) (an activation: `set_activation`); in a memory space, then
  /// copies the tissue's parameters there (the arrays its kernels read but do not write).
  template <std::size_t I, class F>
  void update_tissue(F&& f) {
    auto& t = std::get<I>(tissues_);
    f(t);
    if constexpr (on_device) dev_.arrays[I].upload_parameters(t);
  }

  /// Steps until `duration` more seconds have passed (rounded to whole steps). Throws
  /// InvalidInput for a duration that is negative or not finite, or that is more steps than an
  /// index holds.
  void advance(S duration) {
    detail::require_lazy(std::isfinite(double(duration)) && duration >= 0, [&] {
      return "advance: the duration must be finite and >= 0, got " + std::to_string(double(duration)) + " s";
    });
    const double steps = std::round(double(duration) / double(options_.dt));
    detail::require_lazy(steps < 9.0e18, [&] {
      return "advance: " + std::to_string(double(duration)) + " s is more steps of dt " +
             std::to_string(double(options_.dt)) + " s than can be counted";
    });
    const auto n = static_cast<index>(steps);
    for (index i = 0; i < n; ++i) step();
  }

  /// Runs the step's checks on the state now, whatever the interval: throws Unstable if the state
  /// is not finite or its energy rose beyond the bound (docs/model.md, "Instability"). A caller
  /// that writes the state between the checked steps (a table, an animation frame) calls it first,
  /// so that nothing from a diverged state is written. Allocates nothing.
  void verify() { check(energy_now()); }

  S time() const { return time_; }
  index step_count() const { return steps_; }
  const SceneOptions<S>& options() const { return options_; }

  // --- access ---

  /// Calls f(tissue, positions, velocities) for every tissue, with mutable views of its host
  /// state (for host collision rules, which move points after the step; in a memory space, the
  /// mirror: load_state copies a changed state there).
  template <class F>
  void visit_tissues(F&& f) {
    for_each_tissue([&](auto& t, std::size_t i) { f(t, points(q_.data(), i), points(v_.data(), i)); });
  }
  /// The same, read-only.
  template <class F>
  void visit_tissues(F&& f) const {
    for_each_tissue([&](const auto& t, std::size_t i) {
      f(t, points(static_cast<const S*>(q_.data()), i), points(static_cast<const S*>(v_.data()), i));
    });
  }
  /// Calls f(tissue, positions, velocities, arrays) for every tissue, with its state in the
  /// scene's memory and the map to its arrays there (WritableHostArrays, or DeviceArrays): what a
  /// rule whose passes are kernels (ClosestPointProjection) runs them over.
  template <class F>
  void visit_tissue_arrays(F&& f) {
    S* const q = state().q;
    S* const v = state().v;
    for_each_tissue([&](const auto& t, std::size_t i) {
      if constexpr (on_device)
        f(t, points(q, i), points(v, i), dev_.arrays[i]);
      else
        f(t, points(q, i), points(v, i), WritableHostArrays{});
    });
  }
  /// Bone poses as of the end of the last step (or construction; in a memory space, the last download).
  const std::vector<Pose<S>>& current_poses() const { return current_poses_; }
  /// The same in the scene's memory, for a rule's kernels.
  const Pose<S>* pose_data() {
    if constexpr (on_device)
      return current_device_poses();
    else
      return current_poses_.data();
  }
  /// The memory space the state lives in (HostMemory under a host policy), for a rule's buffers.
  memory_type memory() const {
    if constexpr (on_device)
      return exec_;
    else
      return {};
  }

  const Skeleton<S>& skeleton() const { return skeleton_; }
  /// The execution policy the scene runs its kernels with (also for collision rules): the one it was given (a
  /// memory space's own), after its decision for the whole step (`step_policy`; for OpenMP, every pass serial or
  /// every pass parallel).
  const Policy& execution() const { return detail::kernel_policy<Exec>::of(exec_); }
  /// The points of every tissue together (what the execution policy's step decision counts).
  index point_count() const {
    index n = 0;
    for (const index c : point_counts_) n += c;
    return n;
  }
  /// What a stateful collision rule keeps between steps (its contacts; see FullCollision).
  const typename detail::collision_state<Collision, S>::type& collision_state() const { return collision_state_; }
  template <std::size_t I>
  auto& tissue() {
    return std::get<I>(tissues_);
  }
  template <std::size_t I>
  const auto& tissue() const {
    return std::get<I>(tissues_);
  }
  /// Positions of tissue I's points.
  template <std::size_t I>
  Points<const S> positions() const {
    return points(q_.data(), I);
  }
  /// Velocities of tissue I's points.
  template <std::size_t I>
  Points<const S> velocities() const {
    return points(v_.data(), I);
  }
  /// Angle [rad] and angular velocity [rad/s] of joint j.
  S joint_angle(index j) const { return skeleton_.joint_state(j, joints_q(), joints_v()).first; }
  S joint_velocity(index j) const { return skeleton_.joint_state(j, joints_q(), joints_v()).second; }
  /// Bone poses at the current state.
  std::vector<Pose<S>> poses() const {
    std::vector<Pose<S>> p(static_cast<std::size_t>(skeleton_.bone_count()));
    skeleton_.forward(joints_q(), joints_v(), p.data());
    return p;
  }
  /// Torque per degree of freedom that the tissues' attachments exert now [N m].
  std::vector<S> muscle_torques() const {
    const std::vector<Pose<S>> p = poses();
    return tissue_torques(p.data());
  }

  /// Energy of the scene now, with the active work done since the start.
  SceneEnergy<S> energy() const {
    const std::vector<Pose<S>> p = poses();
    return energy_at(p.data());
  }
  /// Takes the current state as the start of the energy bound. Call it after changing the
  /// state by hand (state(), visit_tissues), which the bound cannot tell from a blow-up.
  void reset_energy_reference() {
    download();
    const SceneEnergy<S> e0 = energy();
    bound_.reset(e0, compute_energy_scale(e0));
    checked_at_ = steps_;
  }
  /// The energy at the bound's reference: the start, or the last reset_energy_reference().
  const SceneEnergy<S>& energy_reference() const { return bound_.start; }
  /// Energy the collision rule has added since the start, with the contraction potential it
  /// changed (positive when it stretched tissue) [J].
  S constraint_work() const { return bound_.constraint_work; }

  /// The energy scale that the blow-up bound is a fraction of [J].
  S energy_scale() const { return bound_.scale; }

  /// The tissue point with the largest speed, or the fastest joint if the scene has no points:
  /// its description and element (what Unstable names).
  std::pair<std::string, index> fastest_point() const {
    index best = -1;
    S best_speed = -1;
    for_each_tissue([&](const auto& t, std::size_t k) {
      const Points<const S> v = points(v_.data(), k);
      for (index p = 0; p < t.point_count(); ++p) {
        const S sp = v.get(p).squaredNorm();
        if (sp > best_speed) best_speed = sp, best = offset_[k] + p;
      }
    });
    // a scene without tissue points names its fastest joint
    if (best < 0)
      for (index d = 0; d < skeleton_.dof_count(); ++d) {
        const S sp = joints_v()[d] * joints_v()[d];
        if (sp > best_speed) best_speed = sp, best = joint_offset_ + d;
      }
    return best < 0 ? std::pair<std::string, index>{"scene", -1} : locate(best);
  }

  /// Throws Unstable naming the first value of the state that is not finite (or, if all are, the energy).
  [[noreturn]] void throw_nonfinite() const {
    for (index i = 0; i < n_; ++i) {
      const auto u = static_cast<std::size_t>(i);
      if (detail::is_finite_hd(q_[u]) && detail::is_finite_hd(v_[u])) continue;
      const auto [where, element] = locate(i);
      throw Unstable(steps_, where, element,
                     std::string(detail::is_finite_hd(q_[u]) ? "velocity" : "position") + " is not finite");
    }
    throw Unstable(steps_, "scene", -1, "energy is not finite");
  }

  /// Throws Unstable for an energy `excess` above the start and the work done, beyond `bound` [J].
  [[noreturn]] void throw_energy_rise(S excess, S bound) const {
    const auto [where, element] = fastest_point();
    throw Unstable(steps_, where, element,
                   "energy rose " + std::to_string(double(excess)) + " J above the start plus the active work (bound " +
                       std::to_string(double(bound)) +
                       " J); fastest element named; reduce dt below 2/omega of the stiffest spring (docs/model.md)");
  }

 private:
  /// The tissues' attachment torques per dof at the bone poses p (muscle_torques, torque_for).
  std::vector<S> tissue_torques(const Pose<S>* p) const {
    std::vector<S> tau(static_cast<std::size_t>(skeleton_.dof_count()), S(0));
    for_each_tissue([&](const auto& tissue, std::size_t i) {
      tissue.attachment_forces(
          points(q_.data(), i), points(v_.data(), i),
          [&](index bone, const vec3& x, const vec3& f) { skeleton_.add_point_force(p, bone, x, f, tau.data()); });
    });
    return tau;
  }

  template <class F>
  void for_each_tissue(F&& f) {
    for_each_tissue_impl(std::forward<F>(f), std::index_sequence_for<Tissues...>{}, tissues_);
  }
  template <class F>
  void for_each_tissue(F&& f) const {
    for_each_tissue_impl(std::forward<F>(f), std::index_sequence_for<Tissues...>{}, tissues_);
  }
  template <class F, class Tuple, std::size_t... I>
  static void for_each_tissue_impl(F&& f, std::index_sequence<I...>, Tuple& t) {
    (f(std::get<I>(t), I), ...);
  }

  template <class T>
  Points<T> points(T* base, std::size_t i) const {
    return points_in_blocks(base + offset_[i], point_counts_[i]);
  }

  /// The policy the integrator's passes run with: for a policy that splits by runs (OpenMP), the flat state's
  /// layout as runs (each tissue's x, y and z blocks, then the joints), so that each thread updates the values of
  /// the points that the tissue passes gave it.
  Policy integrator_exec() const {
    if constexpr (on_device) {
      return exec_.policy;
    } else if constexpr (detail::has_run_split<Exec>::value) {
      Exec e = exec_;
      e.runs = RunSplit{block_lengths_.data(), index(block_lengths_.size()), n_};
      return e;
    } else {
      return exec_;
    }
  }

  const S* joints_q() const { return q_.data() + joint_offset_; }
  const S* joints_v() const { return v_.data() + joint_offset_; }

  /// Sum of the tissues' energy scales, twice each bone's weight times its reach from the root,
  /// and the initial kinetic and elastic energy.
  S compute_energy_scale(const SceneEnergy<S>& start) const {
    S e = start.kinetic + start.elastic;
    const std::vector<Pose<S>> p = poses();
    for (index b = 1; b < skeleton_.bone_count(); ++b) {
      const BoneSpec<S>& bone = skeleton_.bone(b);
      e += S(2) * bone.mass * options_.gravity.norm() * p[static_cast<std::size_t>(b)].point(bone.com).norm();
    }
    for_each_tissue([&](const auto& t, std::size_t) {
      if constexpr (tissue_capabilities<std::decay_t<decltype(t)>>::energy_scale) e += t.energy_scale();
    });
    return e > 0 ? e : S(1);
  }

  /// Joint j's dof, for a drive; InvalidInput for a joint out of range or fixed.
  index driven_dof(index j, const char* who) const {
    detail::require_lazy(j >= 0 && j < skeleton_.joint_count(), [&] {
      return std::string(who) + ": no joint " + std::to_string(j) + " (the skeleton has " +
             std::to_string(skeleton_.joint_count()) + ")";
    });
    const index d = skeleton_.joint_dof(j);
    detail::require_lazy(d >= 0, [&] {
      return std::string(who) + ": joint '" + skeleton_.joint(j).name + "' is fixed: it has no angle to drive";
    });
    return d;
  }

  /// Sets every prescribed dof on its path at time t (angle and rate). Where a knot lies within the
  /// step just taken, the rate jumps: the energy that changes is the drive's work, and counts.
  void follow_paths(S t) {
    bool knot = false;
    for (std::size_t d = 0; d < paths_.size(); ++d)
      if (prescribed_[d] && paths_[d]->knot_within(t - options_.dt, t)) knot = true;
    const S before = knot ? energy().total() : S(0);
    for (std::size_t d = 0; d < paths_.size(); ++d) {
      if (!prescribed_[d]) continue;
      const S r = skeleton_.joint_ratio(skeleton_.dof_joint(index(d)));
      q_[std::size_t(joint_offset_) + d] = paths_[d]->angle(t) / r;
      v_[std::size_t(joint_offset_) + d] = paths_[d]->rate(t) / r;
    }
    if (knot) bound_.constraint_work += energy().total() - before;
  }

  /// The policy for the host's own passes: the scene's, or Serial for the mirror of a memory space.
  auto host_exec() const {
    if constexpr (on_device)
      return Serial{};
    else
      return exec_;
  }

  S* const* scratch_pointers() {
    if constexpr (on_device)
      return dev_.scratch_ptr.data();
    else
      return scratch_ptr_.data();
  }

  /// constrain() on the host state s.
  void constrain_host(StateView<S> s) {
    using HostExec = decltype(host_exec());
    skeleton_.forward(s.q + joint_offset_, s.v + joint_offset_, poses_.data());
    for_each_tissue([&](auto& t, std::size_t i) {
      // under the scene's policy where the tissue takes one (its passes then split as the others do)
      if constexpr (detail::offers_exec_constrain<std::decay_t<decltype(t)>, HostExec>::value)
        t.constrain(host_exec(), poses_.data(), points(s.q, i), points(s.v, i));
      else
        t.constrain(poses_.data(), points(s.q, i), points(s.v, i));
    });
  }

  /// The energy of the state the step advanced (in a memory space, there; its sums downloaded).
  SceneEnergy<S> energy_now() {
    if constexpr (on_device) {
      const S* q = Exec::ptr(dev_.q);
      const S* v = Exec::ptr(dev_.v);
      const vec3& g = options_.gravity;
      for_each(exec_.policy, 1,
               kernels::SkeletonEnergyTerms<S>{model(), q + joint_offset_, v + joint_offset_, device_poses(), g(0),
                                               g(1), g(2), Exec::ptr(dev_.skeleton_energy)});
      S sk[3];  // kinetic, gravity, limits (no allocation: a checked step downloads them)
      detail::download_into<Exec, S>(dev_.skeleton_energy, sk, 3);
      SceneEnergy<S> e;
      e.kinetic = sk[0], e.gravity = sk[1], e.limits = sk[2];
      for_each_tissue([&](const auto& t, std::size_t i) {
        e.add(t.energy(exec_.policy, points(q, i), points(v, i), g, dev_.arrays[i]));
      });
      e.active_work = bound_.active_work;
      return e;
    } else {
      return energy_at(current_poses_.data());
    }
  }

  // --- a memory space's state (DeviceState) ---

  /// Copies the state, the skeleton's arrays and the tissues' arrays into the memory space.
  void upload_scene() {
    dev_.q = Exec::upload(std::vector<S>(q_.begin(), q_.end()));
    dev_.v = Exec::upload(std::vector<S>(v_.begin(), v_.end()));
    dev_.scratch = Exec::upload(std::vector<S>(static_cast<std::size_t>(Integrator::scratch_arrays * n_), S(0)));
    for (int k = 0; k < Integrator::scratch_arrays; ++k) dev_.scratch_ptr.push_back(Exec::ptr(dev_.scratch) + k * n_);
    dev_.joints = Exec::upload(skeleton_.joint_data());
    dev_.bones = Exec::upload(skeleton_.bone_data());
    dev_.dof_joint = Exec::upload(skeleton_.dof_joints());
    const auto bones = static_cast<std::size_t>(skeleton_.bone_count());
    dev_.poses = Exec::upload(std::vector<S>(18 * bones, S(0)));
    dev_.current_poses = Exec::upload(std::vector<S>(18 * bones, S(0)));
    dev_.tau = Exec::upload(std::vector<S>(static_cast<std::size_t>(skeleton_.dof_count() + 1), S(0)));
    dev_.work = Exec::upload(std::vector<S>(
        static_cast<std::size_t>(kernels::skeleton_scratch_size(skeleton_.bone_count(), skeleton_.dof_count())), S(0)));
    dev_.skeleton_energy = Exec::upload(std::vector<S>(3, S(0)));
    for_each_tissue([&](const auto& t, std::size_t) { dev_.arrays.emplace_back(t); });
    // the poses of the state (the surfaces the host built on them are the space's copies)
    for_each(exec_.policy, 1,
             kernels::SkeletonForward<S>{model(), Exec::ptr(dev_.q) + joint_offset_, Exec::ptr(dev_.v) + joint_offset_,
                                         current_device_poses(), nullptr});
  }

  kernels::SkeletonModel<S> model() {
    return {Exec::ptr(dev_.joints),  Exec::ptr(dev_.bones),  Exec::ptr(dev_.dof_joint),
            skeleton_.joint_count(), skeleton_.bone_count(), skeleton_.dof_count()};
  }
  /// The poses the force evaluations set, and those at the end of the last step, in the memory space.
  Pose<S>* device_poses() { return reinterpret_cast<Pose<S>*>(Exec::ptr(dev_.poses)); }
  Pose<S>* current_device_poses() { return reinterpret_cast<Pose<S>*>(Exec::ptr(dev_.current_poses)); }

  /// energy() with the bone poses `p` of the current state (the step's check takes current_poses_,
  /// which follow_state() has just set, so that it allocates nothing).
  SceneEnergy<S> energy_at(const Pose<S>* p) const {
    SceneEnergy<S> e;
    const SkeletonEnergy<S> sk = skeleton_.energy(p, joints_q(), options_.gravity);
    e.kinetic = sk.kinetic;
    e.gravity = sk.gravity;
    e.limits = sk.limits;
    for_each_tissue([&](const auto& t, std::size_t i) {
      e.add(t.energy(host_exec(), points(q_.data(), i), points(v_.data(), i), options_.gravity));
    });
    // the drives' and the external torques' power
    for (std::size_t d = 0; d < drive_tau_.size(); ++d)
      e.drive_power += (drive_tau_[d] + external_tau_[d]) * joints_v()[d];
    e.active_power += e.drive_power;
    e.active_work = bound_.active_work;
    return e;
  }

  /// Each step's start: the tissues with contraction tensions set them for the step (activation
  /// dynamics, a state-dependent contraction model) and the work of their change joins the bound.
  void begin_tensions() {
    for_each_tissue([&](auto& t, std::size_t i) {
      using T = std::decay_t<decltype(t)>;
      if constexpr (tissue_capabilities<T>::tension) {
        if constexpr (on_device) {
          static_assert(!T::contraction::state_dependent,
                        "sinew::Scene: a contraction model that reads the muscle's length and speed (HillContraction) "
                        "sets its tensions in host memory: run it under Serial or OpenMP");
          if (t.update_tension({}, {}, options_.dt)) {
            dev_.arrays[i].upload_parameters(t);
            bound_.tension_work += t.commit_tension(exec_.policy, points(Exec::ptr(dev_.q), i), dev_.arrays[i]);
          }
        } else {
          const S* q = q_.data();
          const S* v = v_.data();
          if (t.update_tension(points(q, i), points(v, i), options_.dt))
            bound_.tension_work += t.commit_tension(host_exec(), points(q, i));
        }
      }
    });
  }

  /// The bone poses and the tissues' derived geometry (muscle surfaces) follow the state.
  void follow_state() {
    if constexpr (on_device) {
      const S* q = Exec::ptr(dev_.q);
      const S* v = Exec::ptr(dev_.v);
      for_each(
          exec_.policy, 1,
          kernels::SkeletonForward<S>{model(), q + joint_offset_, v + joint_offset_, current_device_poses(), nullptr});
      for_each_tissue([&](const auto& t, std::size_t i) {
        if constexpr (tissue_capabilities<std::decay_t<decltype(t)>>::surface)
          if (const auto* surf = t.surface())
            for_each(exec_.policy, surf->muscle_count(),
                     kernels::UpdateSurfaces<S>{surf->model(dev_.arrays[i]), points(q, i), current_device_poses()});
      });
    } else {
      follow_state_host();
    }
  }
  /// The same on the host state.
  void follow_state_host() {
    skeleton_.forward(joints_q(), joints_v(), current_poses_.data());
    for_each_tissue([&](auto& t, std::size_t i) {
      if constexpr (tissue_capabilities<std::decay_t<decltype(t)>>::after_step)
        t.after_step(current_poses_.data(), points(static_cast<const S*>(q_.data()), i));
    });
  }

  /// NaN/Inf and energy checks after a step, on the energy `e` of the state now (docs/model.md,
  /// "Instability").
  /// In a memory space, a failure downloads the state first, so that the error names its element.
  void check(const SceneEnergy<S>& e) {
    bool finite = detail::is_finite_hd(e.total());
    S excess = 0, bound = 0;
    if (finite) {
      // the active work since the last check: check_interval steps, or fewer after a verify()
      std::tie(excess, bound) = bound_.check(e, options_.dt, S(steps_ - checked_at_), options_.energy_tolerance);
      checked_at_ = steps_;
      finite = detail::is_finite_hd(bound_.active_work);
    }
    if (finite && !(excess > bound)) return;
    download();
    if (!finite) throw_nonfinite();
    throw_energy_rise(excess, bound);
  }

  /// The tissue and element that flat entry i belongs to.
  std::pair<std::string, index> locate(index i) const {
    if (i >= joint_offset_) {
      const index j = skeleton_.dof_joint(i - joint_offset_);
      return {"skeleton, joint '" + skeleton_.joint(j).name + "'", j};
    }
    std::pair<std::string, index> r{"scene", -1};
    for_each_tissue([&](const auto& t, std::size_t k) {
      const index n = t.point_count();
      if (i >= offset_[k] && i < offset_[k] + 3 * n) {
        const index p = (i - offset_[k]) % n;
        r = {t.describe_point(p), p};
      }
    });
    return r;
  }

  Skeleton<S> skeleton_;
  std::tuple<Tissues...> tissues_;
  SceneOptions<S> options_;
  Integrator integrator_;
  static constexpr bool collision_stateful = detail::collision_state<Collision, S>::stateful;
  void resolve_collisions() {
    if constexpr (collision_stateful)
      collision_.resolve(*this, collision_state_);
    else
      collision_.resolve(*this);
  }

  Collision collision_;
  typename detail::collision_state<Collision, S>::type collision_state_;
  Exec exec_;
  // flat state: [tissue 0: x | y | z] ... [joint angles]; velocities mirror it
  AlignedVector<S> q_, v_, scratch_;
  std::vector<S*> scratch_ptr_;
  std::array<index, sizeof...(Tissues) + 1> offset_{};
  std::array<index, sizeof...(Tissues)> point_counts_{};
  std::array<index, 3 * sizeof...(Tissues)> block_lengths_{};  ///< the flat state's x, y and z blocks, tissue by tissue
  index joint_offset_ = 0, n_ = 0;
  std::vector<Pose<S>> poses_, current_poses_;
  std::vector<S> tau_;
  S time_ = 0;
  index steps_ = 0;
  index checked_at_ = 0;  ///< the step of the last check (or of the energy reference)
  detail::EnergyBound<S> bound_;
  detail::DeviceState<Exec, S> dev_;  ///< a memory space's buffers (nothing in host memory)
  // joint drives, per dof: a prescribed path, an external torque, the drive's last torque
  std::vector<std::optional<JointPath<S>>> paths_;
  std::vector<unsigned char> prescribed_;
  std::vector<S> external_tau_, drive_tau_;
  bool any_prescribed_ = false;
  detail::PinnedIf<on_device> pinned_;
};

/// A scene whose scalar is that of its first tissue (double if it has none):
/// `Scene<SemiImplicitEuler, NoCollision, OpenMP, SpringMuscle<double>>`, or in a memory space,
/// `Scene<SemiImplicitEuler, ClosestPointProjection, CudaDevice, SpringMuscle<float>, ShapeMatchingSkin<float>>`.
template <class Integrator, class Collision, class Exec, class... Tissues>
using Scene = BasicScene<typename detail::first_scalar<Tissues...>::type, Integrator, Collision, Exec, Tissues...>;

}  // namespace sinew
