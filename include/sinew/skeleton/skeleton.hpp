// Rigid bones joined by revolute joints in a tree rooted at a world-fixed bone: forward
// kinematics, joint torques from point forces, and the joint-space equations of motion.
#pragma once

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include "sinew/core/error.hpp"

namespace sinew {

/// A rigid bone. Its frame has its origin at the joint that carries it.
template <class S>
struct BoneSpec {
  std::string name;
  S mass = 0;                                                       ///< [kg]; 0 for a massless (kinematic) bone
  Eigen::Matrix<S, 3, 1> com = {0, 0, 0};                           ///< centre of mass in the bone frame [m]
  Eigen::Matrix<S, 3, 3> inertia = Eigen::Matrix<S, 3, 3>::Zero();  ///< about the com, bone frame [kg m^2]
  /// The bone's shape for collision rules: a capsule around the segment [capsule_a, capsule_b]
  /// (bone frame) of radius capsule_radius [m]; radius 0 means none.
  Eigen::Matrix<S, 3, 1> capsule_a = {0, 0, 0};
  Eigen::Matrix<S, 3, 1> capsule_b = {0, 0, 0};
  S capsule_radius = 0;
};

/// A revolute joint from a parent bone to the child bone it carries.
template <class S>
struct JointSpec {
  std::string name;
  index parent = 0;                               ///< parent bone
  Eigen::Matrix<S, 3, 1> anchor = {0, 0, 0};      ///< joint centre in the parent frame [m]
  Eigen::Matrix<S, 3, 1> axis = {1, 0, 0};        ///< rotation axis in the parent frame (normalised)
  S angle = 0;                                    ///< initial angle [rad]
  S velocity = 0;                                 ///< initial angular velocity [rad/s]
  S damping = 0;                                  ///< viscous damping c, tau = -c dtheta [N m s/rad]
  S lower = -std::numeric_limits<S>::infinity();  ///< soft limit [rad]
  S upper = std::numeric_limits<S>::infinity();   ///< soft limit [rad]
  S limit_stiffness = 0;                          ///< k_lim of the limit torque [N m/rad]
  S limit_damping = 0;                            ///< c_lim while beyond a limit [N m s/rad]
  bool locked = false;                            ///< held at `angle`; no degree of freedom
  index coupled_to = -1;  ///< if >= 0: angle = coupling_ratio * angle of that joint (no own dof)
  S coupling_ratio = 1;
};

/// World pose and velocity of one bone: x_world = R x_local + origin.
template <class S>
struct Pose {
  Eigen::Matrix<S, 3, 3> R = Eigen::Matrix<S, 3, 3>::Identity();
  Eigen::Matrix<S, 3, 1> origin = Eigen::Matrix<S, 3, 1>::Zero();
  Eigen::Matrix<S, 3, 1> omega = Eigen::Matrix<S, 3, 1>::Zero();     ///< angular velocity
  Eigen::Matrix<S, 3, 1> velocity = Eigen::Matrix<S, 3, 1>::Zero();  ///< of the origin

  Eigen::Matrix<S, 3, 1> point(const Eigen::Matrix<S, 3, 1>& local) const { return R * local + origin; }
  Eigen::Matrix<S, 3, 1> point_velocity(const Eigen::Matrix<S, 3, 1>& world) const {
    return velocity + omega.cross(world - origin);
  }
};

/// Energy of the skeleton: kinetic, gravitational and the limit springs' [J].
template <class S>
struct SkeletonEnergy {
  S kinetic = 0, gravity = 0, limits = 0;
};

/// A tree of rigid bones. Bone 0 is the root, fixed to the world. Every other bone hangs on
/// one revolute joint from a bone added before it. The generalised coordinates are the angles
/// of the joints that are neither locked nor coupled (the degrees of freedom).
template <class S>
class Skeleton {
 public:
  using scalar = S;
  using vec3 = Eigen::Matrix<S, 3, 1>;
  using mat3 = Eigen::Matrix<S, 3, 3>;

  /// A skeleton with the root bone `root` (its mass is irrelevant: the root does not move).
  explicit Skeleton(BoneSpec<S> root = {"world"}) { bones_.push_back(checked(std::move(root))); }

  /// Adds `bone`, carried by `joint` from the existing bone `joint.parent`. Returns its index.
  index add_bone(BoneSpec<S> bone, JointSpec<S> joint) {
    const index b = bone_count();
    detail::require(joint.parent >= 0 && joint.parent < b,
                    "joint '" + joint.name + "': parent bone " + std::to_string(joint.parent) +
                        " does not exist (bones 0.." + std::to_string(b - 1) + ")");
    detail::require(joint.axis.norm() > S(0) && std::isfinite(static_cast<double>(joint.axis.norm())),
                    "joint '" + joint.name + "': axis must be a finite non-zero vector");
    detail::require(joint.damping >= 0 && joint.limit_stiffness >= 0 && joint.limit_damping >= 0,
                    "joint '" + joint.name + "': damping and limit constants must be >= 0");
    detail::require(joint.lower <= joint.upper, "joint '" + joint.name + "': lower limit above upper limit");
    detail::require(joint.coupled_to < static_cast<index>(joints_.size()),
                    "joint '" + joint.name + "': coupled to joint " + std::to_string(joint.coupled_to) +
                        ", which does not exist yet");
    joint.axis.normalize();
    Joint j{joint, b, -1};
    if (joint.coupled_to >= 0) {
      const Joint& master = joints_[static_cast<std::size_t>(joint.coupled_to)];
      detail::require(master.dof >= 0, "joint '" + joint.name + "': coupled to a joint without a degree of freedom");
      j.dof = master.dof;
    } else if (!joint.locked) {
      j.dof = dof_count_++;
      dof_joint_.push_back(static_cast<index>(joints_.size()));
    }
    bones_.push_back(checked(std::move(bone)));
    joints_.push_back(j);
    return b;
  }

  index bone_count() const { return static_cast<index>(bones_.size()); }
  index joint_count() const { return static_cast<index>(joints_.size()); }
  /// Number of generalised coordinates.
  index dof_count() const { return dof_count_; }
  const BoneSpec<S>& bone(index b) const { return bones_[static_cast<std::size_t>(b)]; }
  /// The joint that carries bone b (b >= 1).
  const JointSpec<S>& joint_of(index b) const { return joints_[static_cast<std::size_t>(b - 1)].spec; }
  const JointSpec<S>& joint(index j) const { return joints_[static_cast<std::size_t>(j)].spec; }
  /// The degree of freedom that drives joint j, or -1 if it is locked.
  index joint_dof(index j) const { return joints_[static_cast<std::size_t>(j)].dof; }
  /// The joint whose angle is dof d.
  index dof_joint(index d) const { return dof_joint_[static_cast<std::size_t>(d)]; }

  /// Bone index by name; throws InvalidInput if there is none.
  index bone_index(const std::string& name) const {
    for (index b = 0; b < bone_count(); ++b)
      if (bones_[static_cast<std::size_t>(b)].name == name) return b;
    throw InvalidInput("sinew: no bone named '" + name + "'");
  }
  /// Joint index by name; throws InvalidInput if there is none.
  index joint_index(const std::string& name) const {
    for (index j = 0; j < joint_count(); ++j)
      if (joints_[static_cast<std::size_t>(j)].spec.name == name) return j;
    throw InvalidInput("sinew: no joint named '" + name + "'");
  }

  /// Whether bone b can move: some joint between it and the root has a degree of freedom.
  bool moves(index b) const {
    for (index c = b; c > 0; c = joints_[static_cast<std::size_t>(c - 1)].spec.parent)
      if (joints_[static_cast<std::size_t>(c - 1)].dof >= 0) return true;
    return false;
  }

  /// Initial generalised coordinates and velocities (from each joint's `angle`, `velocity`).
  void initial_state(S* theta, S* dtheta) const {
    for (index d = 0; d < dof_count_; ++d) {
      const JointSpec<S>& j = joint(dof_joint(d));
      theta[d] = j.angle;
      dtheta[d] = j.velocity;
    }
  }

  /// The bones' poses (and velocities) at the initial state.
  std::vector<Pose<S>> initial_poses() const {
    std::vector<Pose<S>> poses(static_cast<std::size_t>(bone_count()));
    std::vector<S> theta(static_cast<std::size_t>(dof_count())), rate(theta.size(), S(0));
    initial_state(theta.data(), rate.data());
    forward(theta.data(), rate.data(), poses.data());
    return poses;
  }

  /// Angle and rate of joint j for the generalised state (theta, dtheta).
  std::pair<S, S> joint_state(index j, const S* theta, const S* dtheta) const {
    const Joint& jt = joints_[static_cast<std::size_t>(j)];
    if (jt.dof < 0) return {jt.spec.angle, S(0)};
    const S r = ratio(jt);
    return {r * theta[jt.dof], r * dtheta[jt.dof]};
  }

  /// Forward kinematics: the world pose and velocity of every bone (poses has bone_count()).
  void forward(const S* theta, const S* dtheta, Pose<S>* poses) const {
    poses[0] = Pose<S>{};
    for (index j = 0; j < joint_count(); ++j) {
      const Joint& jt = joints_[static_cast<std::size_t>(j)];
      const Pose<S>& p = poses[jt.spec.parent];
      Pose<S>& c = poses[jt.child];
      const auto [angle, rate] = joint_state(j, theta, dtheta);
      const vec3 axis = p.R * jt.spec.axis;
      c.R = p.R * Eigen::AngleAxis<S>(angle, jt.spec.axis).toRotationMatrix();
      c.origin = p.point(jt.spec.anchor);
      c.omega = p.omega + axis * rate;
      c.velocity = p.point_velocity(c.origin);
    }
  }

  /// Adds to tau (per dof) the torque of force F [N] acting at world point p on bone b:
  /// \f$ \tau_j \mathrel{+}= r_j\,((p - p_j) \times F)\cdot \hat a_j \f$ for every joint j that moves b.
  void add_point_force(const Pose<S>* poses, index b, const vec3& p, const vec3& F, S* tau) const {
    for (index c = b; c > 0; c = joints_[static_cast<std::size_t>(c - 1)].spec.parent) {
      const Joint& jt = joints_[static_cast<std::size_t>(c - 1)];
      if (jt.dof < 0) continue;
      const Pose<S>& parent = poses[jt.spec.parent];
      const vec3 axis = parent.R * jt.spec.axis;
      tau[jt.dof] += ratio(jt) * (p - poses[c].origin).cross(F).dot(axis);
    }
  }

  /// Joint accelerations from the equations of motion
  /// \f$ M(\theta)\ddot\theta + h(\theta,\dot\theta) = \tau + \tau_{damp} + \tau_{lim} \f$,
  /// where tau holds the external (muscle) torques per dof. M and h come from the bones'
  /// Jacobians (docs/model.md, "Skeleton").
  void accelerations(const Pose<S>* poses, const S* theta, const S* dtheta, const vec3& gravity, const S* tau,
                     S* ddtheta) const {
    const index n = dof_count_;
    if (n == 0) return;
    build_dynamics(poses, dtheta, gravity);
    for (index d = 0; d < n; ++d) rhs_(d) = tau[d] - h_(d) + passive_torque(d, theta, dtheta);
    const Eigen::Matrix<S, Eigen::Dynamic, 1> x = M_.partialPivLu().solve(rhs_);
    for (index d = 0; d < n; ++d) ddtheta[d] = x(d);
  }

  /// Kinetic, gravitational and limit-spring energy at the given state.
  SkeletonEnergy<S> energy(const Pose<S>* poses, const S* theta, const vec3& gravity) const {
    SkeletonEnergy<S> e;
    for (index b = 1; b < bone_count(); ++b) {
      const BoneSpec<S>& bone = bones_[static_cast<std::size_t>(b)];
      const Pose<S>& p = poses[b];
      const vec3 c = p.point(bone.com);
      const vec3 vc = p.point_velocity(c);
      e.kinetic +=
          S(0.5) * (bone.mass * vc.squaredNorm() + p.omega.dot(p.R * bone.inertia * p.R.transpose() * p.omega));
      e.gravity -= bone.mass * gravity.dot(c);
    }
    for (index d = 0; d < dof_count_; ++d) {
      const JointSpec<S>& j = joint(dof_joint(d));
      const S over = theta[d] > j.upper ? theta[d] - j.upper : (theta[d] < j.lower ? theta[d] - j.lower : S(0));
      e.limits += S(0.5) * j.limit_stiffness * over * over;
    }
    return e;
  }

  /// The joint-space mass matrix at the given poses (for tests and diagnostics).
  Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> mass_matrix(const Pose<S>* poses, const S* dtheta) const {
    build_dynamics(poses, dtheta, vec3::Zero());
    return M_;
  }

 private:
  struct Joint {
    JointSpec<S> spec;
    index child;
    index dof;
  };

  static S ratio(const Joint& j) { return j.spec.coupled_to >= 0 ? j.spec.coupling_ratio : S(1); }

  static BoneSpec<S> checked(BoneSpec<S> b) {
    detail::require(std::isfinite(static_cast<double>(b.mass)) && b.mass >= 0,
                    "bone '" + b.name + "': mass must be >= 0, got " + std::to_string(b.mass));
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 3, 3>> es(b.inertia.template cast<double>());
    detail::require(b.inertia.allFinite() &&
                        (b.inertia - b.inertia.transpose()).norm() <= 1e-9 * (1 + b.inertia.norm()) &&
                        es.eigenvalues().minCoeff() >= -1e-12,
                    "bone '" + b.name + "': inertia must be symmetric positive semi-definite");
    return b;
  }

  /// Joint damping and soft-limit torque of dof d.
  S passive_torque(index d, const S* theta, const S* dtheta) const {
    const JointSpec<S>& j = joint(dof_joint(d));
    S t = -j.damping * dtheta[d];
    if (theta[d] > j.upper) t -= j.limit_stiffness * (theta[d] - j.upper) + j.limit_damping * dtheta[d];
    if (theta[d] < j.lower) t -= j.limit_stiffness * (theta[d] - j.lower) + j.limit_damping * dtheta[d];
    return t;
  }

  /// Fills M_ and h_ from the bones' Jacobians and velocity-product accelerations.
  void build_dynamics(const Pose<S>* poses, const S* dtheta, const vec3& gravity) const {
    const index n = dof_count_;
    M_.setZero(n, n);
    h_.setZero(n);
    rhs_.resize(n);
    bias_alpha_.assign(static_cast<std::size_t>(bone_count()), vec3::Zero());
    bias_acc_.assign(static_cast<std::size_t>(bone_count()), vec3::Zero());
    Jv_.resize(3, n);
    Jw_.resize(3, n);
    for (index b = 1; b < bone_count(); ++b) {
      const Joint& jt = joints_[static_cast<std::size_t>(b - 1)];
      const index pb = jt.spec.parent;
      const Pose<S>& p = poses[pb];
      const Pose<S>& c = poses[b];
      const S rate = jt.dof >= 0 ? ratio(jt) * dtheta[jt.dof] : S(0);
      const vec3 axis = p.R * jt.spec.axis;
      // accelerations at zero joint acceleration (the velocity-product terms)
      const vec3 r = c.origin - p.origin;
      const auto up = static_cast<std::size_t>(pb), ub = static_cast<std::size_t>(b);
      bias_alpha_[ub] = bias_alpha_[up] + p.omega.cross(axis * rate);
      bias_acc_[ub] = bias_acc_[up] + bias_alpha_[up].cross(r) + p.omega.cross(p.omega.cross(r));
      const BoneSpec<S>& bone = bones_[ub];
      if (bone.mass == S(0) && bone.inertia.isZero()) continue;
      const vec3 com = c.point(bone.com);
      const vec3 rc = com - c.origin;
      const vec3 acc_c = bias_acc_[ub] + bias_alpha_[ub].cross(rc) + c.omega.cross(c.omega.cross(rc));
      const mat3 Iw = c.R * bone.inertia * c.R.transpose();
      // Jacobian columns of this bone's com and angular velocity
      Jv_.setZero();
      Jw_.setZero();
      for (index k = b; k > 0; k = joints_[static_cast<std::size_t>(k - 1)].spec.parent) {
        const Joint& a = joints_[static_cast<std::size_t>(k - 1)];
        if (a.dof < 0) continue;
        const vec3 ak = poses[a.spec.parent].R * a.spec.axis;
        Jv_.col(a.dof) += ratio(a) * ak.cross(com - poses[k].origin);
        Jw_.col(a.dof) += ratio(a) * ak;
      }
      M_ += bone.mass * Jv_.transpose() * Jv_ + Jw_.transpose() * Iw * Jw_;
      h_ += Jv_.transpose() * (bone.mass * (acc_c - gravity)) +
            Jw_.transpose() * (Iw * bias_alpha_[ub] + c.omega.cross(Iw * c.omega));
    }
  }

  std::vector<BoneSpec<S>> bones_;
  std::vector<Joint> joints_;
  std::vector<index> dof_joint_;
  index dof_count_ = 0;
  // scratch of the dynamics (sized once, reused every evaluation)
  mutable Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> M_;
  mutable Eigen::Matrix<S, Eigen::Dynamic, 1> h_, rhs_;
  mutable Eigen::Matrix<S, 3, Eigen::Dynamic> Jv_, Jw_;
  mutable std::vector<vec3> bias_alpha_, bias_acc_;
};

}  // namespace sinew
