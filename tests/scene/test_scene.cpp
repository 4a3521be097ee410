// Scene: the knee flexes from the biceps femoris, the step is deterministic across threads (a
// the scene's in a memory space on the host too), instability is caught and named, and bad options are rejected.
#include <cmath>
#include <cstring>
#include <vector>

#include <catch2/catch.hpp>
#include <sinew/sinew.hpp>

#include "../support/chain.hpp"

namespace {

using S = double;
template <class I, class E = sinew::Serial>
using KneeScene = sinew::Scene<I, sinew::NoCollision, E, sinew::SpringMuscle<S>>;

template <class I, class E = sinew::Serial>
KneeScene<I, E> knee_scene(S dt = 1e-4, E exec = {}) {
  auto leg = sinew::model::leg_skeleton<S>();
  sinew::SceneOptions<S> o;
  o.dt = dt;
  return KneeScene<I, E>(leg, o, sinew::SpringMuscle<S>(sinew::model::knee_muscles<S>(leg)), I{}, {}, exec);
}

}  // namespace

TEMPLATE_TEST_CASE("Scene: contracting the biceps femoris flexes the knee and stretches the quadriceps", "[scene]",
                   sinew::SemiImplicitEuler, sinew::VelocityVerlet, sinew::RK4) {
  auto scene = knee_scene<TestType>();
  auto& m = scene.template tissue<0>();
  const auto rf = m.muscle_index("rectus_femoris"), vl = m.muscle_index("vastus_lateralis");
  const S rf0 = m.length(scene.template positions<0>(), rf), vl0 = m.length(scene.template positions<0>(), vl);
  m.set_activation(m.muscle_index("biceps_femoris_long"), 0.7);
  m.set_activation(m.muscle_index("biceps_femoris_short"), 0.7);
  const sinew::index knee = scene.skeleton().joint_index("knee");
  // the flexors pull behind the knee axis: a positive (flexing) torque, then a flexed knee
  scene.advance(0.01);
  CHECK(scene.muscle_torques()[0] > 0);
  scene.advance(0.4);
  CHECK(scene.joint_angle(knee) > 20 * M_PI / 180);
  // the passive quadriceps lengthen as the patella rolls forward over the knee
  CHECK(m.length(scene.template positions<0>(), rf) > rf0);
  CHECK(m.length(scene.template positions<0>(), vl) > vl0);
  CHECK(m.activation(rf) == 0);
}

TEST_CASE("Scene: results are bitwise the same on Serial and on 1 and 2 OpenMP threads", "[scene]") {
  auto run = [](auto scene) {
    auto& m = scene.template tissue<0>();
    m.set_activation(0, 0.6);
    m.set_activation(1, 0.6);
    for (int i = 0; i < 2000; ++i) scene.step();
    const auto x = scene.template positions<0>();
    std::vector<S> out(x.x, x.x + 3 * x.size);
    out.push_back(scene.joint_angle(1));
    return out;
  };
  const auto serial = run(knee_scene<sinew::SemiImplicitEuler>());
  const auto one = run(knee_scene<sinew::SemiImplicitEuler, sinew::OpenMP>(1e-4, sinew::OpenMP{0, 1}));
  // scene_serial_below_points = 0: every pass of this small scene in parallel, not the one-thread decision
  const auto two = run(knee_scene<sinew::SemiImplicitEuler, sinew::OpenMP>(1e-4, sinew::OpenMP{0, 2, 0}));
  REQUIRE(serial.size() == one.size());
  CHECK(std::memcmp(serial.data(), one.data(), serial.size() * sizeof(S)) == 0);
  CHECK(std::memcmp(serial.data(), two.data(), serial.size() * sizeof(S)) == 0);
}

TEST_CASE("DeviceArrays: uploading a tissue's parameters again keeps their device addresses", "[scene][exec]") {
  // a collision rule's meshes and kernels built before hold these addresses: an activation's upload
  // writes into the same memory, and a changed array arrives there
  const auto model = sinew::model::knee_model_from_slices<S>(sinew::model::leg_phantom());
  sinew::SpringMuscle<S> muscles = model.muscles;
  sinew::Skeleton<S> sk = model.skeleton;
  std::vector<sinew::Pose<S>> poses(std::size_t(sk.bone_count()));
  std::vector<S> q(std::size_t(sk.dof_count()), 0), v = q;
  sk.forward(q.data(), v.data(), poses.data());
  muscles.bind(sk);
  const sinew::index n = muscles.point_count();
  std::vector<S> x(std::size_t(3 * n)), u(std::size_t(3 * n));
  muscles.initial_state(poses.data(), sinew::points_in_blocks(x.data(), n), sinew::points_in_blocks(u.data(), n));
  REQUIRE(muscles.surface() != nullptr);
  sinew::DeviceArrays<sinew::HostDevice<>> arrays(muscles);
  const sinew::Points<const S> none{};
  const auto before = muscles.kernel(arrays, none, none, sinew::Points<S>{}, {0, 0, 0});
  const auto* triangles = muscles.surface()->triangle_data(arrays);
  const auto springs = static_cast<sinew::index>(muscles.spring_stiffness().size());
  const std::vector<S> rest_before(before.rest_eff, before.rest_eff + springs);
  muscles.set_activation(0, 0.7);
  arrays.upload_parameters(muscles);
  const auto after = muscles.kernel(arrays, none, none, sinew::Points<S>{}, {0, 0, 0});
  CHECK(after.rest_eff == before.rest_eff);
  CHECK(after.k == before.k);
  CHECK(muscles.surface()->triangle_data(arrays) == triangles);
  // the activated muscle's shorter effective rest lengths are there, as on the host
  const auto host = muscles.kernel(none, none, sinew::Points<S>{}, {0, 0, 0});
  sinew::index changed = 0;
  for (sinew::index j = 0; j < springs; ++j) {
    CHECK(after.rest_eff[j] == host.rest_eff[j]);
    changed += after.rest_eff[j] != rest_before[std::size_t(j)];
  }
  CHECK(changed >= muscles.muscle(0).segments);
}

TEST_CASE("Scene on HostDevice: the knee's steps are bitwise the same on Serial and on 2 OpenMP threads",
          "[scene][exec]") {
  // the knee's whole model without a collision rule, every pass of 2 threads in parallel: each
  // pass writes its own elements, the sums run in Serial's blocks and order
  const auto model = sinew::model::knee_model_from_slices<S>(sinew::model::leg_phantom());
  sinew::SceneOptions<S> o;
  o.dt = 6e-4;
  auto run = [&](auto device) {
    sinew::Scene<sinew::SemiImplicitEuler, sinew::ClosestPointProjection, decltype(device), sinew::SpringMuscle<S>,
                 sinew::ShapeMatchingSkin<S>>
        scene(model.skeleton, o, model.muscles, model.fat, {}, {}, device);
    scene.template update_tissue<0>([](auto& m) { m.set_activation(0, 0.6), m.set_activation(1, 0.6); });
    for (int i = 0; i < 200; ++i) scene.step();
    const sinew::ConstStateView<S> st = scene.download().state();
    return std::vector<S>(st.q, st.q + st.n);
  };
  const auto serial = run(sinew::HostDevice<sinew::Serial>{});
  const auto two = run(sinew::HostDevice<sinew::OpenMP>{sinew::OpenMP{0, 2, 0}});
  REQUIRE(serial.size() == two.size());
  CHECK(std::memcmp(serial.data(), two.data(), serial.size() * sizeof(S)) == 0);
}

TEST_CASE("Scene: OpenMP decides once for every pass, by the scene's points", "[scene][exec]") {
  // the knee's muscles: 6 muscles of 8 segments, 54 points
  const auto small = knee_scene<sinew::SemiImplicitEuler, sinew::OpenMP>(1e-4, sinew::OpenMP{16384, 2});
  const sinew::index points = small.tissue<0>().point_count();
  REQUIRE(points == 54);
  CHECK(small.point_count() == 54);
  // far below the threshold (10000 points): a team of one, so every pass runs on the calling thread
  CHECK(small.execution().threads == 1);
  CHECK(small.execution().serial_below == 16384);
  // a threshold at the points: two threads, and every pass of 1024 elements or more in parallel
  // (16384 lowered), so that each thread keeps its part of the arrays
  sinew::OpenMP low{16384, 2};
  low.scene_serial_below_points = 54;
  const auto big = knee_scene<sinew::SemiImplicitEuler, sinew::OpenMP>(1e-4, low);
  CHECK(big.execution().threads == 2);
  CHECK(big.execution().serial_below == 1024);
  // Serial has no decision to make
  const auto serial = knee_scene<sinew::SemiImplicitEuler>();
  STATIC_REQUIRE(std::is_same_v<std::decay_t<decltype(serial.execution())>, sinew::Serial>);
  STATIC_REQUIRE_FALSE(sinew::detail::has_step_policy<sinew::Serial>::value);
}

TEST_CASE("Scene: a step that blows up stops with the step, the tissue and the element", "[scene][stability]") {
  // a stiff chain with light points: w = 2 sqrt(k/m) ~ 2.8e3 rad/s, far beyond 2/dt = 200
  auto spec = sinew::test::hanging_chain<S>(4, 1e4, 0.01, 0.01, 0.4, 0.38, 0.0);
  sinew::SceneOptions<S> o;
  o.dt = 1e-2;
  sinew::BasicScene<S, sinew::SemiImplicitEuler, sinew::NoCollision, sinew::Serial, sinew::SpringMuscle<S>> scene(
      sinew::Skeleton<S>{}, o, sinew::SpringMuscle<S>({spec}));
  sinew::index failed_at = -1;
  try {
    for (int i = 0; i < 10000; ++i) {
      scene.step();
      // whatever the caller sees after a step that returned is finite
      const auto x = scene.positions<0>();
      for (sinew::index p = 0; p < x.size; ++p) REQUIRE(std::isfinite(x.z[p]));
    }
  } catch (const sinew::Unstable& e) {
    failed_at = e.step();
    CHECK_THAT(e.what(), Catch::Contains("muscle 'chain'") && Catch::Contains("point"));
    CHECK(e.element() >= 1);
  }
  CHECK(failed_at > 0);
  CHECK(failed_at < 100);  // the energy bound trips long before the overflow to Inf
}

TEST_CASE("Scene: the same stiff chain is stable at a step below 2/w", "[scene][stability]") {
  auto spec = sinew::test::hanging_chain<S>(4, 1e4, 0.01, 0.01, 0.4, 0.38, 0.0);
  sinew::SceneOptions<S> o;
  o.dt = 2e-4;  // w dt ~ 0.57 < 2
  sinew::BasicScene<S, sinew::SemiImplicitEuler, sinew::NoCollision, sinew::Serial, sinew::SpringMuscle<S>> scene(
      sinew::Skeleton<S>{}, o, sinew::SpringMuscle<S>({spec}));
  CHECK_NOTHROW(scene.advance(1.0));
}

TEST_CASE("Scene: the current poses follow the joints in a scene without muscles or a collision rule", "[scene]") {
  // a skin and a leg, the knee turning at 2 rad/s: no tissue follows the step (no muscle
  // surfaces) and no rule runs, yet current_poses() (which the recording draws the bones from)
  // must be the poses of the state after each step, as poses() forms them from it
  const auto leg = sinew::model::leg_skeleton<S>();
  sinew::SceneOptions<S> o;
  o.dt = 1e-3;
  sinew::Scene<sinew::SemiImplicitEuler, sinew::NoCollision, sinew::Serial, sinew::ShapeMatchingSkin<S>> scene(
      leg, o, sinew::ShapeMatchingSkin<S>(sinew::model::box_lattice<S>(3, 3, 3, 0.01, 100, 0.1, 0.001)));
  const sinew::index knee = scene.skeleton().joint_index("knee");
  const sinew::index knee_dof = scene.dof_count() - leg.dof_count() + scene.skeleton().joint_dof(knee);
  scene.state().v[knee_dof] = 2;
  scene.reset_energy_reference();
  const S angle0 = scene.joint_angle(knee);
  for (int k = 0; k < 20; ++k) {
    scene.step();
    const auto now = scene.poses();
    REQUIRE(now.size() == scene.current_poses().size());
    for (std::size_t b = 0; b < now.size(); ++b) {
      INFO("step " << k + 1 << ", bone " << b);
      CHECK(scene.current_poses()[b].R == now[b].R);
      CHECK(scene.current_poses()[b].origin == now[b].origin);
      CHECK(scene.current_poses()[b].omega == now[b].omega);
    }
  }
  // 20 ms at about 2 rad/s: the knee turned by about 0.04 rad
  CHECK(std::abs(scene.joint_angle(knee) - angle0) > 0.02);
}

TEST_CASE("Scene: bad options are rejected with a message that names them", "[scene][input]") {
  CHECK_THROWS_WITH(knee_scene<sinew::RK4>(0.0), Catch::Contains("dt must be > 0"));
  CHECK_THROWS_WITH(knee_scene<sinew::RK4>(-1e-3), Catch::Contains("dt must be > 0"));
  CHECK_THROWS_WITH(knee_scene<sinew::RK4>(std::nan("")), Catch::Contains("dt must be > 0"));
}

TEST_CASE("Scene: checks cannot be turned off, and advance takes only a finite duration >= 0", "[scene][input]") {
  auto leg = sinew::model::leg_skeleton<S>();
  sinew::SceneOptions<S> o;
  o.check_interval = 0;
  CHECK_THROWS_WITH(KneeScene<sinew::RK4>(leg, o, sinew::SpringMuscle<S>(sinew::model::knee_muscles<S>(leg))),
                    Catch::Contains("check_interval must be >= 1, got 0"));
  auto scene = knee_scene<sinew::SemiImplicitEuler>();
  CHECK_THROWS_WITH(scene.advance(std::nan("")), Catch::Contains("advance: the duration must be finite and >= 0"));
  CHECK_THROWS_WITH(scene.advance(-1), Catch::Contains("got -1.0"));
  CHECK_THROWS_WITH(scene.advance(INFINITY), Catch::Contains("must be finite"));
  CHECK_THROWS_WITH(scene.advance(1e300), Catch::Contains("more steps of dt"));
  CHECK(scene.step_count() == 0);
  scene.advance(0);
  CHECK(scene.step_count() == 0);
  scene.advance(1e-3);  // 10 steps of 1e-4
  CHECK(scene.step_count() == 10);
}

TEST_CASE("Scene: verify() catches a state that diverged between the checked steps", "[scene][stability]") {
  // the stiff chain at 50 times its stable step, checked only every 1000 steps: after a few steps
  // its energy is far beyond the bound, which verify() finds before the interval's check would
  auto spec = sinew::test::hanging_chain<S>(4, 1e4, 0.01, 0.01, 0.4, 0.38, 0.0);
  sinew::SceneOptions<S> o;
  o.dt = 1e-2;
  o.check_interval = 1000;
  sinew::BasicScene<S, sinew::SemiImplicitEuler, sinew::NoCollision, sinew::Serial, sinew::SpringMuscle<S>> scene(
      sinew::Skeleton<S>{}, o, sinew::SpringMuscle<S>({spec}));
  CHECK_NOTHROW(scene.verify());  // the start is within its own bound
  for (int i = 0; i < 30; ++i) scene.step();
  CHECK_THROWS_AS(scene.verify(), sinew::Unstable);
  // a stable scene passes verify() at any step, and its regular checks are unchanged by it
  auto calm = knee_scene<sinew::SemiImplicitEuler>();
  for (int i = 0; i < 25; ++i) {
    calm.step();
    CHECK_NOTHROW(calm.verify());
  }
}

namespace {

/// The simplest user policy: explicit Euler written outside the library.
struct MyEuler {
  static constexpr int scratch_arrays = 1;
  template <class Sys, class Exec>
  void step(Sys& sys, const Exec& exec, typename Sys::scalar t, typename Sys::scalar h,
            sinew::Workspace<typename Sys::scalar> ws) const {
    const auto s = sys.state();
    sys.accelerations(t, s, ws[0]);
    sinew::for_each(exec, s.n, sinew::kernels::ExplicitEulerUpdate<typename Sys::scalar>{s.q, s.v, ws[0], h});
    sys.constrain(s);
  }
};
}  // namespace

TEST_CASE("Scene: a user-written integrator plugs in", "[scene]") {
  STATIC_REQUIRE(sinew::is_integrator_v<MyEuler, double>);
  auto mine = knee_scene<MyEuler>();
  auto lib = knee_scene<sinew::ExplicitEuler>();
  for (int i = 0; i < 100; ++i) mine.step(), lib.step();
  CHECK(mine.joint_angle(1) == lib.joint_angle(1));
}

namespace {

/// A rule that holds the chain's end at or below z: the point is put back and stopped, as a
/// projection puts a point that a tension pulled into a bone back on its surface.
struct Ceiling {
  static constexpr bool active = true;
  double z;
  template <class Scene>
  void resolve(Scene& scene) const {
    scene.visit_tissues([&](auto&, sinew::Points<S> x, sinew::Points<S> v) {
      const sinew::index end = x.size - 1;
      if (x.z[end] > z) x.z[end] = z, v.z[end] = 0;
    });
  }
};

/// One spring from the world origin down to a 10 g end, with no gravity: F_max 10 N.
sinew::MuscleSpec<S> pulled_spring() {
  auto spec = sinew::test::hanging_chain<S>(1, 100.0, 0.01, 0.01, 0.4, 0.4, 0.0);
  spec.max_force = 10;
  return spec;
}

}  // namespace

TEST_CASE("Scene: a held tension's work is counted from lengths, exactly, on any check interval",
          "[scene][stability]") {
  // the energy bound's active work of a tension t held over each step is -t (l_end - l_start),
  // summed over the steps; a change of t at fixed length l does (t_new - t_old) l
  for (const sinew::index interval : {1, 7}) {
    sinew::SceneOptions<S> o;
    o.dt = 1e-4;
    o.gravity = {0, 0, 0};
    o.check_interval = interval;
    sinew::BasicScene<S, sinew::SemiImplicitEuler, sinew::NoCollision, sinew::Serial, sinew::SpringMuscle<S>> scene(
        sinew::Skeleton<S>{}, o, sinew::SpringMuscle<S>({pulled_spring()}));
    auto& m = scene.tissue<0>();
    auto length = [&] { return m.length(scene.positions<0>(), 0); };
    const S l0 = length();
    m.set_activation(0, 1.0);
    for (int i = 0; i < 140; ++i) scene.step();
    const S l1 = length();
    m.set_activation(0, 0.25);
    for (int i = 0; i < 140; ++i) scene.step();
    const S l2 = length();
    scene.verify();
    const S expected = 10 * (l0 - l1) + 2.5 * (l1 - l2);
    INFO("interval " << interval << ": l0 " << l0 << ", l1 " << l1 << ", l2 " << l2);
    CHECK(l1 < l0 - 1e-3);  // it moved
    CHECK(scene.energy().active_work == Approx(expected).epsilon(1e-12));
  }
}

TEST_CASE("Scene: a rule that undoes what a tension pulled does no work with it: no false alarm",
          "[scene][stability]") {
  // each step the tension pulls the end up and the rule puts it back: the step's energy gain is
  // the tension's work, and the rule takes both away. Counting the tension's work from the
  // sampled power (0 at every checked state, the end being stopped) would see the rule remove
  // energy that nothing put in, and the excess would grow by the step's gain every step.
  sinew::SceneOptions<S> o;
  o.dt = 1e-3;
  o.gravity = {0, 0, 0};
  o.check_interval = 1;
  sinew::BasicScene<S, sinew::SemiImplicitEuler, Ceiling, sinew::Serial, sinew::SpringMuscle<S>> scene(
      sinew::Skeleton<S>{}, o, sinew::SpringMuscle<S>({pulled_spring()}), sinew::SemiImplicitEuler{}, Ceiling{-0.4});
  scene.tissue<0>().set_activation(0, 1.0);
  CHECK_NOTHROW(scene.advance(5.0));  // 5000 steps of 5e-3 J each would be 25 J, 6 times the scale
  const auto e = scene.energy();
  const S excess = e.total() - scene.energy_reference().total() - e.active_work - scene.constraint_work();
  CHECK(scene.positions<0>().z[1] == Approx(-0.4));
  // the tension's work in a step, t dt^2 t / m = 1e-2 J, the step's kinetic energy half of it:
  // the excess falls by the difference every step (the symplectic step's first-order error)
  CHECK(excess == Approx(-5000 * (1e-2 - 5e-3 - 0.5 * 100 * 1e-6)).epsilon(1e-6));
}

namespace {

/// `seconds` of the knee from the phantom's slices (fat, projection rule, dt 6e-4 s, checks
/// every step) with each muscle's activation from `activation(flexor, t)`; throws Unstable on an
/// instability report.
template <class Muscles, class Activation>
void knee_together(S seconds, const Activation& activation) {
  using Knee = sinew::Scene<sinew::SemiImplicitEuler, sinew::ClosestPointProjection, sinew::Serial, Muscles,
                            sinew::ShapeMatchingSkin<S>>;
  static const sinew::io::SliceStack stack = sinew::model::leg_phantom();
  const auto model = sinew::model::knee_model_from_slices<S>(stack);
  sinew::SceneOptions<S> o;
  o.dt = 6e-4;
  Knee scene(model.skeleton, o, Muscles(model.muscles), model.fat);
  auto& m = scene.template tissue<0>();
  const auto table = sinew::model::knee_muscle_table<S>();
  for (sinew::index s = 0; s < sinew::index(std::llround(seconds / o.dt)); ++s) {
    for (sinew::index i = 0; i < m.muscle_count(); ++i)
      m.set_activation(i, activation(sinew::model::find_knee_muscle(table, m.muscle(i).name)->flexor, scene.time()));
    scene.step();
  }
}

}  // namespace

TEST_CASE("Scene: the six knee muscles together run without a false instability report", "[scene][stability]") {
  // co-contraction stops nothing: the knee stands, the antagonists' tensions held against the
  // bones by the projection rule (before the tensions' work was counted from lengths, this
  // stopped within 1 to 3 s, "energy rose ... above the start plus the active work")
  using Linear = sinew::SpringMuscle<S>;
  using Hill = sinew::SpringMuscle<S, sinew::HillContraction<>>;
  for (const S a : {0.5, 1.0}) {
    INFO("all six at " << a);
    CHECK_NOTHROW(knee_together<Linear>(3.0, [a](bool, S) { return a; }));
    CHECK_NOTHROW(knee_together<Hill>(3.0, [a](bool, S) { return a; }));
  }
  // flexors and extensors in turn at 0.5 Hz over a 20 % base, one whole period
  auto alternate = [](bool flexor, S t) {
    const S s = std::sin(M_PI * t);
    return S(0.2) + S(0.8) * std::max(flexor ? s : -s, S(0));
  };
  CHECK_NOTHROW(knee_together<Linear>(2.0, alternate));
  CHECK_NOTHROW(knee_together<Hill>(2.0, alternate));
}

TEST_CASE("Scene: torque_for gives the torque whose step has the acceleration asked for", "[scene][drive]") {
  // semi-implicit Euler's step changes the rate by dt times the acceleration at the state: with
  // torque_for(j, alpha) applied as an external torque, that acceleration is alpha
  auto scene = knee_scene<sinew::SemiImplicitEuler>();
  const sinew::index knee = scene.skeleton().joint_index(sinew::model::LegNames::knee);
  scene.tissue<0>().set_activation(0, 0.5);
  for (int i = 0; i < 200; ++i) scene.step();  // moving, the muscles pulling
  for (const S alpha : {-20.0, 0.0, 35.0}) {
    const S before = scene.joint_velocity(knee);
    scene.set_joint_torque(knee, scene.torque_for(knee, alpha));
    scene.step();
    CHECK((scene.joint_velocity(knee) - before) / scene.options().dt == Approx(alpha).margin(1e-6));
  }
  CHECK_THROWS_WITH(scene.torque_for(knee, NAN), Catch::Contains("torque_for: the acceleration must be finite"));
  CHECK_THROWS_WITH(scene.torque_for(99, 0.0), Catch::Contains("torque_for: no joint 99"));
}
