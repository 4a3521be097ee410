// An independent check of the Hill muscle against MuJoCo (docs/benchmarks.md, "A peer: MuJoCo's
// muscle"): one hinge knee, a shank hanging from a fixed thigh, a flexor behind and an extensor
// in front, each a straight tendon between two sites. MuJoCo runs its `muscle` actuators; sinew
// the same knee with HillContraction<MuJoCoCurves>, each muscle one spring between its two
// attachments (stiffness 1e-9 N/m, no damper: the contraction's tension alone). Both take the
// semi-implicit Euler step at dt 1e-4 s under the same excitations. Prints the curves' largest
// difference from mju_muscleGain and mju_muscleBias, and the knee angle of both every 0.1 s.
//   mujoco_knee [--check DEG] [--json PATH --commit SHA]
//     --check: exit 1 if the angles differ by more than DEG anywhere
//     --json: also write the table as docs/data's runs (benchmarks/tables.py prints it)
#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <sinew/sinew.hpp>

namespace {

using S = double;
constexpr S dt = 1e-4, duration = 1.0;
constexpr S shank_mass = 3.5, shank_com = 0.2, ixx = 0.05, izz = 0.005;
// sites: thigh (world) and shank (frame at the knee, 0.4 m below the thigh's origin)
const S flexor_origin[3] = {-0.03, 0, -0.2}, flexor_insertion[3] = {-0.03, 0, -0.05};
const S extensor_origin[3] = {0.03, 0, -0.2}, extensor_insertion[3] = {0.045, 0, -0.04};
constexpr S f_max[2] = {400, 300};
constexpr S range0 = 0.75, range1 = 1.05;

/// Each muscle's excitation at time t: the flexor ramps up and holds, the extensor pulses.
S excitation(int muscle, S t) {
  if (muscle == 0) return std::clamp((t - 0.05) / 0.3, S(0), S(1)) * 0.8;
  return t > 0.5 && t < 0.8 ? S(0.6) : S(0.1);
}

/// The straight length of muscle i at knee angle 0 [m]: its length range is set about it.
S rest_length(int i) {
  const S* o = i == 0 ? flexor_origin : extensor_origin;
  const S* n = i == 0 ? flexor_insertion : extensor_insertion;
  return std::hypot(o[0] - n[0], o[1] - n[1], o[2] - (n[2] - 0.4));
}
/// Its MuJoCo lengthrange: the fibres at their optimal length at angle 0, half the length tendon.
std::pair<S, S> length_range(int i) {
  const S l = rest_length(i), lo = 0.5 * l, lts = l - lo;
  return {lts + range0 * lo, lts + range1 * lo};
}

std::string mjcf() {
  char b[4096];
  const auto r0 = length_range(0), r1 = length_range(1);
  std::snprintf(b, sizeof b, R"(<mujoco model="knee">
  <compiler><lengthrange mode="none"/></compiler>
  <option timestep="%g" gravity="0 0 -9.81" integrator="Euler"/>
  <worldbody>
    <site name="flex_o" pos="%g %g %g"/>
    <site name="ext_o" pos="%g %g %g"/>
    <body name="shank" pos="0 0 -0.4">
      <joint name="knee" type="hinge" axis="0 1 0"/>
      <inertial pos="0 0 %g" mass="%g" diaginertia="%g %g %g"/>
      <site name="flex_i" pos="%g %g %g"/>
      <site name="ext_i" pos="%g %g %g"/>
    </body>
  </worldbody>
  <tendon>
    <spatial name="flexor"><site site="flex_o"/><site site="flex_i"/></spatial>
    <spatial name="extensor"><site site="ext_o"/><site site="ext_i"/></spatial>
  </tendon>
  <actuator>
    <muscle name="flexor" tendon="flexor" force="%g" range="%g %g" lengthrange="%.17g %.17g"/>
    <muscle name="extensor" tendon="extensor" force="%g" range="%g %g" lengthrange="%.17g %.17g"/>
  </actuator>
</mujoco>)",
                dt, flexor_origin[0], flexor_origin[1], flexor_origin[2], extensor_origin[0], extensor_origin[1],
                extensor_origin[2], -shank_com, shank_mass, ixx, ixx, izz, flexor_insertion[0], flexor_insertion[1],
                flexor_insertion[2], extensor_insertion[0], extensor_insertion[1], extensor_insertion[2], f_max[0],
                range0, range1, r0.first, r0.second, f_max[1], range0, range1, r1.first, r1.second);
  return b;
}

using Muscles = sinew::SpringMuscle<S, sinew::HillContraction<sinew::MuJoCoCurves>>;
using Knee = sinew::Scene<sinew::SemiImplicitEuler, sinew::NoCollision, sinew::Serial, Muscles>;

Knee sinew_knee() {
  sinew::Skeleton<S> sk(sinew::BoneSpec<S>{"thigh"});
  sinew::BoneSpec<S> shank{"shank"};
  shank.mass = shank_mass;
  shank.com = {0, 0, -shank_com};
  shank.inertia = Eigen::Vector3d(ixx, ixx, izz).asDiagonal();
  sinew::JointSpec<S> knee{"knee", 0, {0, 0, -0.4}, {0, 1, 0}};
  sk.add_bone(shank, knee);
  std::vector<sinew::MuscleSpec<S>> specs;
  for (int i = 0; i < 2; ++i) {
    const S* o = i == 0 ? flexor_origin : extensor_origin;
    const S* n = i == 0 ? flexor_insertion : extensor_insertion;
    sinew::MuscleSpec<S> m;
    m.name = i == 0 ? "flexor" : "extensor";
    m.origin = {0, {o[0], o[1], o[2]}};
    m.insertion = {1, {n[0], n[1], n[2]}};
    m.segments = 1;
    m.mass = 0.01;       // its two points are attached: no dynamics of their own
    m.stiffness = 1e-9;  // the chain's spring: next to nothing beside the contraction
    m.max_force = f_max[i];
    const auto lr = length_range(i);
    m.fibre = sinew::mujoco_fibre<S>(range0, range1, lr.first, lr.second);
    specs.push_back(m);
  }
  sinew::SceneOptions<S> o;
  o.dt = dt;
  o.gravity = {0, 0, -9.81};
  return Knee(sk, o, Muscles(specs));
}

/// The largest difference of sinew's MuJoCo curves from MuJoCo's own over lengths and speeds,
/// relative to F_max.
double curve_difference() {
  const S lr[2] = {0.2, 0.3};
  const sinew::MuscleFibre<S> f = sinew::mujoco_fibre<S>(range0, range1, lr[0], lr[1]);
  const mjtNum prm[9] = {range0, range1, 100, 200, 0.5, 1.6, 1.5, 1.3, 1.2};
  double worst = 0;
  for (S len = 0.15; len <= 0.42; len += 0.001)
    for (S vel = -0.7; vel <= 0.7; vel += 0.01) {
      const S sinew_t = sinew::HillContraction<sinew::MuJoCoCurves>::tension(f, S(100), S(1), len, vel) -
                        sinew::HillContraction<sinew::MuJoCoCurves>::tension(f, S(100), S(0), len, vel);
      const S sinew_p = sinew::HillContraction<sinew::MuJoCoCurves>::tension(f, S(100), S(0), len, vel);
      worst = std::max(worst, std::abs(sinew_t + mju_muscleGain(len, vel, lr, 1.0, prm)) / 100);
      worst = std::max(worst, std::abs(sinew_p + mju_muscleBias(len, lr, 1.0, prm)) / 100);
    }
  return worst;
}

}  // namespace

int main(int argc, char** argv) {
  double check = -1;
  std::string json, commit = "unknown";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--check" && i + 1 < argc) {
      check = std::atof(argv[++i]);
    } else if (a == "--json" && i + 1 < argc) {
      json = argv[++i];
    } else if (a == "--commit" && i + 1 < argc) {
      commit = argv[++i];
    } else {
      std::fprintf(stderr, "mujoco_knee: unknown option '%s' (mujoco_knee [--check DEG] [--json PATH --commit SHA])\n",
                   argv[i]);
      return 2;
    }
  }
  std::string rows;
  const double curves = curve_difference();

  char error[1000] = "";
  mjVFS vfs;
  mj_defaultVFS(&vfs);
  const std::string xml = mjcf();
  mj_makeEmptyFileVFS(&vfs, "knee.xml", int(xml.size()));
  std::copy(xml.begin(), xml.end(), static_cast<char*>(vfs.filedata[vfs.nfile - 1]));
  mjModel* model = mj_loadXML("knee.xml", &vfs, error, sizeof error);
  if (!model) {
    std::fprintf(stderr, "mujoco_knee: MuJoCo refused the model: %s\n", error);
    return 2;
  }
  mjData* data = mj_makeData(model);
  Knee knee = sinew_knee();
  auto& m = knee.tissue<0>();

  std::printf(
      "# The knee under MuJoCo's muscle and sinew's HillContraction<MuJoCoCurves> "
      "(benchmarks/peer/mujoco_knee.cpp)\n\n");
  std::printf("MuJoCo %s; curves' largest difference from mju_muscleGain and mju_muscleBias: %.2e F_max\n\n",
              mj_versionString(), curves);
  std::printf("| t [s] | flexor u | extensor u | MuJoCo knee [deg] | sinew knee [deg] | difference [deg] |\n");
  std::printf("|---:|---:|---:|---:|---:|---:|\n");
  double worst = 0;
  const long steps = std::lround(duration / dt);
  for (long s = 0; s <= steps; ++s) {
    const S t = S(s) * dt;
    const double a = data->qpos[0] * 180 / M_PI, b = knee.joint_angle(0) * 180 / M_PI;
    worst = std::max(worst, std::abs(a - b));
    if (s % 1000 == 0) {
      std::printf("| %.1f | %.2f | %.2f | %.4f | %.4f | %+.2e |\n", t, excitation(0, t), excitation(1, t), a, b, b - a);
      char row[400];
      std::snprintf(row, sizeof row,
                    "%s{\"arguments\": \"t = %.1f s\", \"flexor_excitation\": %.2f, \"extensor_excitation\": %.2f, "
                    "\"mujoco_knee_deg\": %.6f, \"sinew_knee_deg\": %.6f, \"difference_deg\": %.3e}",
                    rows.empty() ? "" : ",\n    ", t, excitation(0, t), excitation(1, t), a, b, b - a);
      rows += row;
    }
    if (s == steps) break;
    for (int i = 0; i < 2; ++i) {
      data->ctrl[i] = excitation(i, t);
      m.set_excitation(i, excitation(i, t));
    }
    mj_step(model, data);
    knee.step();
  }
  std::printf("\nlargest difference of the knee angle over %.1f s: %.3e deg\n", duration, worst);
  if (!json.empty()) {
    char date[32];
    const std::time_t now = std::time(nullptr);
    std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%S+00:00", std::gmtime(&now));
    std::ofstream f(json);
    f << "{\"context\": {\"date\": \"" << date << "\", \"num_cpus\": " << std::thread::hardware_concurrency()
      << ", \"cpu\": \"MuJoCo " << mj_versionString() << "\", \"commit\": \"" << commit
      << "\", \"curves_difference_fmax\": " << curves << ", \"largest_difference_deg\": " << worst
      << "},\n  \"runs\": [\n    " << rows << "]}\n";
    if (!f) {
      std::fprintf(stderr, "mujoco_knee: %s: cannot write\n", json.c_str());
      return 2;
    }
  }
  mj_deleteData(data);
  mj_deleteModel(model);
  mj_deleteVFS(&vfs);
  if (check >= 0 && !(worst <= check)) {
    std::fprintf(stderr, "mujoco_knee: the knee angles differ by %.3g deg, more than %.3g deg\n", worst, check);
    return 1;
  }
  return 0;
}
