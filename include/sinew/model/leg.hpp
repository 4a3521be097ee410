// The default right lower limb: pelvis, thigh, patella, shank and foot after de Leva (1996),
// and the paper's six knee muscles as spring chains with forces after Delp et al. (1990).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "sinew/skeleton/skeleton.hpp"
#include "sinew/tissue/spring_muscle.hpp"

namespace sinew::model {

/// Segment parameters of one de Leva (1996) segment, male values of Table 4: mass fraction of
/// body mass, length [m], centre of mass from the proximal end as a fraction of length, and the
/// radii of gyration (sagittal, transverse, longitudinal) as fractions of length.
struct DeLevaSegment {
  double mass_fraction, length, com_fraction, r_sagittal, r_transverse, r_longitudinal;
};
inline constexpr DeLevaSegment de_leva_thigh{0.1416, 0.4222, 0.4095, 0.329, 0.329, 0.149};
inline constexpr DeLevaSegment de_leva_shank{0.0433, 0.4340, 0.4459, 0.255, 0.249, 0.103};
inline constexpr DeLevaSegment de_leva_foot{0.0137, 0.2581, 0.4415, 0.257, 0.245, 0.124};

/// Names of the bones, joints and muscles of the default leg.
struct LegNames {
  static constexpr const char* pelvis = "pelvis";
  static constexpr const char* thigh = "thigh";
  static constexpr const char* patella = "patella";
  static constexpr const char* shank = "shank";
  static constexpr const char* foot = "foot";
  static constexpr const char* hip = "hip";
  static constexpr const char* knee = "knee";
  static constexpr const char* ankle = "ankle";
};

/// Settings of the default leg.
template <class S>
struct LegOptions {
  S body_mass = 73;              ///< [kg], de Leva's reference male
  bool hip_locked = true;        ///< the thigh is fixed to the world
  bool ankle_locked = true;      ///< the foot moves with the shank
  S knee_angle = 0;              ///< initial flexion [rad]
  S knee_damping = S(0.5);       ///< [N m s/rad]
  S knee_upper = S(2.44);        ///< soft flexion limit [rad] (140 deg)
  S knee_limit_stiffness = 200;  ///< [N m/rad]
  S knee_limit_damping = 5;      ///< [N m s/rad]
  /// Patella rotation per radian of knee flexion: a massless bone coupled to the knee that keeps
  /// the quadriceps in front of the joint (a simplification of patellar kinematics).
  S patella_ratio = S(0.5);
};

/// A bone from a de Leva segment along -z (thigh, shank) with its inertia about the com.
template <class S>
BoneSpec<S> de_leva_bone(const std::string& name, const DeLevaSegment& seg, S body_mass) {
  const S m = S(seg.mass_fraction) * body_mass, l = S(seg.length);
  BoneSpec<S> b{name, m, Eigen::Matrix<S, 3, 1>(0, 0, -S(seg.com_fraction) * l), Eigen::Matrix<S, 3, 3>::Zero()};
  // x is medio-lateral (sagittal axis), y antero-posterior, z longitudinal
  b.inertia.diagonal() << m * S(seg.r_sagittal * seg.r_sagittal) * l * l,
      m * S(seg.r_transverse * seg.r_transverse) * l * l, m * S(seg.r_longitudinal * seg.r_longitudinal) * l * l;
  return b;
}

/// The skeleton of a right leg. World axes: x lateral, y anterior, z superior; the hip centre
/// is the origin. Positive knee angles flex the knee.
template <class S>
Skeleton<S> leg_skeleton(const LegOptions<S>& o = {}) {
  using vec3 = Eigen::Matrix<S, 3, 1>;
  const S thigh_l = S(de_leva_thigh.length), shank_l = S(de_leva_shank.length);
  Skeleton<S> sk(BoneSpec<S>{LegNames::pelvis});
  JointSpec<S> hip{LegNames::hip, 0, vec3(0, 0, 0), vec3(1, 0, 0)};
  hip.locked = o.hip_locked;
  const index thigh = sk.add_bone(de_leva_bone(LegNames::thigh, de_leva_thigh, o.body_mass), hip);
  JointSpec<S> knee{LegNames::knee, thigh, vec3(0, 0, -thigh_l), vec3(-1, 0, 0), o.knee_angle};
  knee.damping = o.knee_damping;
  knee.lower = 0;
  knee.upper = o.knee_upper;
  knee.limit_stiffness = o.knee_limit_stiffness;
  knee.limit_damping = o.knee_limit_damping;
  const index shank = sk.add_bone(de_leva_bone(LegNames::shank, de_leva_shank, o.body_mass), knee);
  JointSpec<S> pat{LegNames::patella, thigh, vec3(0, 0, -thigh_l), vec3(-1, 0, 0)};
  pat.coupled_to = sk.joint_index(LegNames::knee);
  pat.coupling_ratio = o.patella_ratio;
  pat.locked = true;
  sk.add_bone(BoneSpec<S>{LegNames::patella}, pat);
  // the foot's long axis points anterior; its com lies in front of and below the ankle
  BoneSpec<S> foot = de_leva_bone(LegNames::foot, de_leva_foot, o.body_mass);
  const S foot_l = S(de_leva_foot.length);
  foot.com = vec3(0, S(de_leva_foot.com_fraction) * foot_l - S(0.05), S(-0.05));
  foot.inertia.diagonal() << foot.mass * S(de_leva_foot.r_sagittal * de_leva_foot.r_sagittal) * foot_l * foot_l,
      foot.mass * S(de_leva_foot.r_longitudinal * de_leva_foot.r_longitudinal) * foot_l * foot_l,
      foot.mass * S(de_leva_foot.r_transverse * de_leva_foot.r_transverse) * foot_l * foot_l;
  JointSpec<S> ankle{LegNames::ankle, shank, vec3(0, 0, -shank_l), vec3(1, 0, 0)};
  ankle.locked = o.ankle_locked;
  sk.add_bone(foot, ankle);
  return sk;
}

/// Constants of one knee muscle: attachments (bone name, point in its frame [m]), F_max [N]
/// after Delp et al. (1990), mass [kg] after Ward et al. (2009), passive stiffness [N/m].
template <class S>
struct KneeMuscle {
  const char* name;
  const char* origin_bone;
  Eigen::Matrix<S, 3, 1> origin;
  const char* insertion_bone;
  Eigen::Matrix<S, 3, 1> insertion;
  S max_force, mass, stiffness;
  bool flexor;  ///< biceps femoris heads: the active flexors of the paper's experiment
};

/// The paper's six muscles: the biceps femoris (long and short head) and the four heads of the
/// quadriceps. Attachment points are approximate, read off standard anatomy (docs/model.md).
template <class S>
std::vector<KneeMuscle<S>> knee_muscle_table() {
  using v = Eigen::Matrix<S, 3, 1>;
  return {
      {"biceps_femoris_long", LegNames::pelvis, v(-0.03, -0.055, -0.06), LegNames::shank, v(0.035, -0.025, -0.045), 717,
       S(0.11), 2000, true},
      {"biceps_femoris_short", LegNames::thigh, v(0.01, -0.02, -0.22), LegNames::shank, v(0.035, -0.025, -0.045), 402,
       S(0.10), 2000, true},
      {"rectus_femoris", LegNames::pelvis, v(0.0, 0.04, 0.03), LegNames::patella, v(0.0, 0.06, 0.0), 779, S(0.11), 1500,
       false},
      {"vastus_lateralis", LegNames::thigh, v(0.04, 0.01, -0.08), LegNames::patella, v(0.01, 0.06, 0.0), 1871, S(0.38),
       1500, false},
      {"vastus_medialis", LegNames::thigh, v(-0.015, 0.015, -0.12), LegNames::patella, v(-0.01, 0.06, 0.0), 1294,
       S(0.24), 1500, false},
      {"vastus_intermedius", LegNames::thigh, v(0.0, 0.03, -0.12), LegNames::patella, v(0.0, 0.06, 0.0), 1365, S(0.17),
       1500, false},
  };
}

/// Spring-chain specs of the six knee muscles on `sk` (a skeleton from leg_skeleton), with
/// `segments` springs each and the damping ratio `zeta` of each spring with its end point.
template <class S>
std::vector<MuscleSpec<S>> knee_muscles(const Skeleton<S>& sk, index segments = 8, S zeta = S(0.2)) {
  std::vector<MuscleSpec<S>> out;
  for (const KneeMuscle<S>& km : knee_muscle_table<S>()) {
    MuscleSpec<S> m;
    m.name = km.name;
    m.origin = {sk.bone_index(km.origin_bone), km.origin};
    m.insertion = {sk.bone_index(km.insertion_bone), km.insertion};
    m.segments = segments;
    m.mass = km.mass;
    m.stiffness = km.stiffness;
    m.max_force = km.max_force;
    // D = 2 zeta sqrt(k m) for one spring and one point
    const S k = S(segments) * km.stiffness, pm = km.mass / S(segments + 1);
    m.damping = S(2) * zeta * std::sqrt(k * pm);
    out.push_back(m);
  }
  return out;
}

}  // namespace sinew::model
