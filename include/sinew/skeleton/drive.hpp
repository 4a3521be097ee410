// Joint drives: a joint angle prescribed along a path in time (motion capture, a test's motion),
// the scene supplying whatever torque holds it (docs/model.md, "Joint drives").
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "sinew/core/config.hpp"
#include "sinew/core/error.hpp"

namespace sinew {

namespace detail {

/// Checks a path's knots (t_k [s], angle_k [rad]) for `who`: at least one, each finite, the times
/// strictly increasing; throws InvalidInput naming the knot otherwise.
template <class S>
void check_knots(const std::vector<std::pair<S, S>>& knots, const char* who) {
  require_lazy(!knots.empty(),
               [&] { return std::string(who) + ": no knots given; it needs at least one (time, angle) knot"; });
  for (std::size_t k = 0; k < knots.size(); ++k) {
    require_lazy(std::isfinite(double(knots[k].first)) && std::isfinite(double(knots[k].second)),
                 [&] { return std::string(who) + ": knot " + std::to_string(k) + " is not finite"; });
    // the message reads the knot before, so it is built only where there is one
    require_lazy(k == 0 || knots[k].first > knots[k - 1].first, [&] {
      return std::string(who) + ": the knots' times must increase, knot " + std::to_string(k) + " is at " +
             std::to_string(double(knots[k].first)) + " s after " + std::to_string(double(knots[k - 1].first)) + " s";
    });
  }
}

/// The first knot after t (a binary search: a step reads the path whatever its length).
template <class S>
typename std::vector<std::pair<S, S>>::const_iterator knot_after(const std::vector<std::pair<S, S>>& knots, S t) {
  return std::upper_bound(knots.begin(), knots.end(), t,
                          [](S time, const std::pair<S, S>& knot) { return time < knot.first; });
}

/// The last knot at or before t (0 before the first).
template <class S>
std::size_t knot_segment(const std::vector<std::pair<S, S>>& knots, S t) {
  const auto next = knot_after(knots, t);
  return next == knots.begin() ? 0 : std::size_t(next - knots.begin()) - 1;
}

}  // namespace detail

/// A piecewise-linear joint angle in time through knots (t_k [s], angle_k [rad]), t strictly
/// increasing: before the first knot it holds the first angle, after the last the last.
template <class S>
class JointPath {
 public:
  /// Throws InvalidInput for no knots, a time or angle that is not finite, or times that do not increase.
  explicit JointPath(std::vector<std::pair<S, S>> knots) : knots_(std::move(knots)) {
    detail::check_knots(knots_, "JointPath");
  }

  /// The angle at time t [rad].
  S angle(S t) const {
    if (t <= knots_.front().first) return knots_.front().second;
    const std::size_t k = segment(t);
    if (k + 1 >= knots_.size()) return knots_.back().second;
    const auto& a = knots_[k];
    const auto& b = knots_[k + 1];
    return a.second + (b.second - a.second) * ((t - a.first) / (b.first - a.first));
  }
  /// The rate at time t [rad/s]: that of the segment that starts at or before t (right-continuous;
  /// 0 before the first knot and from the last on).
  S rate(S t) const {
    const std::size_t k = segment(t);
    if (t < knots_.front().first || k + 1 >= knots_.size()) return S(0);
    return (knots_[k + 1].second - knots_[k].second) / (knots_[k + 1].first - knots_[k].first);
  }
  /// Whether a knot lies in (t0, t1]: the rate changes there.
  bool knot_within(S t0, S t1) const {
    const auto next = after(t0);
    return next != knots_.end() && next->first <= t1;
  }
  const std::vector<std::pair<S, S>>& knots() const { return knots_; }

 private:
  typename std::vector<std::pair<S, S>>::const_iterator after(S t) const { return detail::knot_after(knots_, t); }
  std::size_t segment(S t) const { return detail::knot_segment(knots_, t); }
  std::vector<std::pair<S, S>> knots_;
};

}  // namespace sinew
