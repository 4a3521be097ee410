// SpringMuscle: muscles as chains of mass points on their central axes, joined by damped springs
// in series, with a contraction force along the chain from an activation in [0, 1], set directly
// or driven by an excitation, through a contraction model (tissue/contraction.hpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "sinew/core/arrays.hpp"
#include "sinew/core/error.hpp"
#include "sinew/core/math.hpp"
#include "sinew/core/view.hpp"
#include "sinew/kernels/spring.hpp"
#include "sinew/skeleton/skeleton.hpp"
#include "sinew/tissue/attachments.hpp"
#include "sinew/tissue/concept.hpp"
#include "sinew/tissue/contraction.hpp"
#include "sinew/tissue/muscle_surface.hpp"

namespace sinew {

/// Where a muscle end is fixed: a point in a bone's local frame. `bone = -1` leaves it free.
template <class S>
struct Attachment {
  index bone = -1;
  Eigen::Matrix<S, 3, 1> local = {0, 0, 0};  ///< [m], in the bone frame
};

/// One muscle: its attachments, its axis discretisation and its mechanical constants.
template <class S>
struct MuscleSpec {
  std::string name;
  Attachment<S> origin;
  Attachment<S> insertion;
  index segments = 8;              ///< springs in series; the chain has segments + 1 points
  S mass = 0;                      ///< total mass [kg], split equally over the points
  std::vector<S> point_mass;       ///< optional per-point masses [kg] (segments + 1), overrides `mass`
  S stiffness = 0;                 ///< whole-muscle stiffness k_m [N/m]; each spring has k = segments k_m
  S damping = 0;                   ///< damper on each spring's length rate D [N s/m]
  S max_force = 0;                 ///< F_max [N]
  S rest_length = 0;               ///< whole-muscle rest length [m]; 0 takes the initial length
  MuscleFibre<S> fibre;            ///< the fibres, for a Hill-type contraction (HillContraction)
  ActivationDynamics<S> dynamics;  ///< how an excitation drives the activation (set_excitation)
  /// Optional initial axis in world coordinates, segments + 1 points; empty: the straight
  /// line between the attachments at the initial pose.
  std::vector<Eigen::Matrix<S, 3, 1>> path;
};

/// A set of spring-chain muscles in one structure-of-arrays lattice (a Tissue model), whose
/// contraction force comes from `Contraction` (LinearContraction, the paper's; or
/// HillContraction<Curves>).
template <class S, class Contraction = LinearContraction>
class SpringMuscle {
 public:
  using scalar = S;
  using contraction = Contraction;
  using vec3 = Eigen::Matrix<S, 3, 1>;
  /// What it offers beyond the Tissue concept (tissue_capabilities, docs/concepts/tissue.md): muscle surfaces
  /// (with set_surfaces) that follow its axes after each step and that the recorder draws, and
  /// contraction tensions that the scene sets and counts at each step's start.
  struct capabilities {
    static constexpr bool surface = true, recordable = true, fastest_mode = true, energy_scale = true,
                          after_step = true, device_arrays = true, tension = true;
  };

  /// Validates every muscle; throws InvalidInput naming the muscle and the bad value.
  explicit SpringMuscle(std::vector<MuscleSpec<S>> muscles) : specs_(std::move(muscles)) {
    detail::require(!specs_.empty(), "SpringMuscle: no muscles given");
    for (const MuscleSpec<S>& m : specs_) {
      const std::string who = "muscle '" + m.name + "': ";
      detail::require(m.segments >= 1, who + "needs at least one segment");
      detail::require(std::isfinite(double(m.stiffness)) && m.stiffness > 0,
                      who + "stiffness must be > 0, got " + std::to_string(m.stiffness));
      detail::require(std::isfinite(double(m.damping)) && m.damping >= 0, who + "damping must be >= 0");
      detail::require(std::isfinite(double(m.max_force)) && m.max_force >= 0, who + "max_force must be >= 0");
      detail::require(
          std::isfinite(double(m.rest_length)) && m.rest_length >= 0,
          who + "rest_length must be > 0 (or 0 for the initial length), got " + std::to_string(m.rest_length));
      if (m.point_mass.empty()) {
        detail::require(std::isfinite(double(m.mass)) && m.mass > 0,
                        who + "mass must be > 0, got " + std::to_string(m.mass));
      } else {
        detail::require(static_cast<index>(m.point_mass.size()) == m.segments + 1,
                        who + "point_mass needs segments + 1 entries");
        for (S pm : m.point_mass)
          detail::require(std::isfinite(double(pm)) && pm > 0,
                          who + "every point mass must be > 0, got " + std::to_string(pm));
      }
      detail::require(m.path.empty() || static_cast<index>(m.path.size()) == m.segments + 1,
                      who + "path needs segments + 1 points");
      detail::require(m.origin.local.allFinite(), who + "the origin's attachment point is not finite");
      detail::require(m.insertion.local.allFinite(), who + "the insertion's attachment point is not finite");
      for (std::size_t i = 0; i < m.path.size(); ++i)
        detail::require_lazy(m.path[i].allFinite(),
                             [&] { return who + "path point " + std::to_string(i) + " is not finite"; });
      const MuscleFibre<S>& fb = m.fibre;
      detail::require(std::isfinite(double(fb.optimal_length)) && fb.optimal_length >= 0,
                      who + "fibre.optimal_length must be >= 0 (0: from the rest length), got " +
                          std::to_string(fb.optimal_length));
      detail::require(std::isfinite(double(fb.tendon_slack)) && fb.tendon_slack >= 0,
                      who + "fibre.tendon_slack must be >= 0, got " + std::to_string(fb.tendon_slack));
      detail::require(std::isfinite(double(fb.pennation)) && fb.pennation >= 0 && fb.pennation < S(1.5707963),
                      who + "fibre.pennation must be in [0, pi/2) rad, got " + std::to_string(fb.pennation));
      detail::require(
          std::isfinite(double(fb.max_velocity)) && fb.max_velocity > 0,
          who + "fibre.max_velocity must be > 0 optimal lengths per second, got " + std::to_string(fb.max_velocity));
      detail::require(
          std::isfinite(double(m.dynamics.activation_time)) && m.dynamics.activation_time > 0,
          who + "dynamics.activation_time must be > 0 s, got " + std::to_string(m.dynamics.activation_time));
      detail::require(
          std::isfinite(double(m.dynamics.deactivation_time)) && m.dynamics.deactivation_time > 0,
          who + "dynamics.deactivation_time must be > 0 s, got " + std::to_string(m.dynamics.deactivation_time));
    }
    // lay the chains out one after another
    index p = 0;
    for (const MuscleSpec<S>& m : specs_) {
      first_.push_back(p);
      p += m.segments + 1;
    }
    n_ = p;
    const auto np = static_cast<std::size_t>(n_), ns = static_cast<std::size_t>(n_ - 1);
    k_.assign(ns, S(0));
    rest_.assign(ns, S(0));
    rest_eff_.assign(ns, S(0));
    damping_.assign(ns, S(0));
    active_.assign(ns, S(0));
    committed_.assign(ns, S(0));
    inv_mass_.assign(np, S(0));
    mass_.assign(np, S(0));
    activation_.assign(specs_.size(), S(0));
    excitation_.assign(specs_.size(), S(0));
    driven_.assign(specs_.size(), 0);
    tension_.assign(specs_.size(), S(0));
    state_.assign(specs_.size(), {S(0), S(0)});
    fibre_.clear();
    for (const MuscleSpec<S>& m : specs_) fibre_.push_back(m.fibre);
  }

  /// The same muscles under another contraction model (their specs and surfaces; before
  /// initial_state).
  template <class Other>
  explicit SpringMuscle(const SpringMuscle<S, Other>& other) : SpringMuscle(other.specs()) {
    if (!other.surface_specs().empty()) set_surfaces(other.surface_specs());
  }
  const std::vector<MuscleSpec<S>>& specs() const { return specs_; }
  const std::vector<SurfaceSpec<S>>& surface_specs() const { return surface_specs_; }

  index point_count() const { return n_; }
  index muscle_count() const { return static_cast<index>(specs_.size()); }
  const MuscleSpec<S>& muscle(index m) const { return specs_[static_cast<std::size_t>(m)]; }
  /// First point of muscle m; its points are [first, first + segments].
  index first_point(index m) const { return first_[static_cast<std::size_t>(m)]; }
  /// Muscle index by name; throws InvalidInput naming the muscles there are if there is none.
  index muscle_index(const std::string& name) const {
    std::string names;
    for (index m = 0; m < muscle_count(); ++m) {
      if (muscle(m).name == name) return m;
      names += (m ? ", '" : "'") + muscle(m).name + "'";
    }
    throw InvalidInput("sinew: no muscle named '" + name + "'; the muscles are " + names);
  }

  /// Where each muscle's points lie, for surfaces and collision rules.
  std::vector<ChainLayout> layout() const {
    std::vector<ChainLayout> out;
    for (index m = 0; m < muscle_count(); ++m)
      out.push_back({muscle(m).name, first_point(m), muscle(m).segments, muscle(m).origin.bone});
    return out;
  }

  /// Gives every muscle a surface (one spec per muscle), built at initial_state and updated
  /// after each step from the axis.
  void set_surfaces(std::vector<SurfaceSpec<S>> specs) {
    detail::require(static_cast<index>(specs.size()) == muscle_count(),
                    "SpringMuscle::set_surfaces: one SurfaceSpec per muscle needed");
    surface_specs_ = std::move(specs);
  }
  /// The clearance muscle m's axis keeps from bones [m] (0 without surfaces): the largest
  /// distance of its rest cross-section from its axis, but no more than the gap between an end
  /// attached to a bone with a capsule and that capsule (after bind: a muscle that arises on its
  /// bone lies on it).
  S rest_radius(index m) const {
    if (surface_specs_.empty()) return S(0);
    const S allowed =
        end_allowance_.empty() ? std::numeric_limits<S>::infinity() : end_allowance_[static_cast<std::size_t>(m)];
    if (surface_) return std::min(rest_radius_[static_cast<std::size_t>(m)], allowed);
    const SurfaceSpec<S>& sp = surface_specs_[static_cast<std::size_t>(m)];
    detail::require(sp.rest_rings.empty(),
                    "muscle '" + muscle(m).name + "': rest_radius of world rest rings needs the surface built (bind)");
    return std::min(section_radius(sp), allowed);
  }

  /// The muscles' surfaces, if set_surfaces was called (else nullptr).
  const MuscleSurface<S>* surface() const { return surface_ ? &*surface_ : nullptr; }

  /// After a step: the surfaces follow the axis.
  void after_step(const Pose<S>* poses, Points<const S> x) {
    if (surface_) surface_->update(x, poses);
  }
  /// Muscle m's surface follows its axis (after a collision rule moved some of its points).
  void update_surface(index m, const Pose<S>* poses, Points<const S> x) {
    if (surface_) surface_->update(x, poses, m);
  }

  /// Sets the activation of muscle m; a must lie in [0, 1]. The activation then stays there
  /// (an excitation set before no longer drives it).
  void set_activation(index m, S a) {
    // a controller calls this every step: the messages are built only on failure
    require_muscle(m, "set_activation");
    detail::require_lazy(a >= 0 && a <= 1, [&] {
      return "muscle '" + muscle(m).name + "': activation must be in [0, 1], got " + std::to_string(a);
    });
    activation_[static_cast<std::size_t>(m)] = a;
    driven_[static_cast<std::size_t>(m)] = 0;
    update_springs(m);
  }
  S activation(index m) const { return activation_[static_cast<std::size_t>(m)]; }
  /// Sets the excitation u in [0, 1] of muscle m: from the next step its activation follows u
  /// through the muscle's ActivationDynamics (until set_activation sets it directly).
  void set_excitation(index m, S u) {
    require_muscle(m, "set_excitation");
    detail::require_lazy(u >= 0 && u <= 1, [&] {
      return "muscle '" + muscle(m).name + "': excitation must be in [0, 1], got " + std::to_string(u);
    });
    excitation_[static_cast<std::size_t>(m)] = u;
    driven_[static_cast<std::size_t>(m)] = 1;
  }
  /// The excitation of muscle m (its activation where set_activation set it directly).
  S excitation(index m) const {
    const auto i = static_cast<std::size_t>(m);
    return driven_[i] ? excitation_[i] : activation_[i];
  }
  /// Whether muscle m's activation follows an excitation (set_excitation) rather than being set.
  bool excited(index m) const { return driven_[static_cast<std::size_t>(m)] != 0; }
  /// The tension the contraction model adds along muscle m's chain now [N] (a F_max for
  /// LinearContraction).
  S contraction_tension(index m) const { return tension_[static_cast<std::size_t>(m)]; }

  /// The start of a step of dt on the state (x, v), in host memory (the scene calls it): each
  /// excited muscle's activation takes its step, and a state-dependent contraction model (Hill)
  /// sets each tension from the muscle's length and speed now, held over the step. Returns
  /// whether a tension differs from the one of the step before (commit_tension then counts it).
  /// A scene in a memory space passes empty views: there, only a contraction that reads no
  /// state runs.
  bool update_tension(Points<const S> x, Points<const S> v, S dt) {
    for (index m = 0; m < muscle_count(); ++m) {
      const auto i = static_cast<std::size_t>(m);
      bool changed = false;
      if (driven_[i]) {
        const S a = muscle(m).dynamics.step(activation_[i], excitation_[i], dt);
        changed = a != activation_[i];
        activation_[i] = a;
      }
      if constexpr (Contraction::state_dependent) {
        state_[i] = {length(x, m), end_rate(x, v, m)};
        changed = true;
      }
      if (changed) update_springs(m);
    }
    return tension_pending_;
  }
  /// Makes the tensions now those of the step under way and returns the work of their change,
  /// sum_j (t_j - t_j,before) l_j at the lengths of x [J] (a jump of the active potential at
  /// fixed positions: the actuators' work, docs/model.md, "Instability"), in passes under exec
  /// over this tissue's arrays where `arrays` has them.
  template <class Exec, class Arrays = HostArrays>
  S commit_tension(const Exec& exec, Points<const S> x, const Arrays& arrays = {}) {
    require_memory<Exec, Arrays>();
    if (!tension_pending_) return S(0);
    const S work = reduce(exec, n_, S(0), kernels::SpringTensionWork<S>{x, arrays(active_), arrays(committed_), n_});
    if constexpr (runs_on_device_v<Exec>)
      for_each(exec, index(committed_.size()), kernels::CopyValues<S>{arrays(active_), arrays(committed_)});
    committed_ = active_;
    tension_pending_ = false;
    return work;
  }

  /// Checks the attachments against the skeleton.
  void bind(const Skeleton<S>& sk) {
    for (const MuscleSpec<S>& m : specs_)
      for (const Attachment<S>* at : {&m.origin, &m.insertion})
        detail::require(at->bone >= -1 && at->bone < sk.bone_count(),
                        "muscle '" + m.name + "': attached to bone " + std::to_string(at->bone) +
                            ", but the skeleton has bones 0.." + std::to_string(sk.bone_count() - 1));
    // only attachments on bones that can move put torques on joints
    torque_ends_.clear();
    ends_.clear();
    for (index m = 0; m < muscle_count(); ++m) {
      const MuscleSpec<S>& spec = muscle(m);
      const index f = first_point(m), l = f + spec.segments;
      if (spec.origin.bone >= 0 && sk.moves(spec.origin.bone)) torque_ends_.push_back({f, f, spec.origin.bone, 1});
      if (spec.insertion.bone >= 0 && sk.moves(spec.insertion.bone))
        torque_ends_.push_back({l, l - 1, spec.insertion.bone, -1});
      // the attached ends, in point order
      if (spec.origin.bone >= 0) ends_.add(first_point(m), spec.origin.bone, spec.origin.local);
      if (spec.insertion.bone >= 0)
        ends_.add(first_point(m) + spec.segments, spec.insertion.bone, spec.insertion.local);
    }
    // an end attached nearer its bone's capsule than the section's radius: the axis may come
    // as near the capsules as that end is (a muscle lies on the bone it arises from)
    end_allowance_.assign(specs_.size(), std::numeric_limits<S>::infinity());
    for (index m = 0; m < muscle_count(); ++m)
      for (const Attachment<S>* at : {&muscle(m).origin, &muscle(m).insertion}) {
        if (at->bone < 0) continue;
        const BoneSpec<S>& b = sk.bone(at->bone);
        if (b.capsule_radius <= 0) continue;
        const vec3 ab = b.capsule_b - b.capsule_a;
        const S len2 = ab.squaredNorm();
        const S u = len2 > 0 ? std::clamp((at->local - b.capsule_a).dot(ab) / len2, S(0), S(1)) : S(0);
        const S gap = (at->local - (b.capsule_a + u * ab)).norm() - b.capsule_radius;
        end_allowance_[static_cast<std::size_t>(m)] =
            std::min(end_allowance_[static_cast<std::size_t>(m)], std::max(gap, S(0)));
      }
    bound_ = true;
  }

  /// Initial positions (the path, or the straight line between the attachments at `poses`)
  /// and velocities; fixes each spring's rest length and each point's mass.
  void initial_state(const Pose<S>* poses, Points<S> x, Points<S> v) {
    detail::require(bound_, "SpringMuscle: bind() to a skeleton before initial_state()");
    for (index m = 0; m < muscle_count(); ++m) {
      const MuscleSpec<S>& spec = muscle(m);
      const index f = first_point(m), n = spec.segments;
      const vec3 a = end_position(spec.origin, poses, spec.path.empty() ? vec3::Zero() : spec.path.front());
      const vec3 b = end_position(spec.insertion, poses, spec.path.empty() ? vec3::Zero() : spec.path.back());
      detail::require(!spec.path.empty() || spec.origin.bone >= 0 || spec.insertion.bone >= 0 || (a - b).norm() > 0,
                      "muscle '" + spec.name + "': a free muscle needs a path");
      for (index i = 0; i <= n; ++i) {
        vec3 p = spec.path.empty() ? vec3(a + (b - a) * (S(i) / S(n))) : spec.path[static_cast<std::size_t>(i)];
        if (i == 0) p = a;
        if (i == n) p = b;
        x.set(f + i, p);
        v.set(f + i, vec3::Zero());
      }
      S length = 0;
      for (index i = 0; i < n; ++i) length += (x.get(f + i + 1) - x.get(f + i)).norm();
      const S rest = spec.rest_length > 0 ? spec.rest_length : length;
      detail::require(rest > 0, "muscle '" + spec.name + "': rest length must be > 0 (its attachments coincide)");
      for (index i = 0; i < n; ++i) {
        const auto j = static_cast<std::size_t>(f + i);
        k_[j] = S(n) * spec.stiffness;
        rest_[j] = rest / S(n);
        damping_[j] = spec.damping;
      }
      for (index i = 0; i <= n; ++i) {
        const bool attached = (i == 0 && spec.origin.bone >= 0) || (i == n && spec.insertion.bone >= 0);
        const S pm = spec.point_mass.empty() ? spec.mass / S(n + 1) : spec.point_mass[static_cast<std::size_t>(i)];
        inv_mass_[static_cast<std::size_t>(f + i)] = attached ? S(0) : S(1) / pm;
        mass_[static_cast<std::size_t>(f + i)] = attached ? S(0) : pm;
      }
      MuscleFibre<S>& fb = fibre_[static_cast<std::size_t>(m)];
      fb = spec.fibre;
      if (fb.scale_to_rest && fb.optimal_length > 0) {
        const S scale = rest / (fb.tendon_slack + fb.optimal_length * std::cos(fb.pennation));
        fb.optimal_length *= scale;
        fb.tendon_slack *= scale;
        fb.scale_to_rest = false;
      }
      if (fb.optimal_length == 0) {
        // fibres at their optimal length at the rest length: (L_o cos alpha)^2 + h^2 = (L - L_ts)^2 + h^2
        const S along = rest - fb.tendon_slack;
        detail::require(along > 0, "muscle '" + spec.name + "': fibre.tendon_slack " + std::to_string(fb.tendon_slack) +
                                       " m leaves no fibre in the rest length " + std::to_string(rest) + " m");
        fb.optimal_length = along / std::cos(fb.pennation);
      }
      state_[static_cast<std::size_t>(m)] = {length, S(0)};
      update_springs(m);
    }
    if (!surface_specs_.empty()) {
      surface_.emplace(layout(), surface_specs_, x, poses);
      // once built, the surface holds every ring's section (also those given as rest rings)
      rest_radius_.clear();
      for (index m = 0; m < muscle_count(); ++m) rest_radius_.push_back(section_radius(surface_->spec(m)));
    }
  }

  /// Accelerations of every point: the spring-chain gather plus gravity.
  template <class Exec>
  void accelerations(const Exec& exec, S t, Points<const S> x, Points<const S> v, Points<S> a, const vec3& g) const {
    accelerations(exec, HostArrays{}, t, x, v, a, g);
  }
  /// The same, the kernels reading this tissue's arrays where `arrays` has them (HostArrays, or a
  /// device mirror under a device policy).
  template <class Exec, class Arrays>
  void accelerations(const Exec& exec, const Arrays& arrays, S, Points<const S> x, Points<const S> v, Points<S> a,
                     const vec3& g) const {
    require_memory<Exec, Arrays>();
    const kernels::SpringChainAccel<S> chain = kernel(arrays, x, v, a, g);
    if constexpr (runs_on_device_v<Exec>) {
      // one thread a point
      for_each(exec, n_ > 2 ? n_ - 2 : 0, chain);
    } else {
      // interior points in blocks (each spring computed once)
      const kernels::SpringChainAccelBlocked<S> blocked{chain};
      for_each(exec, blocked.blocks(), blocked);
    }
    // then the two chain ends
    for_each(exec, 2, kernels::SpringChainEnds<S>{chain});
  }

  /// The accelerations kernel over the given views (for benchmarks and custom loops).
  kernels::SpringChainAccel<S> kernel(Points<const S> x, Points<const S> v, Points<S> a, const vec3& g) const {
    return kernel(HostArrays{}, x, v, a, g);
  }
  template <class Arrays>
  kernels::SpringChainAccel<S> kernel(const Arrays& arrays, Points<const S> x, Points<const S> v, Points<S> a,
                                      const vec3& g) const {
    return {x.x, x.y, x.z, v.x,  v.y,  v.z,  arrays(k_), arrays(rest_eff_), arrays(damping_), arrays(inv_mass_),
            a.x, a.y, a.z, g(0), g(1), g(2), n_};
  }

  /// Moves each attached end with its bone: position and velocity from the bone's pose, in one
  /// pass under exec (the ends in point order, so each thread writes about the points its other
  /// passes write).
  template <class Exec, class Arrays = HostArrays>
  void constrain(const Exec& exec, const Pose<S>* poses, Points<S> x, Points<S> v, const Arrays& arrays = {}) const {
    // the ends are listed by bind(); before it there would be nothing to move
    detail::require_lazy(bound_, [] { return std::string("SpringMuscle: bind() to a skeleton before constrain()"); });
    require_memory<Exec, Arrays>();
    ends_.apply(exec, poses, x, v, arrays);
  }
  /// The same on the calling thread.
  void constrain(const Pose<S>* poses, Points<S> x, Points<S> v) const { constrain(Serial{}, poses, x, v); }

  /// Calls sink(bone, world point, force) with the force each attached end exerts on its bone,
  /// for the ends on bones that can move (found by bind()).
  template <class Sink>
  void attachment_forces(Points<const S> x, Points<const S> v, Sink&& sink) const {
    for (const kernels::ChainEnd& e : torque_ends_) {
      S f[3];
      kernels::chain_end_force(e, x.x, x.y, x.z, v.x, v.y, v.z, k_.data(), rest_eff_.data(), damping_.data(), f);
      sink(e.bone, x.get(e.point), vec3(f[0], f[1], f[2]));
    }
  }
  /// The same forces' joint torques added to tau (per dof), in one pass of one index under exec
  /// (for a scene whose skeleton runs in kernels: a Scene in a memory space).
  template <class Exec, class Arrays>
  void attachment_torques(const Exec& exec, const Arrays& arrays, const kernels::SkeletonModel<S>& skeleton,
                          const Pose<S>* poses, Points<const S> x, Points<const S> v, S* tau) const {
    require_memory<Exec, Arrays>();
    if (torque_ends_.empty()) return;
    for_each(exec, 1,
             kernels::ChainEndTorques<S>{arrays(torque_ends_), index(torque_ends_.size()), x.x, x.y, x.z, v.x, v.y, v.z,
                                         arrays(k_), arrays(rest_eff_), arrays(damping_), skeleton, poses, tau});
  }

  /// Kinetic, elastic (passive springs) and gravitational energy, and the active power.
  template <class Exec, class Arrays = HostArrays>
  TissueEnergy<S> energy(const Exec& exec, Points<const S> x, Points<const S> v, const vec3& g,
                         const Arrays& arrays = {}) const {
    require_memory<Exec, Arrays>();
    return reduce(
        exec, n_, TissueEnergy<S>{},
        kernels::SpringChainEnergy<S, TissueEnergy<S>>{x, v, arrays(mass_), arrays(k_), arrays(rest_), arrays(active_),
                                                       arrays(damping_), arrays(committed_), g(0), g(1), g(2), n_});
  }

  /// Calls f(vector, written) for every array that a kernel of this tissue reads, `written` where
  /// a kernel writes it (only the surfaces' update writes: MuscleSurface::visit_arrays), for a copy
  /// of them in other memory (DeviceArrays).
  template <class F>
  void visit_arrays(F&& f) const {
    for (const std::vector<S>* a : {&k_, &rest_, &rest_eff_, &damping_, &active_, &inv_mass_, &mass_}) f(*a, false);
    f(committed_, true);  // commit_tension's copy writes it
    f(torque_ends_, false);
    ends_.visit_arrays(f);
    if (surface_) surface_->visit_arrays(f);
  }

  /// A bound on the energy that the tissue's forces and gravity can put in: sum of F_max times
  /// rest length over the muscles [J] (docs/model.md, "Instability").
  S energy_scale() const {
    S e = 0;
    for (index m = 0; m < muscle_count(); ++m) {
      const index f = first_point(m);
      e += muscle(m).max_force * S(muscle(m).segments) * rest_[static_cast<std::size_t>(f)];
    }
    return e;
  }

  /// "muscle 'name' point i" for global point p.
  std::string describe_point(index p) const {
    index m = muscle_count() - 1;
    while (m > 0 && first_point(m) > p) --m;
    return "SpringMuscle, muscle '" + muscle(m).name + "', point " + std::to_string(p - first_point(m));
  }

  /// Current length of muscle m along its axis [m].
  S length(Points<const S> x, index m) const {
    S l = 0;
    const index f = first_point(m);
    for (index i = f; i < f + muscle(m).segments; ++i) l += (x.get(i + 1) - x.get(i)).norm();
    return l;
  }
  /// The rate at which muscle m's ends lengthen its chain [m/s], u_last . v_insertion -
  /// u_first . v_origin: the path's rate from the motion of the bones it is attached to, the
  /// chain's interior held still (the fibre velocity of a state-dependent contraction model;
  /// docs/model.md, "Contraction").
  S end_rate(Points<const S> x, Points<const S> v, index m) const {
    const index f = first_point(m), l = f + muscle(m).segments;
    const vec3 a = x.get(f + 1) - x.get(f), b = x.get(l) - x.get(l - 1);
    const S na = a.norm(), nb = b.norm();
    return (nb > 0 ? b.dot(v.get(l)) / nb : S(0)) - (na > 0 ? a.dot(v.get(f)) / na : S(0));
  }
  /// The tension muscle m's contraction model would set at activation a, at the length and
  /// speed of the last update_tension (a state-dependent model's tension is linear in a, so two
  /// calls give it whole: a controller's capacity).
  S tension_at(index m, S a) const {
    const auto u = static_cast<std::size_t>(m);
    return Contraction::tension(fibre_[u], muscle(m).max_force, a, state_[u].first, state_[u].second);
  }
  /// The torque about each dof of `sk` per newton of muscle m's tension, at the poses and
  /// positions x (after bind): its moment arms [m], the sum over its ends on moving bones of
  /// J^T u, u the unit vector from the end along its spring.
  std::vector<S> moment_arms(const Skeleton<S>& sk, const Pose<S>* poses, Points<const S> x, index m) const {
    std::vector<S> arm(static_cast<std::size_t>(sk.dof_count()), S(0));
    const index f = first_point(m), l = f + muscle(m).segments;
    for (const kernels::ChainEnd& e : torque_ends_) {
      if (e.point != f && e.point != l) continue;
      const vec3 d = x.get(e.spring + 1) - x.get(e.spring);
      const S n = d.norm();
      if (n == 0) continue;
      sk.add_point_force(poses, e.bone, x.get(e.point), vec3((e.sign > 0 ? S(1) : S(-1)) * d / n), arm.data());
    }
    return arm;
  }
  /// Muscle m's fibres, with the optimal length resolved (after initial_state).
  const MuscleFibre<S>& fibre(index m) const { return fibre_[static_cast<std::size_t>(m)]; }
  /// Tension of muscle m at its insertion [N] (positive pulls the ends together).
  S tension(Points<const S> x, Points<const S> v, index m) const {
    const index j = first_point(m) + muscle(m).segments - 1;
    return tension_of(x, v, j);
  }
  /// Rest length of muscle m [m].
  S rest_length(index m) const { return S(muscle(m).segments) * rest_[static_cast<std::size_t>(first_point(m))]; }
  /// Stiffness, rest length and damper of every spring (j joins point j and j + 1).
  const std::vector<S>& spring_stiffness() const { return k_; }
  const std::vector<S>& inverse_mass() const { return inv_mass_; }

  /// A bound on the fastest mode of the chains (after bind): at each free point, Gershgorin's
  /// bound on M^-1 K, omega^2 <= 2 (k_left + k_right) / m, and the damping ratio of the same
  /// bound on M^-1 D (docs/model.md, "A stable step"); the point with the largest omega.
  FastestMode<S> fastest_mode() const {
    FastestMode<S> best;
    for (index m = 0; m < muscle_count(); ++m) {
      const index f = first_point(m), n = muscle(m).segments;
      for (index i = 0; i <= n; ++i) {
        const auto p = static_cast<std::size_t>(f + i);
        if (inv_mass_[p] == 0) continue;
        S k = 0, d = 0;
        if (i > 0) k += k_[p - 1], d += damping_[p - 1];
        if (i < n) k += k_[p], d += damping_[p];
        const S omega = std::sqrt(S(2) * k * inv_mass_[p]);
        if (omega > best.omega)
          best = {omega, S(2) * d * inv_mass_[p] / (S(2) * omega),
                  "muscle '" + muscle(m).name + "', point " + std::to_string(i)};
      }
    }
    return best;
  }

 private:
  /// A device policy's passes read device memory: the arrays must be a device mirror's.
  template <class Exec, class Arrays>
  static constexpr void require_memory() {
    static_assert(
        !runs_on_device_v<Exec> || Arrays::device_memory,
        "sinew::SpringMuscle: its arrays are host memory, so its passes cannot take a device policy (Cuda) "
        "with HostArrays; pass a mirror of them in device memory (DeviceArrays, or a Scene in a memory space)");
  }

  void require_muscle(index m, const char* who) const {
    detail::require_lazy(m >= 0 && m < muscle_count(), [&] {
      return std::string(who) + ": no muscle " + std::to_string(m) + " (there are " + std::to_string(muscle_count()) +
             ")";
    });
  }

  vec3 end_position(const Attachment<S>& at, const Pose<S>* poses, const vec3& fallback) const {
    return at.bone >= 0 ? poses[at.bone].point(at.local) : fallback;
  }

  S tension_of(Points<const S> x, Points<const S> v, index j) const {
    const vec3 d = x.get(j + 1) - x.get(j), dv = v.get(j + 1) - v.get(j);
    const auto s = kernels::spring_terms(d(0), d(1), d(2), dv(0), dv(1), dv(2));
    const auto u = static_cast<std::size_t>(j);
    return kernels::spring_tension(s, k_[u], rest_eff_[u], damping_[u]);
  }

  /// Folds the contraction model's tension t into each spring of muscle m: L_eff = L - t / k.
  /// A state-dependent model reads the length and rate of the last update_tension (the initial
  /// length and 0 before the first).
  void update_springs(index m) {
    const MuscleSpec<S>& spec = muscle(m);
    const S t = tension_at(m, activation(m));
    tension_[static_cast<std::size_t>(m)] = t;
    for (index i = 0; i < spec.segments; ++i) {
      const auto j = static_cast<std::size_t>(first_point(m) + i);
      if (committed_[j] != t) tension_pending_ = true;
      active_[j] = t;
      rest_eff_[j] = k_[j] > 0 ? rest_[j] - t / k_[j] : rest_[j];
    }
  }

  std::vector<MuscleSpec<S>> specs_;
  std::vector<index> first_;
  BoneAttachments<S> ends_;
  index n_ = 0;
  bool bound_ = false;
  // per spring (n - 1): stiffness, rest length, rest length less contraction, damper, active tension
  std::vector<S> k_, rest_, rest_eff_, damping_, active_;
  std::vector<S> committed_;      ///< per spring: the tension of the step under way (the active potential's)
  bool tension_pending_ = false;  ///< a tension differs from committed_
  // per point: inverse mass (0 when attached) and mass (0 when attached)
  std::vector<S> inv_mass_, mass_;
  std::vector<S> activation_, excitation_, tension_;
  std::vector<unsigned char> driven_;   ///< per muscle: the activation follows the excitation
  std::vector<MuscleFibre<S>> fibre_;   ///< per muscle, the optimal length resolved
  std::vector<std::pair<S, S>> state_;  ///< per muscle: length and rate at the last update_tension
  // attached ends on moving bones, in muscle order (origin, then insertion)
  std::vector<kernels::ChainEnd> torque_ends_;
  std::vector<SurfaceSpec<S>> surface_specs_;
  std::vector<S> rest_radius_;  ///< per muscle, from the built surface
  /// per muscle: the least gap between an attached end and its bone's capsule (bind), which
  /// bounds the clearance rest_radius gives
  std::vector<S> end_allowance_;

  /// Largest distance of a spec's sections from the axis (the ellipse's larger half-axis).
  static S section_radius(const SurfaceSpec<S>& sp) {
    if (sp.sections.empty()) return std::max(sp.radius_a, sp.radius_b);
    S r = 0;
    for (const auto& sec : sp.sections)
      for (const auto& p : sec) r = std::max(r, p.norm());
    return r;
  }
  std::optional<MuscleSurface<S>> surface_;
};

}  // namespace sinew
