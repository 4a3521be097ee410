// Cooperative motion: a controller that turns a target joint trajectory into the excitations of
// the muscles that cross the joint (docs/model.md, "Tracking a joint trajectory"):
//  1. the target angle, rate and acceleration from a smooth path through knots (minimum jerk);
//  2. the acceleration wanted: the target's plus feedback on the tracking error;
//  3. the torque that acceleration needs beyond what the tissues give now (the scene's inverse
//     dynamics, Scene::torque_for);
//  4. static optimisation: min sum a_i^2 subject to sum r_i t_i(a_i) = tau, 0 <= a_i <= 1;
//  5. each excitation from the activation dynamics inverted over one step.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "sinew/core/config.hpp"
#include "sinew/core/error.hpp"
#include "sinew/skeleton/drive.hpp"

namespace sinew {

/// A smooth path through knots (time [s], angle [rad]): between neighbouring knots the angle
/// follows the minimum-jerk curve theta_k + (theta_k+1 - theta_k)(10 s^3 - 15 s^4 + 6 s^5),
/// s = (t - t_k) / (t_k+1 - t_k) (Flash & Hogan 1985), at rest at every knot; before the first
/// knot and after the last it holds their angles.
template <class S>
class SmoothPath {
 public:
  /// Throws InvalidInput for no knots, a time or angle that is not finite, or times that do not
  /// increase.
  explicit SmoothPath(std::vector<std::pair<S, S>> knots) : knots_(std::move(knots)) {
    detail::check_knots(knots_, "SmoothPath");
  }
  /// Angle [rad], rate [rad/s] and acceleration [rad/s^2] at time t.
  S angle(S t) const { return at(t, 0); }
  S rate(S t) const { return at(t, 1); }
  S acceleration(S t) const { return at(t, 2); }
  const std::vector<std::pair<S, S>>& knots() const { return knots_; }

 private:
  S at(S t, int derivative) const {
    if (t <= knots_.front().first) return derivative == 0 ? knots_.front().second : S(0);
    if (t >= knots_.back().first) return derivative == 0 ? knots_.back().second : S(0);
    const std::size_t k = detail::knot_segment(knots_, t);
    const S t0 = knots_[k].first, T = knots_[k + 1].first - t0, d = knots_[k + 1].second - knots_[k].second;
    const S s = (t - t0) / T;
    if (derivative == 0) return knots_[k].second + d * s * s * s * (10 - 15 * s + 6 * s * s);
    if (derivative == 1) return d / T * s * s * (30 - 60 * s + 30 * s * s);
    return d / (T * T) * s * (60 - 180 * s + 120 * s * s);
  }
  std::vector<std::pair<S, S>> knots_;
};

/// The activations a in [0, 1] that minimise sum a_i^2 subject to sum c_i a_i + offset = target:
/// a_i = clamp(lambda c_i, 0, 1), lambda found by bisection (the function sum c_i a_i(lambda) is
/// monotone); where no activations reach the target, those that come closest (each helping
/// muscle at 1). c_i is muscle i's torque per unit activation.
template <class S>
std::vector<S> share_torque(const std::vector<S>& c, S offset, S target) {
  const S need = target - offset;
  auto reach = [&](S lambda) {
    S sum = 0;
    for (S ci : c) sum += ci * std::clamp(lambda * ci, S(0), S(1));
    return sum;
  };
  S cmin = std::numeric_limits<S>::infinity();
  for (S ci : c)
    if (ci != 0) cmin = std::min(cmin, std::abs(ci));
  std::vector<S> a(c.size(), S(0));
  if (need == 0 || !std::isfinite(double(cmin))) return a;
  // every helping muscle is at 1 once |lambda| >= 1 / min |c_i|
  const S limit = S(1) / cmin;
  S lo = need > 0 ? S(0) : -limit, hi = need > 0 ? limit : S(0);
  for (int it = 0; it < 200; ++it) {
    const S mid = S(0.5) * (lo + hi);
    (reach(mid) < need ? lo : hi) = mid;
  }
  const S lambda = need > 0 ? hi : lo;
  for (std::size_t i = 0; i < c.size(); ++i) a[i] = std::clamp(lambda * c[i], S(0), S(1));
  return a;
}

/// Settings of a JointTracker.
template <class S>
struct TrackingOptions {
  S frequency = 20;           ///< natural frequency of the feedback on the tracking error [rad/s], > 0
  S damping_ratio = 1;        ///< its damping ratio, >= 0
  S least_moment_arm = 1e-4;  ///< [m]: a muscle with less about the joint does not cross it
};

/// Tracks joint j along a SmoothPath with the muscles of tissue I that cross it: call
/// `control<I>(scene)` before each step. The wanted acceleration is
/// theta''(t) + w^2 e + 2 zeta w e', e the error to the path; the torque for it comes from the
/// scene's inverse dynamics (Scene::torque_for), and is shared among the crossing muscles by
/// share_torque on their torque per unit activation r_i (t_i(1) - t_i(0)) (r_i the moment arm,
/// t_i(a) the contraction model's tension at the muscle's state: SpringMuscle::tension_at); each
/// muscle's excitation is the one that brings its activation to its share in one step of its
/// ActivationDynamics, clamped to [0, 1].
template <class S>
class JointTracker {
 public:
  JointTracker(index joint, SmoothPath<S> path, TrackingOptions<S> o = {})
      : joint_(joint), path_(std::move(path)), o_(o) {
    detail::require(std::isfinite(double(o_.frequency)) && o_.frequency > 0,
                    "TrackingOptions: frequency must be > 0 rad/s, got " + std::to_string(double(o_.frequency)));
    detail::require(std::isfinite(double(o_.damping_ratio)) && o_.damping_ratio >= 0,
                    "TrackingOptions: damping_ratio must be >= 0, got " + std::to_string(double(o_.damping_ratio)));
    detail::require(
        std::isfinite(double(o_.least_moment_arm)) && o_.least_moment_arm >= 0,
        "TrackingOptions: least_moment_arm must be >= 0 m, got " + std::to_string(double(o_.least_moment_arm)));
  }

  /// Sets the excitations of tissue I's muscles that cross the joint for the step from now.
  template <std::size_t I, class Scene>
  void control(Scene& scene) {
    auto& muscles = scene.template tissue<I>();
    const auto& sk = scene.skeleton();
    const S t = scene.time(), dt = scene.options().dt;
    const S w = o_.frequency, e = path_.angle(t) - scene.joint_angle(joint_),
            de = path_.rate(t) - scene.joint_velocity(joint_);
    wanted_ = path_.acceleration(t) + w * w * e + 2 * o_.damping_ratio * w * de;
    torque_ = scene.torque_for(joint_, wanted_);
    // dof units: the joint's torque times its ratio
    const index dof = sk.joint_dof(joint_);
    const S ratio = sk.joint_ratio(joint_);
    const auto poses = scene.poses();
    const auto x = scene.template positions<I>();
    const index n = muscles.muscle_count();
    std::vector<S> c(static_cast<std::size_t>(n), S(0));
    S offset = 0, now = 0;
    crossing_.assign(static_cast<std::size_t>(n), 0);
    for (index m = 0; m < n; ++m) {
      const S r = muscles.moment_arms(sk, poses.data(), x, m)[static_cast<std::size_t>(dof)];
      if (!(std::abs(r) > o_.least_moment_arm)) continue;
      crossing_[static_cast<std::size_t>(m)] = 1;
      const S t0 = muscles.tension_at(m, S(0));
      c[static_cast<std::size_t>(m)] = r * (muscles.tension_at(m, S(1)) - t0);
      offset += r * t0;
      now += r * muscles.contraction_tension(m);
    }
    // the tissues' torque now holds sum r t_i(now); the target replaces it
    share_ = share_torque(c, offset, torque_ * ratio + now);
    for (index m = 0; m < n; ++m) {
      if (!crossing_[static_cast<std::size_t>(m)]) continue;
      const S a = muscles.activation(m), goal = share_[static_cast<std::size_t>(m)];
      const auto& dyn = muscles.muscle(m).dynamics;
      const S decay = std::exp(-dt / dyn.time_constant(a, goal));
      const S u = decay < 1 ? (goal - a * decay) / (1 - decay) : goal;
      muscles.set_excitation(m, std::clamp(u, S(0), S(1)));
    }
  }

  const SmoothPath<S>& path() const { return path_; }
  index joint() const { return joint_; }
  /// The last control's wanted acceleration [rad/s^2] and the torque it needed beyond the
  /// tissues' torques then [N m].
  S wanted_acceleration() const { return wanted_; }
  S torque() const { return torque_; }
  /// The last control's activation target of muscle m (0 for a muscle that does not cross).
  S share(index m) const { return share_.empty() ? S(0) : share_[static_cast<std::size_t>(m)]; }
  bool crosses(index m) const { return !crossing_.empty() && crossing_[static_cast<std::size_t>(m)] != 0; }

 private:
  index joint_;
  SmoothPath<S> path_;
  TrackingOptions<S> o_;
  S wanted_ = 0, torque_ = 0;
  std::vector<S> share_;
  std::vector<unsigned char> crossing_;
};

}  // namespace sinew
