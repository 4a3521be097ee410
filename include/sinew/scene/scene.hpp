// Scene: the composition of a skeleton, tissue models, an integrator, a collision rule and an
// execution policy, chosen at compile time, and the step that runs them in order.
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
#include "sinew/integrate/concept.hpp"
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

/// Energy of the whole scene [J], and the work the contraction forces have done since the start.
template <class S>
struct SceneEnergy {
  S kinetic = 0, elastic = 0, gravity = 0, limits = 0;
  S active_work = 0;
  S active_power = 0;  ///< the actuators' power at this state [W]
  S total() const { return kinetic + elastic + gravity + limits; }
  /// Adds a tissue's terms.
  void add(const TissueEnergy<S>& t) {
    kinetic += t.kinetic;
    elastic += t.elastic;
    gravity += t.gravity;
    active_power += t.active_power;
  }
};

namespace detail {

/// The blow-up bound of docs/model.md, "Instability": the energy may rise above its start by the
/// actuators' work (trapezoid rule over the checked steps) and the collision rule's, plus
/// `tolerance` times the energy in play. Shared by Scene and DeviceScene.
template <class S>
struct EnergyBound {
  SceneEnergy<S> start;
  S power = 0, active_work = 0, constraint_work = 0, scale = 1;

  /// Takes e as the start, with the energy scale `energy_scale`; the work done so far is reset.
  void reset(const SceneEnergy<S>& e, S energy_scale) {
    start = e;
    start.active_work = 0;
    power = e.active_power;
    active_work = constraint_work = 0;
    scale = energy_scale;
  }
  /// Adds the active work since the last check (`steps` steps of dt ago) at the energy e now, and
  /// returns {excess, bound}: the state is unstable where excess > bound.
  std::pair<S, S> check(const SceneEnergy<S>& e, S dt, S steps, S tolerance) {
    using std::abs;
    active_work += S(0.5) * (power + e.active_power) * dt * steps;
    power = e.active_power;
    const S excess = (e.total() - start.total()) - active_work - constraint_work;
    // the integrator's error grows with the energy in play: the scale, plus what the
    // actuators and the collision rule have put in
    return {excess, tolerance * (scale + abs(active_work) + abs(constraint_work))};
  }
};

/// A collision rule's part of a step (Scene's and DeviceScene's): resolve() moves points, and what
/// that changes in the energy is work done on the scene, measured on the checked steps (on the
/// others it counts towards the tolerance); returns the energy after it where the step is checked.
template <class S, class Energy, class Resolve>
std::optional<SceneEnergy<S>> resolve_measured(bool checked, EnergyBound<S>& bound, const Energy& energy,
                                               const Resolve& resolve) {
  if (!checked) {
    resolve();
    return std::nullopt;
  }
  const S before = energy().total();
  resolve();
  const SceneEnergy<S> after = energy();
  bound.constraint_work += after.total() - before;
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

template <class T, class = void>
struct has_after_step : std::false_type {};
template <class T>
struct has_after_step<
    T, std::void_t<decltype(std::declval<T&>().after_step(std::declval<const Pose<typename T::scalar>*>(),
                                                          std::declval<Points<const typename T::scalar>>()))>>
    : std::true_type {};

template <class T, class E, class = void>
struct has_exec_constrain : std::false_type {};
template <class T, class E>
struct has_exec_constrain<T, E,
                          std::void_t<decltype(std::declval<const T&>().constrain(
                              std::declval<const E&>(), std::declval<const Pose<typename T::scalar>*>(),
                              std::declval<Points<typename T::scalar>>(), std::declval<Points<typename T::scalar>>()))>>
    : std::true_type {};

template <class T, class = void>
struct has_energy_scale : std::false_type {};
template <class T>
struct has_energy_scale<T, std::void_t<decltype(std::declval<const T&>().energy_scale())>> : std::true_type {};
}  // namespace detail

/// A scene over scalar S. The flat state holds, in order, each tissue's points as x, y and z
/// blocks, then the skeleton's joint angles; its velocities mirror it.
///
/// One step runs, in the order of DESIGN.md section 1: activation (set by the caller before
/// the step) -> muscle forces -> joint torques -> skeleton dynamics -> muscle axis update, all
/// inside the integrator's force evaluations, then the collision rule, then the diagnostics.
template <class S, class Integrator, class Collision, class Exec, class... Tissues>
class BasicScene {
  static_assert(std::is_floating_point_v<S>, "sinew::Scene: the scalar must be float or double");
  static_assert(is_integrator_v<Integrator, S>,
                "sinew::Scene: the first policy is not an Integrator. It must be a trivially copyable type "
                "with `static constexpr int scratch_arrays` and `step(system, exec, t, dt, workspace)`; "
                "see docs/concepts/integrator.md");
  static_assert(is_collision_rule_v<Collision>,
                "sinew::Scene: the second policy is not a Collision rule. It must be a trivially copyable type "
                "with `static constexpr bool active`; see docs/concepts/collision.md");
  static_assert(is_execution_policy_v<Exec>,
                "sinew::Scene: the third policy is not an Execution policy. `for_each(exec, n, kernel)` and "
                "`reduce(exec, n, zero, term)` must be found for it; see docs/concepts/execution.md");
  static_assert(!runs_on_device_v<Exec>,
                "sinew::Scene: the execution policy runs kernels on device memory (Cuda), and a Scene keeps its state, "
                "tissues and skeleton in host memory: step it on the device with DeviceScene<CudaDevice, Integrator, "
                "Collision, Tissues...> (sinew/scene/device_scene.hpp); see docs/concepts/execution.md");
  static_assert((is_tissue_v<Tissues> && ...),
                "sinew::Scene: a tissue argument is not a Tissue model; see docs/concepts/tissue.md");
  static_assert((std::is_same_v<typename detail::scalar_of<Tissues>::type, S> && ...),
                "sinew::Scene: every tissue must use the scene's scalar type");

 public:
  using scalar = S;
  using vec3 = Eigen::Matrix<S, 3, 1>;
  using integrator_type = Integrator;
  static constexpr std::size_t tissue_count = sizeof...(Tissues);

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
      off += 3 * t.point_count();
    });
    joint_offset_ = off;
    n_ = off + skeleton_.dof_count();
    // one decision for every pass of the step (OpenMP: all serial or all parallel, by the points)
    if constexpr (detail::has_step_policy<Exec>::value) exec_ = detail::step_policy_for(exec_, point_count());
    q_.assign(static_cast<std::size_t>(n_), S(0));
    v_.assign(static_cast<std::size_t>(n_), S(0));
    // the integrator's arrays each from a cache line, as the state's (AlignedVector)
    const index stride = lines_of<S>(n_) * index(values_per_line<S>);
    scratch_.assign(static_cast<std::size_t>(Integrator::scratch_arrays * stride), S(0));
    for (int k = 0; k < Integrator::scratch_arrays; ++k) scratch_ptr_.push_back(scratch_.data() + k * stride);
    poses_.resize(static_cast<std::size_t>(skeleton_.bone_count()));
    current_poses_.resize(poses_.size());
    tau_.assign(static_cast<std::size_t>(skeleton_.dof_count()), S(0));
    // initial pose, then the tissues on it
    skeleton_.initial_state(q_.data() + joint_offset_, v_.data() + joint_offset_);
    skeleton_.forward(q_.data() + joint_offset_, v_.data() + joint_offset_, poses_.data());
    for_each_tissue([&](auto& t, std::size_t i) {
      t.bind(skeleton_);
      t.initial_state(poses_.data(), points(q_.data(), i), points(v_.data(), i));
    });
    constrain(state());
    current_poses_ = poses_;
    const SceneEnergy<S> e0 = energy();
    bound_.reset(e0, compute_energy_scale(e0));
  }

  // --- the System concept (what an integrator drives) ---

  StateView<S> state() { return {q_.data(), v_.data(), n_}; }
  /// The same, read-only.
  ConstStateView<S> state() const { return {q_.data(), v_.data(), n_}; }
  index dof_count() const { return n_; }

  /// Sets every attached point from the bones' poses at state s.
  void constrain(StateView<S> s) {
    skeleton_.forward(s.q + joint_offset_, s.v + joint_offset_, poses_.data());
    for_each_tissue([&](auto& t, std::size_t i) {
      // under the scene's policy where the tissue takes one (its passes then split as the others do)
      if constexpr (detail::has_exec_constrain<std::decay_t<decltype(t)>, Exec>::value)
        t.constrain(exec_, poses_.data(), points(s.q, i), points(s.v, i));
      else
        t.constrain(poses_.data(), points(s.q, i), points(s.v, i));
    });
  }

  /// Accelerations a of every degree of freedom at state s and time t.
  void accelerations(S t, ConstStateView<S> s, S* a) {
    const S* th = s.q + joint_offset_;
    const S* dth = s.v + joint_offset_;
    skeleton_.forward(th, dth, poses_.data());
    std::fill(tau_.begin(), tau_.end(), S(0));
    // muscle forces, and the torques their attachments put on the joints
    for_each_tissue([&](auto& tissue, std::size_t i) {
      const Points<const S> x = points(s.q, i), v = points(s.v, i);
      tissue.accelerations(exec_, t, x, v, points(a, i), options_.gravity);
      tissue.attachment_forces(x, v, [&](index bone, const vec3& p, const vec3& f) {
        skeleton_.add_point_force(poses_.data(), bone, p, f, tau_.data());
      });
    });
    // skeleton dynamics
    skeleton_.accelerations(poses_.data(), th, dth, options_.gravity, tau_.data(), a + joint_offset_);
  }

  // --- stepping ---

  /// Advances the scene by one step of dt. Throws Unstable if the checked state is not finite
  /// or its energy rose beyond the bound.
  void step() {
    if constexpr (collision_stateful) collision_.begin_step(*this, collision_state_);
    integrator_.step(*this, integrator_exec(), time_, options_.dt,
                     Workspace<S>{scratch_ptr_.data(), Integrator::scratch_arrays, n_});
    // the bone poses and derived geometry (muscle surfaces) follow the new state, then the collision rule
    follow_state();
    const bool checked = (steps_ + 1) % options_.check_interval == 0;
    std::optional<SceneEnergy<S>> after;  // the energy after the rule, where the step is checked
    if constexpr (Collision::active)
      after = detail::resolve_measured(
          checked, bound_, [&] { return energy_at(current_poses_.data()); }, [&] { resolve_collisions(); });
    time_ += options_.dt;
    ++steps_;
    if (checked) check(after ? *after : energy_at(current_poses_.data()));
  }

  /// Replaces the state with n = dof_count() positions q and velocities v (a state stepped
  /// elsewhere: DeviceScene's download), and the clock with `time` and `steps`; the bone poses and,
  /// unless `geometry_given` (the caller copied the tissues' derived arrays too), the derived
  /// geometry (muscle surfaces) follow it. The energy bound keeps its reference and work.
  void load_state(const S* q, const S* v, S time, index steps, bool geometry_given = false) {
    std::copy(q, q + n_, q_.begin());
    std::copy(v, v + n_, v_.begin());
    time_ = time;
    steps_ = steps;
    checked_at_ = steps - steps % options_.check_interval;  // as if the regular checks had run
    if (geometry_given)
      skeleton_.forward(joints_q(), joints_v(), current_poses_.data());
    else
      follow_state();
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
  void verify() { check(energy_at(current_poses_.data())); }

  S time() const { return time_; }
  index step_count() const { return steps_; }
  const SceneOptions<S>& options() const { return options_; }

  // --- access ---

  /// Calls f(tissue, positions, velocities) for every tissue, with mutable views of its state
  /// (for collision rules, which move points after the step).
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
  /// Bone poses as of the end of the last step (or construction).
  const std::vector<Pose<S>>& current_poses() const { return current_poses_; }

  const Skeleton<S>& skeleton() const { return skeleton_; }
  /// The execution policy the scene runs its kernels with (also for collision rules): the one it was given, after
  /// its decision for the whole step (`step_policy`; for OpenMP, every pass serial or every pass parallel).
  const Exec& execution() const { return exec_; }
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
    std::vector<S> tau(static_cast<std::size_t>(skeleton_.dof_count()), S(0));
    const std::vector<Pose<S>> p = poses();
    for_each_tissue([&](const auto& tissue, std::size_t i) {
      tissue.attachment_forces(points(q_.data(), i), points(v_.data(), i),
                               [&](index bone, const vec3& x, const vec3& f) {
                                 skeleton_.add_point_force(p.data(), bone, x, f, tau.data());
                               });
    });
    return tau;
  }

  /// Energy of the scene now, with the active work done since the start.
  SceneEnergy<S> energy() const {
    const std::vector<Pose<S>> p = poses();
    return energy_at(p.data());
  }
  /// Takes the current state as the start of the energy bound. Call it after changing the
  /// state by hand (state(), visit_tissues), which the bound cannot tell from a blow-up.
  void reset_energy_reference() {
    const SceneEnergy<S> e0 = energy();
    bound_.reset(e0, compute_energy_scale(e0));
    checked_at_ = steps_;
  }
  /// Energy the collision rule has added since the start (positive when it stretched tissue) [J].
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
    index count = 0;
    for_each_tissue([&](const auto& t, std::size_t k) {
      if (k == i) count = t.point_count();
    });
    return points_in_blocks(base + offset_[i], count);
  }

  /// The policy the integrator's passes run with: for a policy with a FlatLayout (OpenMP), the flat state's
  /// layout, so that each thread updates the values of the points that the tissue passes gave it.
  Exec integrator_exec() const {
    if constexpr (detail::has_flat_layout<Exec>::value) {
      Exec e = exec_;
      e.layout = FlatLayout{point_counts_.data(), index(sizeof...(Tissues)), n_};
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
      if constexpr (detail::has_energy_scale<std::decay_t<decltype(t)>>::value) e += t.energy_scale();
    });
    return e > 0 ? e : S(1);
  }

  /// energy() with the bone poses `p` of the current state (the step's check takes current_poses_,
  /// which follow_state() has just set, so that it allocates nothing).
  SceneEnergy<S> energy_at(const Pose<S>* p) const {
    SceneEnergy<S> e;
    const SkeletonEnergy<S> sk = skeleton_.energy(p, joints_q(), options_.gravity);
    e.kinetic = sk.kinetic;
    e.gravity = sk.gravity;
    e.limits = sk.limits;
    for_each_tissue([&](const auto& t, std::size_t i) {
      e.add(t.energy(exec_, points(q_.data(), i), points(v_.data(), i), options_.gravity));
    });
    e.active_work = bound_.active_work;
    return e;
  }

  /// The bone poses and the tissues' derived geometry (muscle surfaces) follow the state.
  void follow_state() {
    skeleton_.forward(joints_q(), joints_v(), current_poses_.data());
    for_each_tissue([&](auto& t, std::size_t i) {
      if constexpr (detail::has_after_step<std::decay_t<decltype(t)>>::value)
        t.after_step(current_poses_.data(), points(static_cast<const S*>(q_.data()), i));
    });
  }

  /// NaN/Inf and energy checks after a step, on the energy `e` of the state now (docs/model.md,
  /// "Instability").
  void check(const SceneEnergy<S>& e) {
    if (!detail::is_finite_hd(e.total())) throw_nonfinite();
    // the active work since the last check: check_interval steps, or fewer after a verify()
    const auto [excess, bound] = bound_.check(e, options_.dt, S(steps_ - checked_at_), options_.energy_tolerance);
    checked_at_ = steps_;
    if (!detail::is_finite_hd(bound_.active_work)) throw_nonfinite();
    if (excess > bound) throw_energy_rise(excess, bound);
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
  index joint_offset_ = 0, n_ = 0;
  std::vector<Pose<S>> poses_, current_poses_;
  std::vector<S> tau_;
  S time_ = 0;
  index steps_ = 0;
  index checked_at_ = 0;  ///< the step of the last check (or of the energy reference)
  detail::EnergyBound<S> bound_;
};

/// A scene whose scalar is that of its first tissue (double if it has none):
/// `Scene<SemiImplicitEuler, NoCollision, OpenMP, SpringMuscle<double>>`.
template <class Integrator, class Collision, class Exec, class... Tissues>
using Scene = BasicScene<typename detail::first_scalar<Tissues...>::type, Integrator, Collision, Exec, Tissues...>;

}  // namespace sinew
