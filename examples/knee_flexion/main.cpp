// The paper's experiment: the biceps femoris contracts and flexes the knee while the four heads
// of the quadriceps stay passive and stretch, inside a shape-matching fat lattice kept out of
// the muscles by closest-point projection. Prints a table with the diagnostics, writes CSV.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <sinew/sinew.hpp>

namespace {

using S = double;
template <class Rule>
using KneeScene =
    sinew::Scene<sinew::SemiImplicitEuler, Rule, sinew::OpenMP, sinew::SpringMuscle<S>, sinew::ShapeMatchingSkin<S>>;

struct Args {
  S duration = 3.0;    // [s]
  S dt = 2e-4;         // [s]
  S activation = 0.7;  // peak activation of the biceps femoris
  S report = 0.1;      // table interval [s]
  std::string out = "out/knee";
  std::string collision = "projection";  // or "full", "none"
  sinew::model::FatOptions<S> fat;       // the fat lattice
};

void usage() {
  std::puts(
      "knee_flexion [options]\n"
      "  --duration S     simulated time in seconds (default 3)\n"
      "  --dt S           time step in seconds (default 2e-4)\n"
      "  --activation A   peak activation of the biceps femoris, in [0, 1] (default 0.7)\n"
      "  --report S       interval of the printed table in seconds (default 0.1)\n"
      "  --out DIR        output folder for knee_flexion.csv (default out/knee)\n"
      "  --collision R    projection (the paper's closest-point rule, default), full (swept\n"
      "                   point-triangle tests, muscle-muscle and muscle-bone contact) or none\n"
      "  --rays N         fat lattice: points per ring around the leg (default 24)\n"
      "  --ring-spacing S fat lattice: distance between rings in metres (default 0.01)\n"
      "  --layers N       fat lattice: elements through the thickness (default 1)\n"
      "  --knee-stiffness K  fat element stiffness within the knee band in N/m (default 600)\n"
      "  --help           this text");
}

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw sinew::InvalidInput("knee_flexion: " + k + " needs a value");
      return argv[++i];
    };
    // a number that is all of the argument and passes `ok`, else an error naming the option
    auto number = [&](bool (*ok)(double), const char* what) {
      const std::string v = value();
      std::size_t used = 0;
      double d = 0;
      try {
        d = std::stod(v, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != v.size() || !std::isfinite(d) || !ok(d))
        throw sinew::InvalidInput("knee_flexion: " + k + " needs " + what + ", not '" + v + "'");
      return d;
    };
    auto positive = [](double d) { return d > 0; };
    auto count = [](double d) { return d >= 1 && d == std::floor(d) && d < 1e6; };
    if (k == "--help" || k == "-h") {
      usage();
      std::exit(0);
    } else if (k == "--duration") {
      a.duration = number(positive, "a positive time");
    } else if (k == "--dt") {
      a.dt = number(positive, "a positive time step");
    } else if (k == "--activation") {
      a.activation = number([](double d) { return d >= 0 && d <= 1; }, "an activation in [0, 1]");
    } else if (k == "--report") {
      a.report = number(positive, "a positive interval");
    } else if (k == "--rays") {
      a.fat.rays = static_cast<sinew::index>(
          number([](double d) { return d >= 3 && d == std::floor(d) && d < 1e4; }, "a whole number of at least 3"));
    } else if (k == "--ring-spacing") {
      a.fat.ring_spacing = number(positive, "a positive distance");
    } else if (k == "--layers") {
      a.fat.layers = static_cast<sinew::index>(number(count, "a whole number of at least 1"));
    } else if (k == "--knee-stiffness") {
      a.fat.knee_stiffness = number(positive, "a positive stiffness");
    } else if (k == "--out") {
      a.out = value();
    } else if (k == "--collision") {
      a.collision = value();
      if (a.collision != "projection" && a.collision != "full" && a.collision != "none")
        throw sinew::InvalidInput("knee_flexion: --collision takes projection, full or none, not '" + a.collision +
                                  "'");
    } else {
      throw sinew::InvalidInput("knee_flexion: unknown option " + k + " (see --help)");
    }
  }
  return a;
}

/// The flexion with the collision rule Rule; returns the exit code.
template <class Rule>
int run(const Args& args) {
  // the default leg and its six muscles
  sinew::model::KneeModel<S> model = sinew::model::knee_model<S>({}, args.fat);
  std::printf("fat lattice: %ld points, %ld elements\n", long(model.fat.point_count()),
              long(model.fat.element_count()));
  sinew::SceneOptions<S> options;
  options.dt = args.dt;
  options.check_interval = 10;  // energy and NaN checks every 10 steps (2 ms)
  KneeScene<Rule> scene(model.skeleton, options, model.muscles, model.fat);

  const sinew::index knee = scene.skeleton().joint_index(sinew::model::LegNames::knee);
  const sinew::index knee_dof = scene.skeleton().joint_dof(knee);
  auto& m = scene.template tissue<0>();
  std::vector<sinew::index> flexors = {m.muscle_index("biceps_femoris_long"), m.muscle_index("biceps_femoris_short")};

  std::filesystem::create_directories(args.out);
  const std::string csv_path = args.out + "/knee_flexion.csv";
  std::ofstream csv(csv_path);
  csv << "time_s,knee_angle_deg,knee_velocity_deg_s,knee_muscle_torque_Nm";
  for (sinew::index i = 0; i < m.muscle_count(); ++i) csv << ',' << m.muscle(i).name << "_N";
  for (sinew::index i = 0; i < m.muscle_count(); ++i) csv << ',' << m.muscle(i).name << "_length_m";
  csv << ",activation,worst_volume_ratio,mean_volume_ratio,inverted,max_penetration_m,muscle_volume_min,"
         "muscle_volume_max\n";

  std::printf("%7s %9s %9s %8s %8s %8s %8s %8s %5s %9s %8s\n", "t [s]", "knee[deg]", "tau[N m]", "BFlh[N]", "BFsh[N]",
              "RF[N]", "VL[N]", "worstV", "inv", "pen[mm]", "musV");
  sinew::index worst_inverted = 0;
  S worst_ratio = 1, worst_muscle = 0;
  auto report = [&]() {
    const auto x = scene.template positions<0>();
    const auto v = scene.template velocities<0>();
    const S angle = scene.joint_angle(knee) * 180 / M_PI;
    const S tau = scene.muscle_torques()[static_cast<std::size_t>(knee_dof)];
    csv << scene.time() << ',' << angle << ',' << scene.joint_velocity(knee) * 180 / M_PI << ',' << tau;
    for (sinew::index i = 0; i < m.muscle_count(); ++i) csv << ',' << m.tension(x, v, i);
    for (sinew::index i = 0; i < m.muscle_count(); ++i) csv << ',' << m.length(x, i);
    const sinew::Diagnostics<S> d = sinew::diagnose(scene);
    const auto [vmin, vmax] = std::minmax_element(d.muscle_volume_ratio.begin(), d.muscle_volume_ratio.end());
    csv << ',' << m.activation(flexors[0]) << ',' << d.worst_volume_ratio << ',' << d.mean_volume_ratio << ','
        << d.inverted << ',' << d.max_penetration << ',' << *vmin << ',' << *vmax << '\n';
    std::printf("%7.3f %9.2f %9.3f %8.1f %8.1f %8.1f %8.1f %8.3f %5ld %9.3f %8.4f\n", scene.time(), angle, tau,
                m.tension(x, v, 0), m.tension(x, v, 1), m.tension(x, v, 2), m.tension(x, v, 3), d.worst_volume_ratio,
                long(d.inverted), d.max_penetration * 1e3, std::abs(*vmin - 1) > std::abs(*vmax - 1) ? *vmin : *vmax);
    worst_inverted = std::max(worst_inverted, d.inverted);
    worst_ratio = std::min(worst_ratio, d.worst_volume_ratio);
    worst_muscle = std::max({worst_muscle, std::abs(*vmin - 1), std::abs(*vmax - 1)});
  };

  // step, setting the activation before each step, and report at fixed intervals
  const auto steps = static_cast<sinew::index>(std::llround(args.duration / args.dt));
  const auto every = std::max<sinew::index>(1, static_cast<sinew::index>(std::llround(args.report / args.dt)));
  report();
  S max_angle = 0;
  for (sinew::index s = 1; s <= steps; ++s) {
    for (sinew::index f : flexors) m.set_activation(f, sinew::model::flexor_activation(scene.time(), args.activation));
    scene.step();
    max_angle = std::max(max_angle, scene.joint_angle(knee));
    if (s % every == 0) report();
  }
  std::printf(
      "peak knee flexion %.1f deg; worst fat element volume ratio %.3f; most inverted elements at a report %ld;\n"
      "largest muscle volume change %.2f %%; table written to %s\n",
      max_angle * 180 / M_PI, worst_ratio, long(worst_inverted), 100 * worst_muscle, csv_path.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) try {
  const Args args = parse(argc, argv);
  std::printf("collision rule: %s\n", args.collision.c_str());
  if (args.collision == "full") return run<sinew::FullCollision>(args);
  if (args.collision == "none") return run<sinew::NoCollision>(args);
  return run<sinew::ClosestPointProjection>(args);
} catch (const sinew::Unstable& e) {
  std::fprintf(stderr, "%s\nThe table holds the rows before the failure.\n", e.what());
  return 2;
} catch (const std::exception& e) {
  std::fprintf(stderr, "%s\n", e.what());
  return 1;
}
