// Points of a tissue that move with a bone: each takes its position and velocity from its
// bone's pose, in one pass under the scene's execution policy.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "sinew/core/error.hpp"
#include "sinew/core/view.hpp"
#include "sinew/exec/concept.hpp"
#include "sinew/skeleton/skeleton.hpp"

namespace sinew {

/// Point `point(j)` sits at `local(j)` in the frame of bone `bone(j)`; each point at most once.
template <class S>
class BoneAttachments {
 public:
  using vec3 = Eigen::Matrix<S, 3, 1>;

  void clear() { point_.clear(), bone_.clear(), local_.clear(); }
  void add(index point, index bone, const vec3& local) {
    point_.push_back(point);
    bone_.push_back(bone);
    local_.push_back(local);
  }
  index size() const { return static_cast<index>(point_.size()); }
  index point(index j) const { return point_[static_cast<std::size_t>(j)]; }
  index bone(index j) const { return bone_[static_cast<std::size_t>(j)]; }
  const vec3& local(index j) const { return local_[static_cast<std::size_t>(j)]; }

  /// Throws InvalidInput naming `what` and the point if a point of [0, points) is attached twice or is out of range.
  void require_distinct(index points, const std::string& what) const {
    std::vector<char> seen(static_cast<std::size_t>(points), 0);
    for (const index p : point_) {
      detail::require(p >= 0 && p < points, what + ": attached point " + std::to_string(p) + " does not exist");
      detail::require(!seen[static_cast<std::size_t>(p)]++,
                      what + ": point " + std::to_string(p) + " is attached twice (each point moves with one bone)");
    }
  }

  /// Sets each attached point's position and velocity from its bone's pose: one pass under exec,
  /// entry j on the thread that a pass of size() indices gives j, so that entries in point order
  /// go to about the threads that the tissue's point passes give their points.
  template <class Exec>
  void apply(const Exec& exec, const Pose<S>* poses, Points<S> x, Points<S> v) const {
    const index* pt = point_.data();
    const index* b = bone_.data();
    const vec3* l = local_.data();
    for_each(exec, size(), [=](index j) {
      const Pose<S>& pose = poses[b[j]];
      const vec3 w = pose.point(l[j]);
      x.set(pt[j], w);
      v.set(pt[j], pose.point_velocity(w));
    });
  }

 private:
  std::vector<index> point_, bone_;
  std::vector<vec3> local_;
};

}  // namespace sinew
